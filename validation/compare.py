"""``gnrvdw compare``: one scene, run by the continuum and the LAMMPS engine on matched terms, side by side.

Matched terms (what makes the two runs the same physical scene):

* **interface**: the continuum's interface potential is fitted to the very KC file, cutoff and taper the MD run
  uses (``fitting.interface.driver.fit_interface``, lammps variant);
* **material**: Et, nu, D of the MD's intralayer potential (``fitting.elastic.fit_elastic``);
* **ribbon**: the continuum's length is the built ribbon's (its carbons' axial extent plus one row spacing) and its
  width the MD ribbon's carbon count times the area per atom over that length, ``N_C A0 / L`` (a zigzag
  ``width_nm = 1`` ribbon has 5 chains, 5.5 % more carbon than b L / A0), so both carry the same number of
  interface atoms over the same length; the nominal sizes are kept beside them;
* **grip**: the continuum's pulled end is a rigid flat segment (``[continuum] grip_nm``) from the ribbon's end to
  the MD grip's innermost row of carbons, where the rigid, non-rotating MD patch (the atoms within
  ``[atomistic] grip_nm`` of the end) hinges;
* **edges**: the continuum runs with ``[continuum] edges = "auto"`` unless the scene sets the key (the rod's edge fit
  is of the very interface matched to CC.KC-full; ``validation.engines.continuum_edges``); where that adds the
  edges, the edge-free continuum runs as well (``DIR/continuum_no_edges``) and each metric shows both;
* **load step**: the continuum runs at the MD's refined start step throughout, so both initial stiffnesses are read
  from the same points.

A scene that pins ``[interface]`` or ``[material]`` (has the table) keeps its own values for that table.
Fits are cached by potential file content and settings (``validation.fit_cache``).

Output (``DIR``): ``compare.json`` (per metric each engine's value, the ratio, the tolerance, pass or fail; wall
times; the parameters used and where they came from), ``compare.png`` (both force-displacement curves and the
profiles at matching displacements), ``continuum_scene.toml`` (the matched scene, runnable on its own) and each
engine's run folder ``DIR/continuum``, ``DIR/lammps``.  A run whose folder already holds a finished result of the
same scene, made by the same code (result.json's ``code``), is reused; a new run writes into ``DIR/<engine>/.running`` (the runner's staging folder) and replaces the old run only when it
has finished, so a failed or killed compare loses no earlier result (rerun: the LAMMPS run resumes).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402

from gnrvdw.continuum.potential import InterfacePotential  # noqa: E402
from gnrvdw.files import atomic_savefig, atomic_write_text  # noqa: E402
from gnrvdw.units import N_per_m_from_eV_per_nm2  # noqa: E402

from .engines import adapter  # noqa: E402
from .engines import lammps_engine as le  # noqa: E402
from .fit_cache import fitted_interface, fitted_material  # noqa: E402
from .metrics import first_peak_index  # noqa: E402
from .predictions import force_curve  # noqa: E402
from .provenance import code_of  # noqa: E402
from .runner import MANIFEST, RUNNING  # noqa: E402
from .scene import Scene, SceneError, dumps_scene, load_scene, scene_from_mapping  # noqa: E402

ENGINES = ("continuum", "lammps")
#: relative tolerances of the matched comparison (the goals of a validation: peak 3 %, stiffness 5 %, period 2 %, steady peel 3 %); the first slip: within two load steps
TOLERANCES = {"peak_force_nN": 0.03, "initial_stiffness_N_per_m": 0.05, "period_nm": 0.02, "steady_force_nN": 0.03}
SLIP_STEPS = 2
#: the measured causes of verdicts that do not pass, by compare metric or report row id (docs/edges/README.md,
#: docs/report.md); a failing verdict without an entry says "cause not measured"
KNOWN_CAUSES = {
    "initial_stiffness_N_per_m": (
        "the continuum has no edges: the MD ribbon's H-passivated edges relax it sideways (7.8 pm at b = 1 nm, "
        "zigzag, full KC) and its rigid-translation axial interface stiffness is 6.81 N/m against the edge-free "
        "continuum's 9.56 (+40 %); with the fitted edge term 7.52 (+10 %); the gap falls as 1/b (+24 % at b = 2, "
        "+11 % at b = 4 nm; docs/edges/README.md)"),
    "peak_force_nN": (
        "the continuum has no edges: on 1 nm wide H-edged ribbons with full KC the edge-free continuum's peak is "
        "~12 % above MD's, a gap that falls as 1/b (the rigid-translation stiffness: +40 % at b = 1 nm, +10 % with "
        "the fitted edge term; docs/edges/README.md)"),
    "hard:rigid_unconstrained_L2": (
        "no tolerance is claimed: the report's Fig 12 runs leave the normal direction free, while Eq 35 is the flat "
        "flake (normal fixed); the same L = 2 nm slide with the normal fixed peaks 0.07 % below 0.5 tau_xm b L, "
        "with it free 5.5 % below (tests/test_hard_cases.py: the flat flake within 2 %)"),
}
#: where the matched continuum ran with the fitted edge term (compare's default on narrow ribbons), what is left
KNOWN_CAUSES_WITH_EDGES = {
    "initial_stiffness_N_per_m": (
        "the fitted edge term leaves a 1 nm ribbon's rigid-translation axial stiffness +10 % above MD's (7.52 "
        "against 6.81 N/m, zigzag, full KC): the two edges of a 1 nm ribbon interact, which a term per edge does not "
        "carry (docs/edges/README.md)"),
    "peak_force_nN": (
        "the edge term's error at b = 1 nm (its rigid-translation stiffness +10 % above MD's; docs/edges/README.md)"),
}
NO_CAUSE = "cause not measured"


class CompareError(RuntimeError):
    """An engine run of a compare failed (its message is the engine's one-line error)."""


# --- the matched continuum scene ----------------------------------------------------------------------------------

def _raw_tables(scene: Scene) -> dict:
    if scene.source_path is None:
        return {}
    return tomllib.loads(Path(scene.source_path).read_text())


def matched_continuum(scene: Scene, *, progress: bool = False) -> tuple[dict, dict]:
    """(the continuum scene mapping matched to the scene's MD set-up, the provenance record)."""
    raw = _raw_tables(scene)
    opts = le._resolved(scene)
    inter = le._interactions(opts)
    intra_file, kc_file = (Path(p) for p in inter.files())
    system = le.system_for(scene, opts)
    n_c = int((system.ribbon & (system.symbols == "C")).sum())
    # the length the carbons stand for (their axial extent plus one mean row spacing) and the grip's share of it:
    # the continuum ribbon with the same carbon count over the same length, gripped over the same segment
    L = float(system.info["built_length_nm"])
    # the rigid grip segment runs from the continuum's end (half a row spacing past the last carbons) to the grip's
    # innermost row of carbons: the MD grip is rigid, but it hinges at that row, whose bonds to the free atoms bend
    grip = float(system.info["grip_length_nm"]) - 0.5 * float(system.info["axial_spacing_nm"])
    sources = {}
    if raw.get("interface"):
        ip, sources["interface"] = scene.interface, "pinned by the scene's [interface] table"
    else:
        ip, sources["interface"] = fitted_interface(kc_file, opts["cutoff_nm"], opts["taper"], progress=progress)
    if raw.get("material"):
        mp, sources["material"] = scene.material, "pinned by the scene's [material] table"
    else:
        mp, sources["material"] = fitted_material(opts["intralayer"], intra_file, progress=progress)
    width = n_c * ip.cell_area_nm2 / L
    sources["width_nm"] = (f"N_C A0 / L = {n_c} x {ip.cell_area_nm2:.6g} nm^2 / {L:.6g} nm: the MD ribbon's carbon "
                           f"count (nominal width {scene.ribbon.width_nm:g} nm)")
    sources["length_nm"] = (f"the built ribbon's length {L:.6g} nm: its carbons' axial extent plus one row spacing "
                            f"(nominal {scene.ribbon.length_nm:g} nm)")
    sources["grip_nm"] = (f"the MD grip's rigid part, {grip:.4g} nm: from the ribbon's end to the grip's innermost row "
                          f"of carbons (their axial span plus half a row spacing; [atomistic] grip_nm = "
                          f"{opts['grip_nm']:g})")

    d = scene.to_dict()
    d["name"] = f"{scene.name}_continuum_matched"
    d["ribbon"]["width_nm"] = width
    d["ribbon"]["length_nm"] = L
    d["interface"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in ip.to_mapping().items()}
    d["material"] = mp.to_mapping()
    d["continuum"] = {**d["continuum"], "grip_nm": grip}
    # the matched interface is the one the rod's edge fit belongs to: its edges where they matter, unless the scene says
    if "edges" not in raw.get("continuum", {}):
        d["continuum"]["edges"] = "auto"
    # every continuum step keeps its fields, so each MD snapshot finds its continuum profile at the same displacement
    d["output"] = {**d.get("output", {}), "fields_every": 1}
    # the MD refines its first load steps (start_steps x start_step_nm) to read the tangent at zero displacement; the
    # continuum, cheap, runs at that finest step throughout, so both initial-stiffness metrics read the same points
    # (at the scene's 0.025 nm step a peel's continuum tangent read 64.5 N/m for a true 79.7)
    if opts.get("start_steps", 0) and opts.get("start_step_nm", 0):
        d["loading"]["step_nm"] = min(d["loading"]["step_nm"], float(opts["start_step_nm"]))
    d.pop("atomistic", None)
    d.pop("version", None)
    prov = {"n_carbon": n_c, "nominal_width_nm": scene.ribbon.width_nm, "matched_width_nm": width,
            "nominal_length_nm": scene.ribbon.length_nm, "matched_length_nm": L,
            "start_stacking": system.registry, "interface": ip.to_mapping(), "material": mp.to_mapping(),
            "grip_nm": grip, "sources": sources}
    return d, prov


def md_start_steps(step_nm: float, start_step_nm: float, start_steps: int, first_peak_nm: float,
                   window: float = 0.1, points: int = 4) -> tuple[float, int]:
    """(start_step_nm, start_steps) that put ``points`` MD points (zero included) within ``window`` of the first
    peak's displacement, where the initial-stiffness metric reads the tangent (validation.metrics; a line through
    fewer reads the secant of a convex MD curve: the L = 20 nm unconstrained armchair slide, first peak at
    0.0375 nm, read 37.2 N/m from 0.0025 nm steps and 33.2 from 0.001 nm steps, the continuum's tangent 33.6).
    The step is the scene's step halved until it is fine enough (never coarser than start_step_nm), and the
    refined steps number at least ``points - 1``.  (One interval to spare: a point at the window's edge would
    be in or out by round-off.)"""
    need = window * first_peak_nm / points
    s = min(step_nm, start_step_nm) if start_steps and start_step_nm else step_nm
    while s > need and s > step_nm / 64:
        s /= 2.0
    return s, max(start_steps, points - 1)


def _md_scene(scene: Scene, scene_path: Path, out_dir: Path, cont_result: dict) -> tuple[Path, Scene, dict | None]:
    """The scene the MD runs: the scene itself, or a copy (DIR/lammps_scene.toml, the potential files resolved)
    with what a matched MD run needs and the scene leaves at its defaults:

    * refined start steps (md_start_steps) where the continuum's first peak comes early;
    * ``saddle_exit = true`` under min_style "newton" for a mirror-symmetric start (``_mirror``): the continuum
      leaves a saddle along its negative-curvature mode, and an MD started mirror-symmetric climbs past the
      bifurcation without it (the L = 5 nm unconstrained armchair slide on CC.KC-full: peak continuum / MD 0.672
      without, 0.942 with).

    Returns (path, scene, {"set": the keys changed, "why": per key} or None)."""
    raw = _raw_tables(scene).get("atomistic", {})
    opts = scene.atomistic
    changes, why = {}, {}
    c = cont_result["curve"]
    d = np.asarray(c["end_displacement_nm"], float)
    f = np.asarray(c["force_nN"][scene.loading.controlled], float)
    if "start_step_nm" not in raw and "start_steps" not in raw and len(d) >= 3:
        peak = float(d[first_peak_index(d, f)] - d[0])
        now = min(scene.loading.step_nm, opts["start_step_nm"])
        s, n = md_start_steps(scene.loading.step_nm, opts["start_step_nm"], opts["start_steps"], peak)
        if s < now or n > opts["start_steps"]:
            changes.update(start_step_nm=s, start_steps=n)
            why["start_step_nm"] = (f"the continuum's first peak at {peak:.4g} nm: {n} MD start steps of {s:.4g} nm "
                                    f"put >= 4 points within 10 % of it, where the initial stiffness is read (the "
                                    f"scene's {opts['start_steps']} x {now:.4g} nm would not)")
    if "saddle_exit" not in raw and opts["min_style"] == "newton" and not opts["saddle_exit"] and _mirror(scene):
        changes["saddle_exit"] = True
        why["saddle_exit"] = ("a mirror-symmetric start (zigzag or armchair, lateral free): the continuum leaves a "
                              "saddle along its negative-curvature mode; the MD does the same")
    if not changes:
        return scene_path, scene, None
    m = scene.to_dict()
    resolved = le._resolved(scene)
    m["atomistic"] = {**m["atomistic"], **changes, **{k: resolved[k] for k in ("intralayer_file", "interlayer_file")}}
    m.pop("version", None)
    path = out_dir / "lammps_scene.toml"
    atomic_write_text(path, "# the MD side of a matched comparison, written by gnrvdw compare\n" + dumps_scene(m))
    return path, load_scene(path), {"file": path.name, "set": changes, "why": why}


def _mirror(scene: Scene) -> bool:
    """A start mirror-symmetric about the pulling axis, free to leave it: a zigzag or armchair ribbon (the lattice
    and the ribbon symmetric about the axis) with the lateral direction free.  Only there can a minimiser sit on
    a saddle (no force along the antisymmetric mode); elsewhere a saddle check costs a check per step for
    nothing (the L = 20 nm unconstrained armchair slide: 134 s -> 639 s)."""
    r = scene.ribbon.angle_deg % 30.0
    return scene.constraints.lateral == "free" and (r < 1e-9 or 30.0 - r < 1e-9)


# --- running an engine without losing what was there --------------------------------------------------------------

def _cli(np_: int, engine: str) -> list[str]:
    base = [sys.executable, "-m", "gnrvdw.validation.cli"]
    if engine == "lammps" and np_ > 1:
        return [str(Path(sys.executable).parent / "mpirun"), "-np", str(np_)] + base
    return base


def _finished(folder: Path, scene_dict: dict, engine: str) -> dict | None:
    """The folder's result.json when it is a finished run of this scene made by the current code, else None."""
    path = folder / "result.json"
    if not path.is_file():
        return None
    try:
        res = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    mine = {k: v for k, v in scene_dict.items() if k not in ("name", "output")}
    theirs = {k: v for k, v in res.get("scene", {}).items() if k not in ("name", "output")}
    if json.dumps(mine, sort_keys=True, default=str) != json.dumps(theirs, sort_keys=True, default=str):
        return None
    return res if res.get("code") == code_of(engine) else None


def run_engine(scene_path: Path, scene: Scene, engine: str, out_dir: Path, *, np_: int = 1,
               progress: bool = True, folder: str | None = None) -> tuple[dict, bool]:
    """(result.json of the engine's run in out_dir/engine, whether it was reused).

    The run goes through ``gnrvdw run``, whose runner keeps the previous run until the new one has finished;
    an interrupted run (``out_dir/engine/.running``) is resumed, or started over when its scene changed."""
    final = out_dir / (folder or engine)
    done = _finished(final, scene.to_dict(), engine)
    if done is not None:
        return done, True
    resume = (final / RUNNING / MANIFEST).is_file()

    def go(resume: bool):
        cmd = _cli(np_, engine) + ["run", str(scene_path), "--engine", engine, "--out", str(final)]
        cmd += ["--resume"] if resume else []
        cmd += [] if progress else ["--no-progress"]
        return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=None if progress else subprocess.PIPE, text=True)
    p = go(resume)
    if p.returncode == 2 and resume:     # the unfinished run was of another scene: start over
        p = go(False)
    if p.returncode != 0:
        msg = (p.stderr or "").strip().splitlines()[-1:] if p.stderr else []
        raise CompareError(f"{engine} run of {scene.name} failed (exit {p.returncode})"
                           + (f": {msg[0]}" if msg else "") + f"; its steps are kept in {final / RUNNING}, "
                           "rerun to resume")
    return json.loads((final / "result.json").read_text()), False


