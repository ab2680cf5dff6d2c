"""Run one plate slide and save its curve and the fields around every slip (npz), for docs/plate/make_fig14.py.

    python docs/plate/run_case.py OUT.npz LENGTH_NM WIDTH_NM ANGLE_DEG LATERAL NORMAL END_NM [STEP_NM [MAX_SLIPS]]
        [--edge rigid|axial] [--eig] [--mesh H_NM]

MAX_SLIPS: stop after that many slips (the b = L = 100 nm runs of Fig. 14 need only the first solitons).
``--edge``: the grip edge (``[continuum] plate_edge``).  ``--eig``: after every accepted step also the lowest
eigenvalue of the reduced Hessian and how much of its mode is antisymmetric about the sheet's centre line y = 0
(0: symmetric, 1: antisymmetric; the unconstrained armchair slide's straight path is mirror-symmetric, and
whether it loses stability to a symmetric or an antisymmetric mode decides the soliton that forms), and the
state's own antisymmetric part (max |nm|).  Columns of ``curve``: t, Fx, Fy, Fz (eV/nm), E (eV), slip,
iterations, lambda_min (eV/nm^2, nan without --eig), mode antisymmetry, state antisymmetry.
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from gnrvdw.continuum.plate import build, solver_options  # noqa: E402
from gnrvdw.continuum.case import Case  # noqa: E402
from gnrvdw.continuum.ribbon import fields_for  # noqa: E402
from gnrvdw.continuum.solver import init_path, step  # noqa: E402


def mirror(grid, Q):
    """Q reflected about y = 0: node (i, j) -> (i, ny - j), lateral component negated."""
    idx = np.arange(grid.n_nodes)
    return Q[grid.node(idx // (grid.ny + 1), grid.ny - idx % (grid.ny + 1))] * [1.0, -1.0, 1.0]


def lowest_mode(model, q, end):
    """(lambda_min, antisymmetric fraction of its mode) of the reduced Hessian at a stable state."""
    import scipy.sparse.linalg as spla  # noqa: PLC0415
    H = model.evaluate(q, end)[2]
    lam, vec = spla.eigsh(H.tocsc(), k=1, sigma=-1e-6, which="LM")
    D = model.full(vec[:, 0], np.zeros(3))
    return float(lam[0]), float(np.linalg.norm(D - mirror(model.grid, D)) / (2 * np.linalg.norm(D)))


def main(argv):
    ap = argparse.ArgumentParser()
    for k in ("out", "L", "b", "angle", "lateral", "normal", "end"):
        ap.add_argument(k)
    ap.add_argument("step", nargs="?", type=float, default=0.0025)
    ap.add_argument("max_slips", nargs="?", type=int, default=10**9)
    ap.add_argument("--edge", choices=("rigid", "axial"), default="rigid")
    ap.add_argument("--eig", action="store_true")
    ap.add_argument("--mesh", default="auto", help="[continuum] mesh_nm (cell length, nm) or auto")
    a = ap.parse_args(argv)
    case = Case(float(a.L), float(a.b), float(a.angle), "slide", float(a.end), lateral=a.lateral, normal=a.normal,
                plate_edge=a.edge, mesh_nm=a.mesh if a.mesh == "auto" else float(a.mesh))
    model, path, info = build(case, fields_for(case)[0])
    opts = solver_options(a.step)
    t0 = time.perf_counter()
    st = init_path(model, path, opts)
    nan = float("nan")
    rows, snaps = [(st.t, *st.reaction, st.energy, 0, st.iterations, nan, nan, 0.0)], {}
    while st.t < path.t_end - 1e-12:
        prev = st
        st = step(model, path, st, opts)
        Q = model.full(st.q, path.end(st.t))
        lam, anti = lowest_mode(model, st.q, path.end(st.t)) if a.eig else (nan, nan)
        asym = 0.5 * float(np.abs(Q - mirror(model.grid, Q)).max())
        rows.append((st.t, *st.reaction, st.energy, int(st.slip), st.iterations, lam, anti, asym))
        if st.slip:
            k = len(rows) - 1
            snaps[f"pre_{k}"] = model.full(prev.q, path.end(prev.t))
            snaps[f"post_{k}"] = Q
        print(f"t {st.t:.5f} F {st.reaction[0]:.4f} slip {st.slip} its {st.iterations} lam_min {lam:.4g} "
              f"mode_antisym {anti:.2f} state_antisym {asym:.3g} wall {time.perf_counter() - t0:.1f}", flush=True)
        if st.slip:  # saved after every slip, so that a run stopped later keeps them
            _save(a.out, rows, time.perf_counter() - t0, model, a.angle, a.edge, snaps)
        if len(snaps) // 2 >= a.max_slips:
            break
    wall = time.perf_counter() - t0
    _save(a.out, rows, wall, model, a.angle, a.edge, snaps)
    print(f"done {a.out}: {model.n_dofs} dofs, {len(rows)} steps, {wall:.1f} s")


def _save(out, rows, wall, model, ang, edge, snaps):
    g = model.grid
    np.savez(out, curve=np.array(rows), wall_s=wall, L=g.length_nm, b=g.width_nm, nx=g.nx, ny=g.ny,
             angle=float(ang), edge=edge, dofs=model.n_dofs, **snaps)


if __name__ == "__main__":
    main(sys.argv[1:])
