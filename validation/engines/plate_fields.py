"""The plate's fields for the recorder and for plotting: centre-line profiles, 2D snapshots at slips,
strain maps (PNG, the layout of Fig. 14) and VTK files (meshio, for ParaView), and the soliton metrics.

Files written under the run's directory:

* ``fields/plate_pre_NNNNNN.npz`` / ``fields/plate_post_NNNNNN.npz``: nodal displacements (n, 3) of the last
  equilibrium before slip NNNNNN and of the equilibrium after it;
* ``plate_strain_slipK.png`` (K = 1, 2: the first slips): axial, lateral and shear strain maps (per cent)
  before and after the slip;
* ``plate_slipK_pre.vtu`` / ``plate_slipK_post.vtu``: the deformed-sheet mesh with point data ``u_nm`` and
  cell data ``e_xx``, ``e_yy``, ``g_xy``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402

from gnrvdw.continuum.closed_form import soliton_band_angle_deg  # noqa: E402

from ..metrics import soliton_2d  # noqa: E402

N_SLIPS_PLOTTED = 2


def centreline(model, Q):
    """(s_nm (nx+1,), u_nm (nx+1, 3), axial_strain (nx+1,)): cross-section means, as the rod's fields."""
    g = model.grid
    s = np.linspace(0.0, g.length_nm, g.nx + 1)
    u = Q.reshape(g.nx + 1, g.ny + 1, 3).mean(axis=1)
    e = model.strains_full(Q)["axial"].reshape(g.nx, g.ny).mean(axis=1)
    out = np.empty(g.nx + 1)
    out[0], out[-1] = e[0], e[-1]
    out[1:-1] = 0.5 * (e[:-1] + e[1:])
    return s, u, out


def save_snapshot(fields_dir: Path, tag: str, step: int, Q) -> None:
    np.savez(Path(fields_dir) / f"plate_{tag}_{step:06d}.npz", u_nm=Q)


def _cells_xy(model):
    xy = model.grid.xy()
    return xy[model.cells].mean(axis=1)


def _maps(model, Q):
    st = model.strains_full(Q)
    return {"axial": st["axial"], "lateral": st["lateral"], "shear": st["shear"]}


def _png(model, snaps, path: Path, title: str) -> None:
    g = model.grid
    ext = (0.0, g.length_nm, -0.5 * g.width_nm, 0.5 * g.width_nm)
    fig, axes = plt.subplots(len(snaps), 3, figsize=(12, 3.6 * len(snaps) * max(0.35, min(1.0, g.width_nm / g.length_nm)) + 1),
                             squeeze=False)
    for r, (label, Q) in enumerate(snaps):
        maps = _maps(model, Q)
        for c, (name, sym) in enumerate((("axial", r"$\varepsilon_{xx}$"), ("lateral", r"$\varepsilon_{yy}$"),
                                         ("shear", r"$\gamma_{xy}$"))):
            a = 100.0 * maps[name].reshape(g.nx, g.ny).T
            lim = max(float(np.abs(a).max()), 1e-6)
            im = axes[r, c].imshow(a, origin="lower", extent=ext, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="equal")
            axes[r, c].set_title(f"{label}: {sym} (%)", fontsize=9)
            axes[r, c].set_xlabel("x (nm), pulled edge at right", fontsize=8)
            fig.colorbar(im, ax=axes[r, c], shrink=0.8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _vtu(model, Q, path: Path) -> None:
    xy = model.grid.xy()
    pts = np.column_stack([xy, np.zeros(len(xy))]) + Q
    st = _maps(model, Q)
    mesh = meshio.Mesh(pts, [("quad", model.cells)], point_data={"u_nm": Q},
                       cell_data={"e_xx": [st["axial"]], "e_yy": [st["lateral"]], "g_xy": [st["shear"]]})
    mesh.write(path)


def finish(model, recorder, scene_name: str) -> dict:
    """Write the PNG/VTK files of the first slips and return the soliton metrics (for result.json)."""
    out_dir = Path(recorder.out_dir)
    posts = sorted(recorder.fields_dir.glob("plate_post_*.npz"))
    metrics = {}
    for k, post in enumerate(posts[:N_SLIPS_PLOTTED], start=1):
        step = int(post.stem.rsplit("_", 1)[1])
        pre = recorder.fields_dir / f"plate_pre_{step:06d}.npz"
        Qpost = np.load(post)["u_nm"]
        snaps = ([("before slip", np.load(pre)["u_nm"])] if pre.exists() else []) + [("after slip", Qpost)]
        if recorder.writer:
            _png(model, snaps, out_dir / f"plate_strain_slip{k}.png", f"{scene_name}: slip {k} (step {step})")
            for label, Q in snaps:
                _vtu(model, Q, out_dir / f"plate_slip{k}_{'pre' if label.startswith('before') else 'post'}.vtu")
        if k == 1:
            metrics = soliton_metrics(model, Qpost)
    return metrics


def soliton_metrics(model, Q) -> dict:
    """``metrics.soliton_2d`` of the state Q, and the band angle of least line energy for the band's own jump
    (``closed_form.soliton_band_angle_deg``; None where no band was found)."""
    st = model.strains_full(Q)
    e = np.column_stack([st["axial"], st["lateral"], st["shear"]])
    m = soliton_2d(_cells_xy(model), e, model.grid.xy(), Q)
    jump = m["soliton_jump_angle_deg"]
    m["soliton_least_energy_angle_deg"] = (None if jump is None or m["soliton_fwhm_nm"] is None
                                           else soliton_band_angle_deg(jump, model.spec.material))
    return m