# --- comparing two results ---------------------------------------------------------------------------------------

def _ratio(a, b):
    if a is None or b is None or not math.isfinite(a) or not math.isfinite(b) or b == 0:
        return None
    return a / b


def compare_metrics(cont: dict, md: dict, step_nm: float) -> dict:
    """Per metric: each engine's value, continuum / MD, the tolerance and pass/fail (None where a value is missing)."""
    out = {}
    for key, tol in TOLERANCES.items():
        a, b = cont["metrics"].get(key), md["metrics"].get(key)
        r = _ratio(a, b)
        out[key] = {"continuum": a, "lammps": b, "ratio": r, "tolerance": tol,
                    "pass": None if r is None else bool(abs(r - 1.0) <= tol)}
    # each engine's 1-sigma reading uncertainty of the tangent, and the ratio's by first-order propagation
    # (independent readings: relative uncertainties add in quadrature)
    ua = cont["metrics"].get("initial_stiffness_uncertainty_N_per_m")
    ub = md["metrics"].get("initial_stiffness_uncertainty_N_per_m")
    k, r = out["initial_stiffness_N_per_m"], out["initial_stiffness_N_per_m"]["ratio"]
    rel = [_ratio(u, v) for u, v in ((ua, k["continuum"]), (ub, k["lammps"]))]
    k.update(continuum_uncertainty=ua, lammps_uncertainty=ub,
             ratio_uncertainty=None if r is None or None in rel else abs(r) * math.hypot(*rel))
    sa, sb = cont["slips"]["end_displacement_nm"], md["slips"]["end_displacement_nm"]
    a, b = (sa[0] if sa else None), (sb[0] if sb else None)
    out["first_slip_nm"] = {"continuum": a, "lammps": b,
                            "difference_nm": None if a is None or b is None else a - b,
                            "tolerance_nm": SLIP_STEPS * step_nm,
                            "pass": None if a is None or b is None else bool(abs(a - b) <= SLIP_STEPS * step_nm + 1e-12)}
    return out


def _edge_free_run(results: dict, cont_map: dict, out_dir: Path, np_: int, progress: bool):
    """(result, reused) of the matched continuum without edges, DIR/continuum_no_edges, where the continuum ran with
    them (its ``model.edges``), else None: each metric is then shown without and with edges."""
    if results.get("continuum", {}).get("model", {}).get("edges") != "fitted":
        return None
    m = {**cont_map, "name": cont_map["name"] + "_no_edges", "continuum": {**cont_map["continuum"], "edges": "none"}}
    path = out_dir / "continuum_no_edges_scene.toml"
    atomic_write_text(path, "# the matched continuum without its edge term, written by gnrvdw compare\n"
                      + dumps_scene(m))
    res, reused = run_engine(path, load_scene(path), "continuum", out_dir, np_=np_, progress=progress,
                             folder="continuum_no_edges")
    return res, reused


def _add_edge_free(metrics: dict, free: dict, md: dict) -> None:
    """Each matched metric's edge-free continuum value and its ratio to the MD beside the edged one."""
    for key in TOLERANCES:
        a, b = free["metrics"].get(key), md["metrics"].get(key)
        metrics[key].update(continuum_without_edges=a, ratio_without_edges=_ratio(a, b))


def start_registry(md_result: dict, cont_scene: Scene, n_carbon: int) -> dict | None:
    """The MD start against the built lattice (its result's ``model.start``) beside the continuum's rigid-flake
    stiffness along the axis, n_C A0 d2U/du_axial^2 at the interface minimum and at the MD's in-plane offset:
    where the MD ribbon's edges relax it off the ideal registry, the two engines start on different parts of the
    well (docs/compare.md).  None for a run that does not report it (a periodic box, an older run)."""
    md = md_result.get("model", {}).get("start", {})
    if "rigid_axial_stiffness_N_per_m" not in md:
        return None
    ip = cont_scene.interface
    pot = InterfacePotential(ip, cont_scene.ribbon.angle_deg)
    uz = minimize_scalar(lambda z: float(pot.energy(np.array([0.0, 0.0, z]))), bounds=(-0.05, 0.05),
                         method="bounded", options={"xatol": 1e-9}).x
    off = md["registry_offset_nm"]

    def k_axial(ua, ul):
        return float(N_per_m_from_eV_per_nm2(n_carbon * ip.cell_area_nm2 * pot.hessian(np.array([ua, ul, uz]))[0, 0]))
    k = md["rigid_axial_stiffness_N_per_m"]
    return {"registry_offset_nm": off,
            "rigid_axial_stiffness_N_per_m": {"md_built": k["built"], "md_relaxed": k["relaxed"],
                                              "continuum": k_axial(0.0, 0.0),
                                              "continuum_at_md_offset": k_axial(off[0], off[1])},
            "why": "the MD ribbon's relaxed start (mean carbon offset from the built lattice, ribbon frame) and the "
                   "interface stiffness of a rigid translation there; the edge-free continuum starts at the ideal "
                   "registry"}


def _fields(folder: Path):
    path = folder / "fields.npz"
    if not path.is_file():
        return None
    with np.load(path) as z:
        if "s_nm" not in z:
            return None
        return {k: z[k] for k in ("end_displacement_nm", "s_nm", "u_nm", "axial_strain")}


def plot_compare(out_dir: Path, scene: Scene, results: dict, cont_scene: Scene | None) -> Path:
    name = scene.loading.controlled
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    ax = axes[0, 0]
    styles = {"continuum": dict(color="C0", lw=1.6), "lammps": dict(color="C3", lw=1.0, marker=".", ms=3)}
    for eng, res in results.items():
        c = res["curve"]
        ax.plot(c["end_displacement_nm"], c["force_nN"][name], label=f"{eng} ({res['wall_s']:.3g} s)", **styles[eng])
    if cont_scene is not None:  # the closed form that applies (rigid flake when short, long ribbon, or none)
        d = np.linspace(0.0, scene.loading.end_displacement_nm, 400)
        cf = force_curve(cont_scene, d)
        if cf is not None:
            ax.plot(d, cf[1], "k--", lw=0.8, label=cf[0] + " (matched parameters)")
    ax.set_xlabel(f"end displacement ({name}), nm")
    ax.set_ylabel(f"grip force ({name}), nN")
    ax.legend(fontsize=8)
    ax.set_title(scene.name)
    # profiles at matching displacements: the MD snapshots, each with the continuum's nearest one
    fc = _fields(out_dir / "continuum") if "continuum" in results else None
    fm = _fields(out_dir / "lammps") if "lammps" in results else None
    panels = [(axes[0, 1], "axial strain", None), (axes[1, 0], "lateral deflection, nm", 1),
              (axes[1, 1], "normal deflection, nm", 2)]
    if fc is not None and fm is not None:
        dm, dc = fm["end_displacement_nm"], fc["end_displacement_nm"]
        tol = 0.5 * scene.loading.step_nm
        pairs = [(i, int(np.argmin(np.abs(dc - dm[i])))) for i in range(dm.size)]
        pairs = [(i, j) for i, j in pairs if abs(dc[j] - dm[i]) <= tol + 1e-12]
        picks = [pairs[k] for k in np.unique(np.linspace(0, len(pairs) - 1, min(4, len(pairs))).round().astype(int))] \
            if pairs else []
        for n, (i, j) in enumerate(picks):
            for axp, label, k in panels:
                ym = fm["axial_strain"][i] if k is None else fm["u_nm"][i][:, k]
                yc = fc["axial_strain"][j] if k is None else fc["u_nm"][j][:, k]
                axp.plot(fm["s_nm"][i], ym, ".", color=f"C{n}", ms=3)
                axp.plot(fc["s_nm"][j], yc, "-", color=f"C{n}", lw=1.0,
                         label=f"d = {dm[i]:.3g} nm" if k is None else None)
        for axp, label, _ in panels:
            axp.set_xlabel("s (tail = 0), nm")
            axp.set_ylabel(label)
        axes[0, 1].legend(fontsize=7, title="lines continuum, dots MD", title_fontsize=7)
    else:
        for axp, label, _ in panels:
            axp.set_axis_off()
    fig.tight_layout()
    path = out_dir / "compare.png"
    atomic_savefig(fig, path, dpi=110, format="png")
    plt.close(fig)
    return path


def compare(scene_path: str | Path, out_dir: str | Path, *, engines=ENGINES, np_: int = 1,
            progress: bool = True) -> dict:
    """Run the scene with each engine on matched terms; write compare.json and compare.png; return compare.json."""
    scene_path = Path(scene_path)
    scene = load_scene(scene_path)
    if not engines or any(e not in ENGINES for e in engines):
        raise SceneError(f"--engines {','.join(engines)!r}: allowed a comma-separated subset of {', '.join(ENGINES)}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise SceneError(f"--out {str(out_dir)!r} is a file, not a folder")
    # every check before any run: both engines' own options, and the matched continuum scene
    lammps_check = adapter("lammps").check
    if "lammps" in engines:
        lammps_check(scene)
    t0 = time.perf_counter()
    cont_map, prov = matched_continuum(scene, progress=progress)
    cont_scene = scene_from_mapping(cont_map, source_path=None)
    if "continuum" in engines:
        adapter("continuum").check(cont_scene)
    t_params = time.perf_counter() - t0
    out_dir.mkdir(parents=True, exist_ok=True)
    cont_path = out_dir / "continuum_scene.toml"
    atomic_write_text(cont_path, "# the continuum side of a matched comparison, written by gnrvdw compare\n"
                      + dumps_scene(cont_map))
    cont_scene = load_scene(cont_path)
    results, reused = {}, {}
    md_scene = None
    for eng in (e for e in ENGINES if e in engines):    # the continuum first: its first peak sets the MD's start
        if eng == "continuum":
            path, sc = cont_path, cont_scene
        elif "continuum" in results:
            path, sc, md_scene = _md_scene(scene, scene_path, out_dir, results["continuum"])
        else:
            path, sc = scene_path, scene
        results[eng], reused[eng] = run_engine(path, sc, eng, out_dir, np_=np_, progress=progress)
    edge_free = _edge_free_run(results, cont_map, out_dir, np_, progress)
    if md_scene is not None:
        prov = {**prov, "md_scene": md_scene}
    out = {"schema": "gnrvdw.compare/1", "scene": scene.to_dict(), "scene_file": str(scene_path),
           "matched": prov, "parameters_s": t_params,
           "runs": {e: {"folder": str(out_dir / e), "wall_s": r["wall_s"], "reused": reused[e],
                        "model": {k: r["model"].get(k) for k in ("fidelity", "fields", "dofs", "mesh_nm", "n_ribbon",
                                                                 "force_calls", "edges", "edges_why")
                                  if k in r["model"]}}
                    for e, r in results.items()}}
    if edge_free is not None:       # beside the engines' runs, not among them (runs.<engine> is one per engine)
        out["continuum_no_edges"] = {"folder": str(out_dir / "continuum_no_edges"),
                                     "wall_s": edge_free[0]["wall_s"], "reused": edge_free[1],
                                     "model": {"edges": edge_free[0]["model"].get("edges")}}
    if set(results) == set(ENGINES):
        out["metrics"] = compare_metrics(results["continuum"], results["lammps"], scene.loading.step_nm)
        if edge_free is not None:
            _add_edge_free(out["metrics"], edge_free[0], results["lammps"])
        verdicts = [m["pass"] for m in out["metrics"].values() if m["pass"] is not None]
        out["passed"] = bool(verdicts) and all(verdicts)
        out["wall_ratio_lammps_over_continuum"] = _ratio(results["lammps"]["wall_s"], results["continuum"]["wall_s"])
        reg = start_registry(results["lammps"], cont_scene, prov["n_carbon"])
        if reg is not None:
            out["md_start"] = reg
    plot_compare(out_dir, scene, results, cont_scene)
    atomic_write_text(out_dir / "compare.json", json.dumps(out, indent=1, default=str) + "\n")
    return out


def failing(out: dict) -> dict[str, str]:
    """metric -> why, for each metric of a compare that fails (its known cause, or "cause not measured"), the
    compare's own rigid-start numbers added where the MD run reports them."""
    reg = out.get("md_start")
    own = ""
    if reg is not None:
        k = reg["rigid_axial_stiffness_N_per_m"]
        own = (f"; this compare's MD start: rigid axial stiffness MD relaxed {k['md_relaxed']:.4g} N/m, continuum "
               f"{k['continuum']:.4g} N/m, lateral offset {1e3 * reg['registry_offset_nm'][1]:+.2f} pm")
    causes = {**KNOWN_CAUSES, **KNOWN_CAUSES_WITH_EDGES} if "continuum_no_edges" in out else KNOWN_CAUSES
    reasons = {}
    for key, m in out.get("metrics", {}).items():
        if m["pass"] is not False:
            continue
        without = m.get("ratio_without_edges")
        edge_free = "" if without is None else f"; without edges the ratio is {without:.4g}"
        reasons[key] = causes.get(key, NO_CAUSE) + (edge_free + own if key in causes else "")
    return reasons


def verdict_lines(out: dict) -> list[str]:
    """The verdict of a compare: agree, DISAGREE naming each failing metric with its ratio and cause, or ran."""
    name = out["scene"]["name"]
    if out.get("passed") is None:
        return [f"{name}: continuum vs MD ran (no verdict: {', '.join(out['runs'])} only)"]
    if out["passed"]:
        return [f"{name}: continuum vs MD agree within the tolerances"]
    bad = failing(out)
    lines = [f"{name}: continuum vs MD DISAGREE on {', '.join(bad) or 'no metric with a verdict'}"]
    for key, why in bad.items():
        m = out["metrics"][key]
        seen = (f"difference {m['difference_nm']:.3g} nm (tolerance {m['tolerance_nm']:.3g} nm)"
                if key == "first_slip_nm" else f"ratio {m['ratio']:.4g} (tolerance {m['tolerance']:.0%})")
        lines.append(f"  FAIL {key}: {seen}: {why}")
    return lines


def summary_lines(out: dict) -> list[str]:
    lines = []
    for key, m in out.get("metrics", {}).items():
        if key == "first_slip_nm":
            lines.append(f"  first slip: continuum {m['continuum']} nm, MD {m['lammps']} nm "
                         f"(tolerance {m['tolerance_nm']:.3g} nm) {'' if m['pass'] is None else ('pass' if m['pass'] else 'FAIL')}")
            continue
        r = m["ratio"]
        lines.append(f"  {key}: continuum {m['continuum']}, MD {m['lammps']}, ratio "
                     f"{'-' if r is None else f'{r:.4f}'} (tol {m['tolerance']:.0%}) "
                     f"{'' if m['pass'] is None else ('pass' if m['pass'] else 'FAIL')}")
    reg = out.get("md_start")
    if reg is not None:
        k, o = reg["rigid_axial_stiffness_N_per_m"], reg["registry_offset_nm"]
        lines.append(f"  MD start: relaxed {1e3 * o[0]:+.2f} / {1e3 * o[1]:+.2f} pm (axial / lateral) off the built "
                     f"lattice; rigid axial interface stiffness MD built {k['md_built']:.4g}, relaxed "
                     f"{k['md_relaxed']:.4g}, continuum {k['continuum']:.4g} ({k['continuum_at_md_offset']:.4g} at "
                     "the MD offset) N/m")
    for e, r in out["runs"].items():
        lines.append(f"  {e}: {r['wall_s']:.3g} s{' (reused)' if r['reused'] else ''}")
    return lines
