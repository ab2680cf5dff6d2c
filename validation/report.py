"""``gnrvdw report``: the validation report - the paper reproduced, continuum vs MD, speed against error.

``report(out_dir, tier=...)`` plans the runs of a tier (:func:`plan`), runs what the cache does not hold
(:mod:`validation.report_runs`), turns the answers into sections of plain data (rows, tables, figure
specifications: :func:`sections`) and hands them to :mod:`validation.report_html`, which draws the figures
and writes ``index.html``; ``report.json`` holds the same data.

Tiers: ``test`` (a handful of tiny runs, for the tests only), ``quick`` (every paper row, the sweeps, the
convergence families and one tiny LAMMPS compare), ``standard`` (+ the L = 5 nm compare matrix of
``benchmarks/bench_compare.py``), ``full`` (+ the L = 20 nm matrix, longer sweeps, finer convergence).
Tolerances of the paper rows are those of tests/test_ribbon_*.py and tests/test_closed_form.py.
"""

from __future__ import annotations

import functools
import json
import math
import os
import platform
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import closed_form as cf
from gnrvdw.examples import EXAMPLES_DIR
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.units import EV_PER_NM_IN_NN, N_per_m_from_eV_per_nm2, nN_from_eV_per_nm

from . import report_runs as rr
from .provenance import REPO, package_version
from .report_runs import Job

TIERS = ("test", "quick", "standard", "full")
SCHEMA = "gnrvdw.report/1"
IP = InterfaceParams()
A = IP.bond_nm
Z0 = IP.z0_nm
FX = nN_from_eV_per_nm(cf.F_x_max(1.0))      # nN, b = 1 nm
FY = nN_from_eV_per_nm(cf.F_y_max(1.0))
G0B = nN_from_eV_per_nm(cf.F_z_steady(1.0))   # Gamma0 b, nN
TAU_X = nN_from_eV_per_nm(cf.tau_xm())        # nN/nm^2 = GPa
TAU_Y = nN_from_eV_per_nm(cf.tau_ym())


# ================================================================================================ scenes

def scene(name: str, L: float, orientation: str, mode: str, end: float, step: float, *, lateral="free",
          normal="free", chiral=None, lift=None, continuum=None, atomistic=None, width=1.0, fields_every=100,
          interface=None, material=None) -> dict:
    """A scene mapping (what a scene file holds); fields every 100 steps (the metrics use the slips' fields)."""
    d = {"name": name,
         "ribbon": {"length_nm": float(L), "width_nm": float(width), "orientation": orientation},
         "loading": {"mode": mode, "end_displacement_nm": float(end), "step_nm": float(step)},
         "constraints": {"lateral": lateral, "normal": normal}, "output": {"fields_every": fields_every}}
    if chiral is not None:
        d["ribbon"]["chiral_angle_deg"] = float(chiral)
    if lift is not None:
        d["loading"]["lift_nm"] = float(lift)
    for k, v in (("continuum", continuum), ("atomistic", atomistic), ("interface", interface),
                 ("material", material)):
        if v:
            d[k] = dict(v)
    return d


def example(name: str) -> dict:
    d = tomllib.loads((EXAMPLES_DIR / f"{name}.toml").read_text())
    d["name"] = name
    return d


def _with(d: dict, **tables) -> dict:
    """A copy of a scene mapping with some tables updated (None removes a key)."""
    out = json.loads(json.dumps(d))
    for table, upd in tables.items():
        if table == "name":
            out["name"] = upd
            continue
        t = out.setdefault(table, {})
        for k, v in upd.items():
            if v is None:
                t.pop(k, None)
            else:
                t[k] = v
    return out


# ================================================================================================ the plan

EXAMPLE_NAMES = ["peel_L7", "peel_L7_complete", "slide_zigzag_constrained", "slide_zigzag_constrained_normal_free",
                 "slide_armchair_constrained", "slide_armchair_constrained_normal_free", "slide_zigzag_unconstrained",
                 "slide_armchair_unconstrained", "slide_chiral45_unconstrained", "peel_fixed_zigzag_L100",
                 "peel_fixed_armchair_L100", "slide_lifted_zigzag_L100", "slide_lifted_armchair_L100"]

#: sweeps (paper figure, scene factory, lengths by tier)
SWEEP_L = {"quick": [0.5, 1.0, 2.0, 5.0, 10.0], "full": [0.25, 0.5, 0.75, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0]}
SLIDE_L = {"quick": [2.0, 5.0, 10.0, 20.0, 40.0], "full": [1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0]}


def _sweeps(tier: str) -> dict[str, dict]:
    """name -> scene of the length sweeps (Figs 3b, 5, 7, 12)."""
    big = "full" if tier == "full" else "quick"
    out = {}
    for L in SWEEP_L[big]:
        out[f"fig3b_peel_L{L:g}"] = scene(f"fig3b_peel_L{L:g}", L, "zigzag", "peel", 0.3, 0.005)
    for L in SLIDE_L[big]:
        out[f"fig5_zigzag_constrained_L{L:g}"] = scene(f"fig5_zigzag_constrained_L{L:g}", L, "zigzag", "slide",
                                                       0.25, 0.0025, lateral="fixed", normal="fixed")
        out[f"fig7_armchair_constrained_L{L:g}"] = scene(f"fig7_armchair_constrained_L{L:g}", L, "armchair", "slide",
                                                         0.3, 0.0025, lateral="fixed", normal="fixed")
        out[f"fig12_zigzag_unconstrained_L{L:g}"] = scene(f"fig12_zigzag_unconstrained_L{L:g}", L, "zigzag", "slide",
                                                          0.13, 0.0025)
        out[f"fig12_armchair_unconstrained_L{L:g}"] = scene(f"fig12_armchair_unconstrained_L{L:g}", L, "armchair",
                                                            "slide", 0.3, 0.0025)
    return out


def plate_available() -> bool:
    """Whether the plate model exists (continuum.plate importable and the engine accepts fidelity = "plate")."""
    try:
        import gnrvdw.continuum.plate  # noqa: F401, PLC0415
        from .engines import continuum_engine  # noqa: PLC0415
    except ImportError:
        return False
    return "plate" in getattr(continuum_engine, "FIDELITIES", ())


WIDTHS = {"quick": [1.0, 2.0, 5.0], "full": [1.0, 2.0, 3.0, 5.0, 7.5, 10.0]}


def _width_sweep(tier: str) -> dict[str, dict]:
    """Fig 13: unconstrained slides of L = 100 nm ribbons of several widths on the plate model."""
    out = {}
    for orient, end in (("zigzag", 0.13), ("armchair", 0.3)):
        for b in WIDTHS["full" if tier == "full" else "quick"]:
            n = f"fig13_{orient}_b{b:g}"
            out[n] = scene(n, 100.0, orient, "slide", end, 0.0025, width=b, continuum={"fidelity": "plate"})
    return out


#: convergence families of Section 3: name -> (title, base scene, metric, meshes (coarse..fine, reference last),
#: steps (coarse..fine, reference last), fidelity variants, closed form (label, value nN))
def _families(tier: str) -> dict[str, dict]:
    fine = tier == "full"
    fams = {
        "peel_L5": dict(
            title="90-degree peel, L = 5 nm: peak force",
            base=scene("conv_peel_L5", 5.0, "zigzag", "peel", 0.3, 0.005),
            meshes=[0.2, 0.1, 0.05] + ([0.0125] if fine else [0.025]),
            # steps within the peel's limit z0/25 (continuum.ribbon.plan.PEEL_STEP_MAX_OVER_Z0)
            steps=[0.012, 0.006, 0.003] + ([0.00075] if fine else [0.0015]),
            fidelities=["rod"], closed=("2 Gamma0 b (Sec 5.1)", 2 * G0B)),
        "zigzag_constrained_L20": dict(
            title="constrained zigzag slide, L = 20 nm: peak force",
            base=scene("conv_zz_constrained_L20", 20.0, "zigzag", "slide", 0.25, 0.0025, lateral="fixed",
                       normal="fixed"),
            meshes=[2.0, 1.0, 0.5] + ([0.125] if fine else [0.25]),  # within 0.45 lambda_x (plan.check_mesh)
            steps=[0.01, 0.005, 0.0025] + ([0.000625] if fine else [0.00125]),
            fidelities=["chain"], closed=("Eq 22: F_x^max", FX)),
        "zigzag_unconstrained_L20": dict(
            title="unconstrained zigzag slide, L = 20 nm: peak force",
            base=scene("conv_zz_unconstrained_L20", 20.0, "zigzag", "slide", 0.13, 0.0025),
            meshes=[2.0, 1.0, 0.5] + ([0.125] if fine else [0.25]),
            steps=[0.01, 0.005, 0.0025] + ([0.000625] if fine else [0.00125]),
            fidelities=["rod-inplane", "chain"], closed=("Eq 36: F_x^max / 2", 0.5 * FX)),
    }
    if tier == "test":
        fams = {"slide_test": dict(
            title="constrained zigzag slide, L = 5 nm: peak force (test tier)",
            base=scene("conv_test", 5.0, "zigzag", "slide", 0.15, 0.005, lateral="fixed", normal="fixed"),
            meshes=[2.0, 1.0], steps=[0.01, 0.005], fidelities=[],
            closed=("rigid flake tau_xm b L (Sec 5.2)", TAU_X * 5.0))}
    return fams


def _family_jobs(fname: str, fam: dict) -> dict[str, dict]:
    """name -> scene for one family: the mesh x step grid, the reference, auto, fidelity variants."""
    out = {}
    base = fam["base"]
    meshes, steps = fam["meshes"], fam["steps"]
    grid = [(m, s) for m in meshes[:-1] for s in steps[:-1]] + [(meshes[-1], steps[-1])]
    for m, s in grid:
        n = f"{fname}_mesh{m:g}_step{s:g}"
        out[n] = _with(base, name=n, continuum={"mesh_nm": m, "fidelity": "auto"}, loading={"step_nm": s})
    n = f"{fname}_auto"
    out[n] = _with(base, name=n, continuum={"mesh_nm": "auto", "fidelity": "auto"})
    for fid in fam["fidelities"]:
        n = f"{fname}_{fid}"
        out[n] = _with(base, name=n, continuum={"mesh_nm": "auto", "fidelity": fid})
    return out


#: the tiny LAMMPS compare of the quick tier: zigzag, constrained, L = 2.5 nm, 12 load steps
MD_TINY = scene("md_zigzag_constrained_L2.5", 2.5, "zigzag", "slide", 0.15, 0.0125, lateral="fixed",
                normal="fixed", atomistic={"interlayer_file": "CC.KC-full"}, fields_every=3)
#: the same scene in the atomistic-dc fidelity (the substrate as its analytic field): a point of the MD-matched
#: speed family, its error against full MD
MD_DC = "md_dc_zigzag_constrained_L2.5"


def _bench_matrix(kc: str | None, lengths: list[float]) -> dict[str, dict]:
    """The compare matrix of benchmarks/bench_compare.py (its ``scenes()``, imported, not copied)."""
    import importlib.util  # noqa: PLC0415
    path = REPO / "benchmarks" / "bench_compare.py"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the compare matrix of the standard tier is defined there")
    spec = importlib.util.spec_from_file_location("_bench_compare", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    kcs = [kc] if kc else ["CC.KC-full", "CH_taper.KC"]
    return {n: tomllib.loads(text) for n, text in mod.scenes(kcs, lengths).items()}


def plan(tier: str = "quick", *, kc: str | None = None, intralayer: str | None = None) -> list[Job]:
    """Every job of a tier."""
    if tier not in TIERS:
        raise ValueError(f"--tier {tier!r}: allowed {', '.join(TIERS)}")
    jobs = []
    if tier == "test":
        for n, d in {"test_peel_L3": scene("test_peel_L3", 3.0, "zigzag", "peel", 0.4, 0.01),
                     "fig5_zigzag_constrained_L5": scene("fig5_zigzag_constrained_L5", 5.0, "zigzag", "slide",
                                                         0.25, 0.005, lateral="fixed", normal="fixed")}.items():
            jobs.append(Job(n, d))
    else:
        jobs += [Job(n, example(n)) for n in EXAMPLE_NAMES]
        jobs += [Job(n, d) for n, d in _sweeps(tier).items()]
        if plate_available():
            jobs += [Job(n, d) for n, d in _width_sweep(tier).items()]
    for fname, fam in _families(tier).items():
        jobs += [Job(n, d) for n, d in _family_jobs(fname, fam).items()]
    if tier != "test":
        md = {"md_zigzag_constrained_L2.5": MD_TINY}
        if tier in ("standard", "full"):
            md.update(_bench_matrix(kc, [5.0] if tier == "standard" else [5.0, 20.0]))
        for n, d in md.items():
            jobs.append(Job(n, _with(d, name=n, atomistic=_md_options(kc, intralayer)), kind="compare"))
        jobs += [Job(n, d) for n, d in _md_family_jobs(kc, intralayer).items()]
        jobs.append(Job(MD_DC, _with(MD_TINY, name=MD_DC, atomistic={**_md_options(kc, intralayer), "substrate": "dc"}),
                        engine="lammps"))
    return jobs


def _md_options(kc: str | None, intralayer: str | None) -> dict:
    """The [atomistic] keys --kc and --intralayer set (a KC file given as a path is made absolute: the scene files
    are written in the cache)."""
    out = {}
    if kc:
        out["interlayer_file"] = str(Path(kc).resolve()) if Path(kc).is_file() else kc
    if intralayer:
        out["intralayer"] = intralayer
    return out


def _md_family_jobs(kc, intralayer) -> dict[str, dict]:
    """The continuum runs of the MD-matched family: the matched scene at several meshes and steps."""
    base = _matched_base(kc, intralayer)
    out = {}
    for m in (1.0, 0.5, 0.25, 0.125):
        for s in (0.0125, 0.003125):
            n = f"mdfam_mesh{m:g}_step{s:g}"
            out[n] = _with(base, name=n, continuum={"mesh_nm": m}, loading={"step_nm": s})
    out["mdfam_auto"] = _with(base, name="mdfam_auto", continuum={"mesh_nm": "auto"})
    return out


def _matched_base(kc, intralayer) -> dict:
    """The continuum scene matched to MD_TINY (compare's matched_continuum), from a scene file on disk."""
    from .compare import matched_continuum  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    from .scene import dumps_scene, load_scene  # noqa: PLC0415
    d = _with(MD_TINY, atomistic=_md_options(kc, intralayer))
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "md.toml"
        p.write_text(dumps_scene(d))
        cont, _ = matched_continuum(load_scene(p))
    cont.pop("atomistic", None)
    return cont


# ================================================================================================ checks

def _status(ok: bool | None) -> str:
    return "not available" if ok is None else ("pass" if ok else "FAIL")


def est(result: dict, key: str, scale: float = 1.0) -> float | None:
    """The run's estimated abs error of a metric (result.json "error_estimate", validation.accuracy) / scale."""
    e = ((result.get("error_estimate") or {}).get("metrics") or {}).get(key) or {}
    return None if e.get("abs") is None else e["abs"] / scale


def row(rid: str, figure: str, quantity: str, paper, ours, *, unit: str = "", rel=None, abs_=None, lo=None,
        hi=None, below=None, note: str = "", status: str | None = None, run=None, err=None) -> dict:
    """One row of Section 1: the paper's value, ours (± err, the run's own error estimate), tolerance, verdict."""
    tol, ok = "", None
    if ours is not None and not (isinstance(ours, float) and math.isnan(ours)):
        if rel is not None:
            tol, ok = f"±{rel:.3g} rel.", abs(ours - paper) <= rel * abs(paper)
        elif abs_ is not None:
            tol, ok = f"±{abs_:.3g}", abs(ours - paper) <= abs_
        elif lo is not None:
            tol, ok = f"in [{lo:g}, {hi:g}]", lo <= ours <= hi
        elif below is not None:
            tol, ok = f"< {below:g}", ours < below
    out = {"id": rid, "figure": figure, "quantity": quantity, "paper": paper, "ours": ours, "ours_err": err,
           "unit": unit, "tolerance": tol, "status": status or _status(ok), "note": note}
    if run is not None:
        out.update(run)
    return out


def _src(o: rr.Outcome | None, cache: Path) -> dict:
    if o is None:
        return {}
    folder = o.job.folder(cache)
    res = "result.json" if o.job.kind == "run" else "compare.json"
    scene_file = folder / "scene.toml"
    ex = EXAMPLES_DIR / f"{o.job.name}.toml"
    return {"run": o.job.name, "scene_file": str(ex if ex.is_file() and o.job.scene == example(o.job.name)
                                                 else scene_file),
            "result_file": str(folder / res)}


class Results:
    """The answers of a report's jobs by name, with helpers for the section builders."""

    def __init__(self, outcomes: dict[str, rr.Outcome], cache: Path):
        self.o, self.cache = outcomes, Path(cache)

    def planned(self, name: str) -> bool:
        return name in self.o

    def get(self, name: str) -> dict | None:
        o = self.o.get(name)
        return None if o is None else o.answer

    def error(self, name: str) -> str | None:
        o = self.o.get(name)
        return None if o is None else o.error

    def src(self, *names) -> dict:
        d = _src(self.o.get(names[0]), self.cache) if names else {}
        if len(names) > 1:
            d["run"] = ", ".join(names)
        return d

    def curve(self, name: str):
        r = self.get(name)
        c = r["curve"]
        d = np.asarray(c["end_displacement_nm"], float)
        f = {k: np.asarray([np.nan if v is None else v for v in c["force_nN"][k]], float) for k in c["force_nN"]}
        return d, f, np.asarray(c["slip"], bool), r


def _rows_for(R: Results, name: str, builder) -> list[dict]:
    """Rows of one run: [] if it is not in the plan, an error row if it failed, else builder(R)."""
    if not R.planned(name):
        return []
    if R.get(name) is None:
        return [row(f"{name}:error", name, "run", None, None, status="error", note=R.error(name) or "",
                    run=R.src(name))]
    return builder()


# ================================================================================================ Section 1

def _closed_form_rows() -> list[dict]:
    from .analytic import quantities  # noqa: PLC0415
    q = {x.key: x for x in quantities()}
    # tolerances: tests/test_closed_form.py
    spec = [("lambda_z_nm", 0.005, "Eq 13"), ("lambda_x_nm", 0.01, "Eq 24"), ("Gamma0_J_per_m2", 0.005, "Eq 2"),
            ("K_z_inf_N_per_m", 0.1, "Eq 14"), ("eps_xm", 0.00005, "Eq 20"), ("F_xmax_nN", 0.05, "Eq 22"),
            ("tau_ym_over_tau_xm", 0.05, "Sec 3.2"), ("eps_ym", 0.0005, "Eq 30"), ("eps_ym_secondary", 0.0002, "Eq 30"),
            ("theta_c_deg", 0.5, "Eq 44"), ("F_z_peak_nN", 0.05, "Eq 45")]
    rows = []
    for key, tol, eq in spec:
        x = q[key]
        rows.append(row(f"closed:{key}", eq, x.label, x.paper, x.value, unit=x.unit, abs_=tol,
                        run={"run": "closed form", "scene_file": "", "result_file": ""}))
    rows.append(row("closed:Fy_over_Fx", "Eqs 22, 32", "F_y^max / F_x^max (exactly 50 % higher)", 1.5, FY / FX,
                    rel=1e-9, run={"run": "closed form", "scene_file": "", "result_file": ""}))
    g0, kz = IP.gamma0_eV_per_nm2, cf.k_z()
    printed = math.sqrt(4 * g0 / kz)
    rows.append(row("closed:z0_inversion", "Sec 5.1, Eq 12", "z0 from Gamma0 and k_z", Z0, cf.z0_from_stiffness(g0, kz),
                    unit="nm", rel=1e-9, status="paper inconsistent",
                    note=f"the paper prints z0 = sqrt(4 Gamma0/k_z) = {printed:.4f} nm (3.2x too small); its own Eq 12 "
                         f"k_z = 40 Gamma0/z0^2 needs sqrt(40 Gamma0/k_z) = {cf.z0_from_stiffness(g0, kz):.4f} nm, "
                         "which is what we use",
                    run={"run": "closed form", "scene_file": "", "result_file": ""}))
    return rows


def _appendix_rows() -> list[dict]:
    """The Appendix fit: our DC fit of CC.KC-full beside the paper's numbers, and the paper against itself."""
    fit = BUNDLED_FITS / "interface_CC.KC-full" / "fit.json"
    if not fit.is_file():
        return [row("appendix:missing", "Appendix", "interface fit", None, None, status="not available",
                    note=f"{fit} is missing")]
    d = json.loads(fit.read_text())["comparison"]
    ovp, sc = d["ours_vs_paper"], d["paper_self_consistency"]
    src = {"run": "gnrvdw fit interface --kc CC.KC-full (docs/make_fits.py)", "scene_file": "",
           "result_file": str(fit)}
    rows = [
        # tolerances: tests/test_fitting_interface_dc.py (two-point fit of Eq A5)
        row("appendix:W0", "Appendix, Eq A5", "W0(3.34 Å), two-point fit", -38.8, ovp["W0_3p34_meV"][0], unit="meV",
            rel=0.01, run=src,
            note=f"the paper's own A6 with its a0, b0 gives {sc['A6_at_z0_from_a0_b0_meV']:.2f} meV "
                 f"({sc['A6_at_z0_from_a0_b0_meV'] / -38.8 - 1:+.1%}): the Appendix disagrees with itself"),
        row("appendix:W1", "Appendix, Eq A5", "W1(3.34 Å), two-point fit", -3.3, ovp["W1_3p34_meV"][0], unit="meV",
            rel=0.03, run=src,
            note=f"the paper's A7 with its a1, b1 gives {sc['A7_at_z0_from_a1_b1_meV']:.3f} meV "
                 f"({sc['A7_at_z0_from_a1_b1_meV'] / -3.3 - 1:+.1%}); its eps1 = 0.133, beta = 28.7 follow a1, b1 "
                 "(A14), not the stated W1"),
    ]
    for key, label, paper_key in (("A11_epsilon0_from_fits_meV", "eps0 by A11 from the paper's a0..b1", None),
                                  ("A11_epsilon0_from_stated_W0_W1_meV", "eps0 by A11 from the stated W0, W1", None),
                                  ("A13_epsilon0_from_z4_coefficients_meV", "eps0 by A13 from the z^-4 terms", None),
                                  ("A13_epsilon0_from_z10_coefficients_meV", "eps0 by A13 from the z^-10 terms", None)):
        rows.append(row(f"appendix:{key}", "Appendix, Eqs A11-A13", label, 41.1, sc[key], unit="meV",
                        status="paper inconsistent", run=src,
                        note="the paper's stated numbers against each other (no model run): "
                             + "; ".join(sc["findings"][3:4] if "A11" in key else sc["findings"][4:5])))
    rows.append(row("appendix:AB_minimum", "Appendix", "AB minimum of the paper's fitted energy", 3.34,
                    sc["AB_minimum_of_paper_fits_A"], unit="Å", status="paper inconsistent", run=src,
                    note="z0 = 3.34 Å is stated as the equilibrium; the paper's a0..b1 put the minimum elsewhere"))
    b1e = ovp["beta_minus_1_times_epsilon1_meV_direct"]
    rows.append(row("appendix:corrugation", "Appendix, Eq A9", "(beta-1) eps1, direct fit (what sliding depends on)",
                    b1e[1], b1e[0], unit="meV", status="note", run=src,
                    note="eps1 and beta separately depend strongly on the fit (ours "
                         f"{ovp['epsilon1_meV_direct'][0]:.3g} meV and {ovp['beta_direct'][0]:.3g}, the paper's 0.133 "
                         "and 28.7); their combination is stable; no tolerance is claimed"))
    return rows


def _primary_spacing(d, f, frac=0.8):
    """Distance of the first two local maxima at least frac x the largest (None with fewer than two)."""
    i = np.flatnonzero((f[1:-1] > f[:-2]) & (f[1:-1] >= f[2:])) + 1
    i = i[f[i] >= frac * np.nanmax(f)]
    return float(d[i[1]] - d[i[0]]) if len(i) >= 2 else None


def _peak_at(d, f):
    i = int(np.nanargmax(f))
    return i, float(f[i]), float(d[i])


def section_paper(R: Results) -> dict:
    rows = _closed_form_rows() + _appendix_rows()
    figs = []

    def peel_L7():
        d, f, slip, r = R.curve("peel_L7")
        m, src = r["metrics"], R.src("peel_L7")
        i, fp, dp = _peak_at(d, f["normal"])
        return [row("fig3:K0", "Fig 3 / Eq 14", "initial peel stiffness K_z (L = 7 nm)", 14.4,
                    m["initial_stiffness_N_per_m"], unit="N/m", rel=0.03, run=src,
                    err=est(r, "initial_stiffness_N_per_m")),
                row("fig3:peak", "Fig 3", "peak peel force / Gamma0 b", 2.0, fp / G0B, rel=0.05, run=src,
                    err=est(r, "peak_force_nN", G0B)),
                row("fig3:peak_at", "Fig 3", "peak position / z0", 0.41, dp / Z0, rel=0.10, run=src),
                row("fig3:plateau", "Fig 3 / Eq 15", "steady peel force / Gamma0 b (Rivlin)", 1.0,
                    None if m["steady_force_nN"] is None else m["steady_force_nN"] / G0B, rel=0.03, run=src,
                    err=est(r, "steady_force_nN", G0B))]
    rows += _rows_for(R, "peel_L7", peel_L7)

    def complete():
        d, f, slip, r = R.curve("peel_L7_complete")
        L = r["scene"]["ribbon"]["length_nm"]
        late = f["normal"][d >= L + 0.9]
        return [row("fig3a:peeled_off", "Fig 3a", "force after complete peel-off / Gamma0 b (d >= L + 0.9 nm)", 0.0,
                    float(np.nanmax(np.abs(late))) / G0B if late.size else None, below=0.01,
                    run=R.src("peel_L7_complete"))]
    rows += _rows_for(R, "peel_L7_complete", complete)

    # --- Fig 3b: peel stiffness and peak vs L
    peel = _sweep(R, "fig3b_peel_L")
    if peel:
        Ls = sorted(peel)
        K = [R.get(peel[L])["metrics"]["initial_stiffness_N_per_m"] for L in Ls]
        P = [R.get(peel[L])["metrics"]["peak_force_nN"] for L in Ls]
        Lc = np.geomspace(min(Ls), max(Ls), 200)
        figs.append(fig("fig3b", "Fig 3b: peel stiffness and peak force vs length (b = 1 nm)", "L (nm)",
                        "K_z (N/m) / peak (nN)", xscale="log", series=[
                            pts("K_z, ours", Ls, K), line("Eq 14 K_z(L)", Lc, [N_per_m_from_eV_per_nm2(cf.K_z(1.0, x)) for x in Lc]),
                            pts("peak, ours", Ls, P), line("2 Gamma0 b", Lc, [2 * G0B] * len(Lc), dashed=True)]))
        byL = dict(zip(Ls, zip(K, P)))
        src = R.src(*(peel[L] for L in Ls))
        if 5.0 in byL and 10.0 in byL:
            rows += [row("fig3b:K_flat", "Fig 3b", "K_z(5 nm) / K_z(10 nm) (flat for L > 1 nm)", 1.0,
                         byL[5.0][0] / byL[10.0][0], rel=0.01, run=src),
                     row("fig3b:peak_flat", "Fig 3b", "peak(5 nm) / peak(10 nm)", 1.0, byL[5.0][1] / byL[10.0][1],
                         rel=0.01, run=src)]
            if 0.5 in byL:
                rows += [row("fig3b:K_short", "Fig 3b", "K_z(0.5 nm) / K_z(10 nm) (drops below ~1 nm)", None,
                             byL[0.5][0] / byL[10.0][0], below=0.8, run=src),
                         row("fig3b:peak_short", "Fig 3b", "peak(0.5 nm) / peak(10 nm) (smaller below 1 nm)", None,
                             byL[0.5][1] / byL[10.0][1], below=0.7, run=src)]

    # --- Fig 4, 6, 8, 10, 11: the long ribbons
    def zz_c():
        d, f, slip, r = R.curve("slide_zigzag_constrained")
        m, src = r["metrics"], R.src("slide_zigzag_constrained")
        i, fp, dp = _peak_at(d, f["axial"])
        return [row("fig4:peak", "Fig 4 / Eq 22", "constrained zigzag peak / F_x^max (L = 150 nm)", 1.0, fp / FX,
                    rel=0.01, run=src, err=est(r, "peak_force_nN", FX)),
                row("fig4:peak_at", "Fig 4", "peak position (nm), sqrt(3) a / 2", math.sqrt(3) * A / 2, dp,
                    unit="nm", abs_=0.005, run=src),
                row("fig4:period", "Fig 4", "period (nm), sqrt(3) a", math.sqrt(3) * A, m["period_nm"], unit="nm",
                    rel=0.02, run=src, err=est(r, "period_nm"))]
    rows += _rows_for(R, "slide_zigzag_constrained", zz_c)

    def zz_nf():
        d, f, slip, r = R.curve("slide_zigzag_constrained_normal_free")
        m, src = r["metrics"], R.src("slide_zigzag_constrained_normal_free")
        return [row("fig4a:peak", "Fig 4a", "normal free: peak / F_x^max (~10 % lower)", 0.9,
                    float(np.nanmax(f["axial"])) / FX, lo=0.87, hi=0.93, run=src),
                row("fig4d:max_strain", "Fig 4d", "soliton max strain (~1.5 %)", 0.015, m["max_strain"], abs_=0.001,
                    run=src),
                row("fig4d:fwhm", "Fig 4d", "soliton FWHM (nm)", 14.0, m["soliton_fwhm_nm"], unit="nm", abs_=2.0,
                    run=src)]
    rows += _rows_for(R, "slide_zigzag_constrained_normal_free", zz_nf)

    def ac_c():
        d, f, slip, r = R.curve("slide_armchair_constrained")
        src = R.src("slide_armchair_constrained")
        i, fp, dp = _peak_at(d, f["axial"])
        return [row("fig6:peak", "Fig 6 / Eq 32", "constrained armchair peak / F_y^max", 1.0, fp / FY, rel=0.01,
                    run=src, err=est(r, "peak_force_nN", FY)),
                row("fig6:peak_at", "Fig 6", "peak position (nm), a (AA)", A, dp, unit="nm", abs_=0.006, run=src),
                row("fig6:period", "Fig 6", "period (nm), 3a: distance of the primary peaks", 3 * A,
                    _primary_spacing(d, f["axial"]), unit="nm", rel=0.02, run=src,
                    note="the curve covers 1.4 periods, too few for the period_nm metric; measured as in "
                         "test_ribbon_slide: the spacing of the local maxima >= 0.8 of the highest")]
    rows += _rows_for(R, "slide_armchair_constrained", ac_c)
    rows += _rows_for(R, "slide_armchair_constrained_normal_free", lambda: [
        row("fig6a:peak", "Fig 6a", "normal free: peak / F_y^max (~20 % lower)", 0.8,
            float(np.nanmax(R.curve("slide_armchair_constrained_normal_free")[1]["axial"])) / FY, lo=0.76, hi=0.85,
            run=R.src("slide_armchair_constrained_normal_free"))])

    def unc(name, fid, label, norm, paper, rel, period, prel):
        def b():
            d, f, slip, r = R.curve(name)
            src = R.src(name)
            out = [row(f"{fid}:peak", fid.replace("fig", "Fig "), label, paper, float(np.nanmax(f["axial"])) / norm,
                       rel=rel, run=src, err=est(r, "peak_force_nN", norm))]
            if period is not None:
                out.append(row(f"{fid}:period", fid.replace("fig", "Fig "), f"period (nm), {period[0]}", period[1],
                               r["metrics"]["period_nm"], unit="nm", rel=prel, run=src, err=est(r, "period_nm")))
            return out
        return _rows_for(R, name, b)
    rows += unc("slide_zigzag_unconstrained", "fig8", "unconstrained zigzag peak / F_x^max", FX, 0.485, 0.04,
                ("sqrt(3) a / 2", math.sqrt(3) * A / 2), 0.03)
    rows += unc("slide_armchair_unconstrained", "fig10", "unconstrained armchair peak / F_y^max", FY, 0.458, 0.05,
                ("1.5 a", 1.5 * A), 0.03)
    rows += unc("slide_chiral45_unconstrained", "fig11", "unconstrained chiral 45 deg peak / F_x^max", FX, 0.5, 0.04,
                None, None)

    # --- Figs 5, 7, 12: length sweeps of the slides
    for prefix, figid, title, norm, rigid, cmode, plateau in (
            ("fig5_zigzag_constrained_L", "fig5", "Fig 5: constrained zigzag slide vs length", FX, TAU_X,
             "constrained", ("F_x^max (Eq 22)", FX)),
            ("fig7_armchair_constrained_L", "fig7", "Fig 7: constrained armchair slide vs length", FY, TAU_Y,
             "constrained", ("F_y^max (Eq 32)", FY)),
            ("fig12_zigzag_unconstrained_L", "fig12zz", "Fig 12: unconstrained zigzag slide vs length", FX,
             0.5 * TAU_X, "unconstrained", ("0.485 F_x^max (paper)", 0.485 * FX)),
            ("fig12_armchair_unconstrained_L", "fig12ac", "Fig 12: unconstrained armchair slide vs length", FY,
             nN_from_eV_per_nm(cf.rigid_flake_peak(1.0, 1.0, "unconstrained-armchair")), "unconstrained",
             ("0.458 F_y^max (paper)", 0.458 * FY))):
        sw = _sweep(R, prefix)
        if not sw:
            continue
        Ls = sorted(sw)
        P = [R.get(sw[L])["metrics"]["peak_force_nN"] for L in Ls]
        K = [R.get(sw[L])["metrics"]["initial_stiffness_N_per_m"] for L in Ls]
        Lc = np.geomspace(min(Ls), max(Ls), 200)
        rig_label = {"fig5": "rigid flake tau_xm b L", "fig7": "rigid flake tau_ym b L",
                     "fig12zz": "rigid flake 0.5 tau_xm b L (Eq 35)", "fig12ac": "rigid flake 0.568 tau_ym b L (Eq 38)"}
        series = [pts("peak, ours", Ls, P), line(rig_label[figid], Lc, rigid * Lc, dashed=True),
                  line(plateau[0], Lc, [plateau[1]] * len(Lc), dashed=True)]
        if cmode == "constrained":
            series += [pts("K_x (N/m), ours", Ls, K),
                       line("Eq 27 K_x(L) (N/m)", Lc, [N_per_m_from_eV_per_nm2(cf.K_x(1.0, x)) for x in Lc])]
        figs.append(fig(figid, title + " (b = 1 nm)", "L (nm)",
                        "peak (nN) / K_x (N/m)" if cmode == "constrained" else "peak (nN)", xscale="log",
                        yscale="log", series=series))
        by = dict(zip(Ls, P))
        src = R.src(*(sw[L] for L in Ls))
        if 20.0 in by and 40.0 in by:
            rows.append(row(f"{figid}:flat", title.split(":")[0], f"peak(20 nm) / peak(40 nm) ({cmode}, flat for "
                            "L > 20 nm)", 1.0, by[20.0] / by[40.0], rel=0.01, run=src))
        if figid == "fig12ac" and 40.0 in by:
            rows.append(row("fig12ac:plateau", "Fig 12", "unconstrained armchair plateau peak(40 nm) / F_y^max",
                            0.458, by[40.0] / FY, rel=0.05, run=src))
        # short ribbons slide like rigid flakes (Sec 5.2; tolerances of test_ribbon_slide)
        tol5 = {"fig5": 0.03, "fig12zz": 0.08}.get(figid)
        if tol5 is not None and 5.0 in by:
            rows.append(row(f"{figid}:rigid5", title.split(":")[0], f"peak(5 nm) / rigid flake ({rig_label[figid]})",
                            1.0, by[5.0] / (rigid * 5.0), rel=tol5, run=src))
        if figid == "fig5" and 2.0 in by:
            rows.append(row("fig5:rigid2", "Fig 5", "peak(2 nm) / tau_xm b L", 1.0, by[2.0] / (TAU_X * 2.0),
                            rel=0.005, run=src))

    # --- Fig 13: needs the plate model
    rows += _fig13(R, figs)

    # --- Figs 15-17: peeling with the end fixed, sliding with the end lifted; Eqs 44-45
    def pf_zz():
        d, f, slip, r = R.curve("peel_fixed_zigzag_L100")
        src = R.src("peel_fixed_zigzag_L100")
        ks = np.flatnonzero(slip)
        i, fz, dz = _peak_at(d, f["normal"])
        k = int(ks[0]) if ks.size else None
        out = [row("fig15:K0", "Fig 15 / Eq 14", "initial stiffness (N/m)", 14.4, r["metrics"]["initial_stiffness_N_per_m"],
                   unit="N/m", rel=0.03, run=src),
               row("fig15:first_slip", "Fig 15", "first slip at delta_z (nm), ~0.6", 0.6,
                   None if k is None else float(d[k]), unit="nm", lo=0.5, hi=0.7, run=src),
               row("fig15:Fz_peak", "Fig 15 / Eq 45", "peak peel force F_z (nN)", 1.2, fz, unit="nN", abs_=0.1, run=src),
               row("fig15:Fx_at_peak", "Fig 15", "axial force at the F_z peak / F_x^max", 0.485,
                   float(f["axial"][i]) / FX, rel=0.06, run=src,
                   note="measured 0.507 at convergence: the end's lateral motion is fixed, which stiffens the "
                        "snake-like relaxation near the grip"),
               row("fig15:theta_c", "Fig S11b / Eq 44", "critical angle (deg)", 24.0, r["metrics"]["critical_angle_deg"],
                   unit="deg", abs_=2.0, run=src)]
        if k is not None and k > 0 and r["metrics"]["critical_angle_deg"] is not None:
            fx_ev = float(f["axial"][k - 1]) / EV_PER_NM_IN_NN
            th44 = cf.critical_angle_deg(fx_ev, 1.0)
            out.append(row("eq44:self", "Eq 44", "critical angle by Eq 44 from our F_x at the first slip (deg)",
                           24.0, th44, unit="deg", abs_=2.0, run=src,
                           note=f"our measured angle {r['metrics']['critical_angle_deg']:.3g} deg is within "
                                f"{abs(th44 - r['metrics']['critical_angle_deg']):.2g} deg of Eq 44 with our own "
                                "force (the test allows 2 deg)"))
            out.append(row("eq45:self", "Eq 45", "F_z^peak by Eq 45 from our F_x at the first slip (nN)", 1.2,
                           nN_from_eV_per_nm(cf.F_z_peak(fx_ev, 1.0)), unit="nN", abs_=0.1, run=src))
        return out
    rows += _rows_for(R, "peel_fixed_zigzag_L100", pf_zz)

    def pf_ac():
        d, f, slip, r = R.curve("peel_fixed_armchair_L100")
        src = R.src("peel_fixed_armchair_L100")
        pre = [float(f["normal"][k - 1]) for k in np.flatnonzero(slip) if k > 0]
        sec = min(pre[1:], key=lambda p: abs(p - 1.2)) if len(pre) > 1 else None
        return [row("fig16:primary", "Fig 16 / Eq 45", "armchair primary peak peel force (nN)", 1.4,
                    max(pre) if pre else None, unit="nN", abs_=0.1, run=src),
                row("fig16:secondary", "Fig 16 / Eq 45", "armchair secondary peak peel force (nN)", 1.2, sec,
                    unit="nN", abs_=0.06, run=src)]
    rows += _rows_for(R, "peel_fixed_armchair_L100", pf_ac)

    def lifted(name, fid, norm, paper, label):
        def b():
            d, f, slip, r = R.curve(name)
            on = d > 0
            src = R.src(name)
            out = [row(f"{fid}:peak", "Fig " + fid[3:], label, paper, float(np.nanmax(f["axial"][on])) / norm,
                       rel=0.04, run=src)]
            if fid == "fig17a":
                out.append(row("fig17a:Fz", "Fig 17a", "normal reaction peak (nN), as in Fig 15", 1.2,
                               float(np.nanmax(f["normal"][on])), unit="nN", abs_=0.1, run=src))
            else:
                out[0]["note"] = "tolerance of the zigzag case (test_ribbon_peel), the paper gives no number"
            return out
        return _rows_for(R, name, b)
    rows += lifted("slide_lifted_zigzag_L100", "fig17a", FX, 0.485, "lifted zigzag slide peak / F_x^max")
    rows += lifted("slide_lifted_armchair_L100", "fig17b", FY, 0.458, "lifted armchair slide peak / F_y^max")

    # curves of the paper's figures next to the closed forms
    for name, comp, label in (("peel_L7", "normal", "Fig 3: peel L = 7 nm"),
                              ("slide_zigzag_constrained", "axial", "Fig 4: constrained zigzag L = 150 nm"),
                              ("slide_zigzag_unconstrained", "axial", "Fig 8: unconstrained zigzag L = 150 nm"),
                              ("peel_fixed_zigzag_L100", None, "Fig 15: peel with the end fixed, zigzag"),
                              ("slide_lifted_armchair_L100", None, "Fig 17b: lifted armchair slide")):
        if R.get(name) is None:
            continue
        d, f, slip, r = R.curve(name)
        comps = [comp] if comp else ["axial", "normal"]
        series = [line(f"F_{c} ours", d, f[c]) for c in comps]
        if comp == "axial" and "zigzag_constrained" in name:
            series.append(line("Eq 21", d, nN_from_eV_per_nm(cf.F_x(np.minimum(d, math.sqrt(3) * A / 2), 1.0)),
                               dashed=True))
        figs.append(fig(f"curve_{name}", label, "end displacement (nm)", "force (nN)", series=series))
    npass = sum(r["status"] == "pass" for r in rows)
    nfail = sum(r["status"] == "FAIL" for r in rows)
    return {"id": "paper", "title": "1. The paper reproduced",
            "intro": f"{npass} rows pass, {nfail} fail; every other row says why it has no verdict. Paper values "
                     "are for b = 1 nm at the paper's parameters (eps0 41.1 meV, eps1 0.133 meV, beta 28.7, "
                     "Et 345 N/m, nu 0.16, D 1.5 eV); tolerances are those of the test suite.",
            "rows": rows, "figures": figs}


def _fig13(R: Results, figs: list) -> list[dict]:
    """Peak per width vs width on the plate model (Fig 13), or a row that says the plate model is missing."""
    if not plate_available():
        return [row("fig13:width", "Fig 13", "peak vs width (unconstrained, L = 100 nm)", None, None,
                    status="not available", note="needs the plate model ([continuum] fidelity = \"plate\"); "
                    "continuum.plate is not importable here")]
    rows, series = [], []
    for orient, paper, label in (("zigzag", 2.7, "F_x^peak / b"), ("armchair", 3.83, "F_y^peak / b")):
        by = {}
        for n in R.o:
            if n.startswith(f"fig13_{orient}_b") and R.get(n) is not None:
                by[float(n.rsplit("_b", 1)[1])] = (n, R.get(n)["metrics"]["peak_force_nN"])
        if not by:
            continue
        bs = sorted(by)
        per_b = [by[b][1] / b for b in bs]
        limit = _wide_sheet_limit_N_per_m(orient)
        series += [pts(f"{orient}, ours (nN/nm = N/m)", bs, per_b),
                   line(f"{orient}, paper ~{paper} N/m", bs, [paper] * len(bs), dashed=True),
                   line(f"{orient}, b -> infinity limit {limit:.3g} N/m", bs, [limit] * len(bs), dashed=True)]
        # the paper gives "around" values and a slight rise with width (Fig S10): no tolerance is claimed
        rows.append(row(f"fig13:{orient}", "Fig 13", f"{orient}: peak per width at b = {bs[-1]:g} nm (N/m)", paper,
                        per_b[-1], unit="N/m", status="note", run=R.src(*(by[b][0] for b in bs)),
                        note="the paper: ~2.7 (zigzag) and ~3.83 N/m (armchair), quasi-linear in b; "
                             f"ours over b = {', '.join(f'{b:g}' for b in bs)} nm: "
                             + ", ".join(f"{v:.3g}" for v in per_b)
                             + f"; the infinitely wide sheet's limit (continuum.plate.wide_sheet_peak): {limit:.3g}"))
    if series:
        figs.append(fig("fig13", "Fig 13: peak force per width vs width (plate model, L = 100 nm)", "b (nm)",
                        "peak / b (N/m)", series=series))
    return rows


@functools.lru_cache(maxsize=None)
def _wide_sheet_limit_N_per_m(orient: str) -> float:
    """Fig. 13's b -> infinity: the first peak per width of the sheet uniform across its width (~3 s armchair)."""
    from gnrvdw.continuum.plate import wide_sheet_peak  # noqa: PLC0415
    return wide_sheet_peak(0.0 if orient == "zigzag" else 90.0, h_nm=0.5, tol_nm=1e-5).peak_per_width_N_per_m


def _sweep(R: Results, prefix: str) -> dict[float, str]:
    """L -> run name of the finished runs of a sweep."""
    out = {}
    for name in R.o:
        if name.startswith(prefix) and R.get(name) is not None:
            out[float(name[len(prefix):])] = name
    return out


def fig(fid, title, xlabel, ylabel, *, series, xscale="linear", yscale="linear", **kw) -> dict:
    return {"id": fid, "title": title, "xlabel": xlabel, "ylabel": ylabel, "xscale": xscale, "yscale": yscale,
            "series": series, **kw}


def _list(v):
    return [None if (x is None or (isinstance(x, float) and not math.isfinite(x))) else float(x) for x in v]


def pts(label, x, y, **kw) -> dict:
    return {"label": label, "x": _list(x), "y": _list(y), "kind": "points", **kw}


def line(label, x, y, dashed=False, **kw) -> dict:
    return {"label": label, "x": _list(x), "y": _list(y), "kind": "dashed" if dashed else "line", **kw}


# ================================================================================================ Section 2

def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def section_md(R: Results) -> dict:
    from .compare import TOLERANCES  # noqa: PLC0415
    blocks = []
    for name, o in R.o.items():
        if o.job.kind != "compare":
            continue
        src = R.src(name)
        ans = o.answer
        if ans is None:
            blocks.append({"name": name, "error": o.error, **src})
            continue
        metrics = []
        cont = _read_json(Path(ans["runs"].get("continuum", {}).get("folder", "")) / "result.json")
        for key, m in (ans.get("metrics") or {}).items():
            metrics.append({"metric": key, "continuum": m.get("continuum"), "md": m.get("lammps"),
                            "continuum_err": est(cont, key) if cont else None,
                            "ratio": m.get("ratio"), "difference_nm": m.get("difference_nm"),
                            "tolerance": m.get("tolerance", m.get("tolerance_nm")),
                            "status": {True: "pass", False: "FAIL", None: "n/a"}[m.get("pass")]})
        runs = ans["runs"]
        blocks.append({"name": name, **src, "image_file": str(Path(src["result_file"]).parent / "compare.png"),
                       "metrics": metrics, "passed": ans.get("passed"),
                       "wall_s": {e: runs[e]["wall_s"] for e in runs},
                       "matched": {k: ans["matched"].get(k) for k in ("n_carbon", "matched_width_nm", "grip_nm")},
                       "sources": ans["matched"].get("sources", {})})
    return {"id": "md", "title": "2. Continuum vs MD on matched scenes",
            "intro": "Each scene run by LAMMPS (REBO ribbon, Kolmogorov-Crespi interface) and by the continuum "
                     "model on matched terms (interface fitted to the same KC file, cutoff and taper; elastic "
                     "constants of the MD ribbon potential; width N_C A0 / L; a rigid grip segment of the MD grip's "
                     "length). Ratio = continuum / MD; tolerances "
                     + ", ".join(f"{k} {v:.0%}" for k, v in TOLERANCES.items()) + ", first slip within two steps.",
            "compares": blocks}


# ================================================================================================ Section 3

def _err(v, ref):
    if v is None or ref in (None, 0):
        return None
    return abs(v / ref - 1.0)


def pareto(points: list[dict]) -> list[dict]:
    """The points no other point beats in both time (CPU seconds) and error."""
    pts_ = sorted((p for p in points if p["error"] is not None and p["time_s"] is not None),
                  key=lambda p: (p["time_s"], p["error"]))
    front, best = [], math.inf
    for p in pts_:
        if p["error"] < best:
            front.append(p)
            best = p["error"]
    return front


def _closed_form_s(fn) -> float:
    n, t0 = 2000, time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def _family(fname: str, title: str, points: list[dict], ref_label: str, note: str) -> dict:
    """One family of Section 3: its points, the Pareto front, the cheapest fidelity per error goal, auto's place."""
    thresholds = (0.01, 0.03, 0.10)
    cand = [p for p in points if not p.get("reference") and p["error"] is not None]
    cheapest = []
    for t in thresholds:
        ok = [p for p in cand if p["error"] <= t]
        best = min(ok, key=lambda p: p["time_s"]) if ok else None
        cheapest.append({"threshold": t, "fidelity": best["fidelity"] if best else None,
                         "time_s": best["time_s"] if best else None, "error": best["error"] if best else None})
    front = pareto(cand)
    for p in points:
        p["on_front"] = any(p is q for q in front)
    auto = next((p for p in points if p.get("auto")), None)
    where = None
    if auto is not None and auto["error"] is not None:
        if auto["on_front"]:
            where = (f"mesh_nm = \"auto\" ({auto['fidelity']}) is on the Pareto front: error {auto['error']:.2%} in "
                     f"{auto['time_s']:.3g} s.")
        else:
            better = [p for p in front if p["error"] <= auto["error"]]
            if better:
                b = min(better, key=lambda p: p["time_s"])
                where = (f"mesh_nm = \"auto\" is off the front: error {auto['error']:.2%} in {auto['time_s']:.3g} s; "
                         f"{b['fidelity']} reaches {b['error']:.2%} in {b['time_s']:.3g} s "
                         f"({auto['time_s'] / b['time_s']:.2g}x less time).")
            else:
                where = f"mesh_nm = \"auto\": error {auto['error']:.2%} in {auto['time_s']:.3g} s."
    series = []
    for kind, lab in (("closed form", "closed form"), ("continuum", "continuum, fidelity auto (mesh, step)"),
                      ("fidelity", "continuum, another [continuum] fidelity"), ("md", "MD"),
                      ("md-dc", "MD-dc (substrate field)")):
        sel = [p for p in cand if p["kind"] == kind]
        if sel:
            series.append(pts(lab, [p["time_s"] for p in sel], [max(p["error"], 1e-6) for p in sel]))
    if front:
        series.append({"label": "Pareto front", "x": _list([p["time_s"] for p in front]),
                       "y": _list([max(p["error"], 1e-6) for p in front]), "kind": "front"})
    if auto is not None and auto["error"] is not None:
        series.append(pts('mesh_nm = "auto"', [auto["time_s"]], [max(auto["error"], 1e-6)], marker="*"))
    return {"id": fname, "title": title, "reference": ref_label, "note": note, "points": points,
            "cheapest": cheapest, "auto": where,
            "figure": fig(f"pareto_{fname}", title, "CPU time (s)", "relative error (floor 1e-6)", xscale="log",
                          yscale="log", series=series, hlines=[0.01, 0.03, 0.10])}


def _point(R: Results, n: str, fidelity: str, kind: str, value, ref_v, *, auto=False, reference=False) -> dict:
    o = R.o[n]
    r = o.answer
    t = rr.timing(o.job, R.cache)
    return {"fidelity": fidelity, "kind": kind, "run": n, "key": o.job.key, "time_s": t.get("cpu_s", r["wall_s"]),
            "wall_s": r["wall_s"], "value": value, "error": 0.0 if reference else _err(value, ref_v),
            "reference": reference, "auto": auto, "scene_file": str(o.job.folder(R.cache) / "scene.toml"),
            "result_file": str(o.job.folder(R.cache) / "result.json")}


def _dedup(points: list[dict]) -> list[dict]:
    """One point per run (mesh_nm = "auto" may be the very run of a grid point): keep the first, merge the labels."""
    out, seen = [], {}
    for p in points:
        k = p.get("key")
        if k and k in seen:
            q = seen[k]
            q["auto"] = q["auto"] or p["auto"]
            q["reference"] = q["reference"] or p["reference"]
            q["fidelity"] += f" (= {p['fidelity']})"
            continue
        if k:
            seen[k] = p
        out.append(p)
    return out


def section_speed(R: Results, tier: str) -> dict:
    fams = []
    for fname, fam in _families(tier).items():
        names = _family_jobs(fname, fam)
        ref_name = f"{fname}_mesh{fam['meshes'][-1]:g}_step{fam['steps'][-1]:g}"
        ref = R.get(ref_name)
        if ref is None:
            continue
        ref_v = ref["metrics"]["peak_force_nN"]
        points = []
        for n in names:
            r = R.get(n)
            if r is None:
                continue
            c, step = r["scene"]["continuum"], r["scene"]["loading"]["step_nm"]
            used = r["model"].get("fidelity", "rod")       # what "auto" chose, or what the scene asked for
            if n.endswith("_auto"):
                fid, kind = (f"auto ({used}), mesh auto ({r['model'].get('mesh_nm', 0):.3g} nm), step {step:g}",
                             "continuum")
            elif c.get("fidelity", "auto") != "auto":
                fid, kind = f"{c['fidelity']}, mesh auto, step {step:g}", "fidelity"
            else:
                fid, kind = f"{used}, mesh {c['mesh_nm']:g}, step {step:g}", "continuum"
            points.append(_point(R, n, fid, kind, r["metrics"]["peak_force_nN"], ref_v, auto=n.endswith("_auto"),
                                 reference=n == ref_name))
        label, value = fam["closed"]
        t = _closed_form_s(lambda: cf.F_x_max(1.0))
        points.append({"fidelity": f"closed form: {label}", "kind": "closed form", "run": "closed form",
                       "time_s": t, "wall_s": t, "value": value, "error": _err(value, ref_v), "reference": False,
                       "auto": False, "result_file": ""})
        fams.append(_family(fname, fam["title"], _dedup(points), f"the finest continuum run ({ref_name}: "
                            f"{ref_v:.5g} nN)", "continuum convergence: error against the finest mesh and step"))
    # the MD-matched family: error against MD
    name = "md_zigzag_constrained_L2.5"
    if R.get(name) is not None and R.get(name).get("metrics"):
        o = R.o[name]
        folder = o.job.folder(R.cache)
        md_res = json.loads((folder / "lammps" / "result.json").read_text())
        ref_v = md_res["metrics"]["peak_force_nN"]
        t = rr.timing(o.job, R.cache)
        points = [{"fidelity": "MD (LAMMPS, REBO + KC)", "kind": "md", "run": name, "key": o.job.key,
                   "time_s": t.get("cpu_s_engines") or md_res["wall_s"], "wall_s": md_res["wall_s"], "value": ref_v,
                   "error": 0.0, "reference": True, "auto": False, "scene_file": str(folder / "scene.toml"),
                   "result_file": str(folder / "lammps" / "result.json")}]
        if R.get(MD_DC) is not None and R.get(MD_DC).get("metrics"):
            points.append(_point(R, MD_DC, "MD-dc (LAMMPS, REBO in the substrate's DC field)", "md-dc",
                                 R.get(MD_DC)["metrics"]["peak_force_nN"], ref_v))
        for n in R.o:
            if not n.startswith("mdfam_") or R.get(n) is None:
                continue
            r = R.get(n)
            c = r["scene"]["continuum"]
            mesh = f"auto ({r['model'].get('mesh_nm', 0):.3g} nm)" if c["mesh_nm"] == "auto" else f"{c['mesh_nm']:g}"
            used = r["model"].get("fidelity", "rod")
            points.append(_point(R, n, f"{used}, mesh {mesh}, step {r['scene']['loading']['step_nm']:g}", "continuum",
                                 r["metrics"]["peak_force_nN"], ref_v, auto=n == "mdfam_auto"))
        cont = tomllib.loads((folder / "continuum_scene.toml").read_text())
        ipm = InterfaceParams.from_mapping(cont["interface"])
        b, L = cont["ribbon"]["width_nm"], cont["ribbon"]["length_nm"]
        rig = nN_from_eV_per_nm(cf.rigid_flake_peak(b, L, "constrained-zigzag", ipm))
        t = _closed_form_s(lambda: cf.rigid_flake_peak(b, L, ip=ipm))
        points.append({"fidelity": "closed form: rigid flake tau_xm b L (matched parameters)", "kind": "closed form",
                       "run": "closed form", "time_s": t, "wall_s": t, "value": rig, "error": _err(rig, ref_v),
                       "reference": False, "auto": False, "result_file": ""})
        fams.append(_family(name, "MD-matched constrained zigzag slide, L = 2.5 nm: peak force", _dedup(points),
                            f"MD ({ref_v:.4g} nN)", "error against MD; the continuum on the compare's matched "
                            "parameters; MD time: CPU seconds of the compare's engine processes"))
    return {"id": "speed", "title": "3. Speed against error", "families": fams,
            "intro": "Every fidelity that can answer a scene family as a point (CPU seconds of the solve, relative "
                     "error of the family's quantity). Continuum families: error against the finest continuum run "
                     "(its own convergence); the MD-matched family: error against MD. Times are single runs; CPU "
                     "seconds rather than wall time, because this machine is shared (Section 5 has its load and "
                     "every run's wall time)."}


# ================================================================================================ Section 4

def section_hard(R: Results) -> dict:
    rows = []
    for L, name in sorted(_sweep(R, "fig5_zigzag_constrained_L").items()):
        d, f, slip, r = R.curve(name)
        F = f["axial"]
        i = int(np.nanargmax(F))
        ks = [k for k in np.flatnonzero(slip) if k > 0]
        k_big = max(ks, key=lambda k: F[k - 1] - F[k], default=None)   # the largest drop at a slip
        snap = bool(ks) and F[k_big - 1] > 0.2 * F[i]
        expect = ("snap (Sec 5.2): the soliton meets the free end before it is fully formed - a slip while the "
                  "force is still > 20 % of the peak" if 10 <= L < 50
                  else "smooth, ~sinusoidal: slides like a rigid flake" if L <= 5 else "a soliton forms and glides")
        seen = (f"{len(ks)} slip{'s' if len(ks) > 1 else ''}; at {d[k_big]:.3g} nm the force drops from "
                f"{F[k_big - 1]:.3g} to {F[k_big]:.3g} nN" if ks else "no slip: smooth")
        consistent = snap if 10 <= L < 50 else (not snap if L <= 5 else None)
        rows.append({"id": f"hard:snap_L{L:g}", "case": f"constrained zigzag slide, L = {L:g} nm",
                     "expected": expect, "seen": seen + f"; peak {F[i]:.3g} nN at {d[i]:.3g} nm",
                     "status": {True: "consistent", False: "differs", None: "-"}[consistent], **R.src(name)})
    if R.get("peel_L7_complete") is not None:
        d, f, slip, r = R.curve("peel_L7_complete")
        late = f["normal"][d >= 7.9]
        v = float(np.nanmax(np.abs(late))) / G0B if late.size else None
        rows.append({"id": "hard:peel_off", "case": "complete peel-off, L = 7 nm", "expected":
                     "the force falls from the plateau Gamma0 b to zero once the tail leaves the substrate",
                     "seen": f"|F| <= {v:.2%} of Gamma0 b beyond d = L + 0.9 nm; all states stable: "
                             f"{all(r['curve']['stable'])}",
                     "status": "consistent" if v is not None and v < 0.01 else "differs", **R.src("peel_L7_complete")})
    peel = _sweep(R, "fig3b_peel_L")
    if 0.5 in peel and 10.0 in peel:
        a, b = R.get(peel[0.5])["metrics"], R.get(peel[10.0])["metrics"]
        rows.append({"id": "hard:very_short_peel", "case": "very short ribbon peeled, L = 0.5 nm",
                     "expected": "below ~1 nm the peel stiffness and the peak drop (Eq 14 with L < lambda_z)",
                     "seen": f"K_z {a['initial_stiffness_N_per_m']:.3g} vs {b['initial_stiffness_N_per_m']:.3g} N/m, "
                             f"peak {a['peak_force_nN']:.3g} vs {b['peak_force_nN']:.3g} nN (L = 10 nm)",
                     "status": "consistent" if a["peak_force_nN"] < 0.7 * b["peak_force_nN"] else "differs",
                     **R.src(peel[0.5])})
    for prefix, tau, lab, tol in (("fig5_zigzag_constrained_L", TAU_X, "tau_xm b L", {2.0: 0.005, 5.0: 0.03}),
                                  ("fig12_zigzag_unconstrained_L", 0.5 * TAU_X, "0.5 tau_xm b L (Eq 35)",
                                   {5.0: 0.08})):
        for L, name in sorted(_sweep(R, prefix).items()):
            if L > 5:
                continue
            pk = R.get(name)["metrics"]["peak_force_nN"]
            t = tol.get(L)
            cons = "unconstrained" if "unconstrained" in prefix else "constrained"
            rows.append({"id": f"hard:rigid_{cons}_L{L:g}", "case": f"rigid-flake slide, L = {L:g} nm ({cons})",
                         "expected": f"peak = {lab} = {tau * L:.4g} nN" + (f" (±{t:.1%})" if t else ""),
                         "seen": f"peak {pk:.4g} nN ({pk / (tau * L) - 1:+.2%})",
                         "status": ("consistent" if abs(pk / (tau * L) - 1) <= t else "differs") if t else "-",
                         **R.src(name)})
    failed = [n for n, o in R.o.items() if o.answer is None]
    unstable = [n for n, o in R.o.items() if o.answer is not None and o.job.kind == "run"
                and not all(o.answer["curve"]["stable"])]
    rows.append({"id": "hard:stability", "case": "every run of this report", "expected":
                 "every run finishes; every recorded state is a stable equilibrium",
                 "seen": f"{len(failed)} failed" + (f" ({', '.join(failed)})" if failed else "")
                 + f"; {len(unstable)} with unstable states" + (f" ({', '.join(unstable)})" if unstable else ""),
                 "status": "consistent" if not failed and not unstable else "differs"})
    return {"id": "hard", "title": "4. Hard cases", "rows": rows,
            "intro": "What the continuum runs show where the physics changes character, next to what each case "
                     "expects (Sec 5.1, 5.2)."}


# ================================================================================================ Section 5

def environment(load_before) -> dict:
    import importlib.metadata as md  # noqa: PLC0415
    pk = {}
    for p in ("numpy", "scipy", "matplotlib", "ase", "MDAnalysis", "lammps", "tqdm", "mpich"):
        try:
            pk[p] = md.version(p)
        except md.PackageNotFoundError:
            pk[p] = None
    cpu = platform.processor() or platform.machine()
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def git(*a):
        try:
            return subprocess.run(["git", *a], cwd=REPO, capture_output=True, text=True, timeout=10).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""
    return {"python": sys.version.split()[0], "gnrvdw": package_version(), "packages": pk,
            "platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(), "usable_cores": rr.cpu_count(),
            "load_average_start": load_before, "load_average_end": list(os.getloadavg()),
            "git_commit": git("rev-parse", "HEAD"), "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
            "host": platform.node()}


# ================================================================================================ report

def report(out_dir: str | Path = "report", *, tier: str = "quick", workers: int = 1, kc: str | None = None,
           intralayer: str | None = None, cache: str | Path | None = None, progress: bool = True,
           only: tuple[str, ...] | None = None) -> dict:
    """Run (what is missing of) a tier and write out_dir/index.html and out_dir/report.json.

    only: keep just the jobs whose name starts with one of these (for the tests: a reduced report).
    """
    from .report_html import render  # noqa: PLC0415
    t0 = time.perf_counter()
    load0 = list(os.getloadavg())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache = Path(cache) if cache is not None else out / "cache"
    rr.clean_stale(cache)
    jobs = plan(tier, kc=kc, intralayer=intralayer)
    if only is not None:
        jobs = [j for j in jobs if j.name.startswith(tuple(only))]
    outcomes = rr.run_all(jobs, cache, workers=workers, progress=progress)
    R = Results(outcomes, cache)
    secs = [section_paper(R), section_md(R), section_speed(R, tier), section_hard(R)]
    runs = [{"run": n, "kind": o.job.kind, "engine": o.job.engine if o.job.kind == "run" else "continuum + lammps",
             "key": o.job.key, "reused": o.reused, "error": o.error,
             "cpu_s": rr.timing(o.job, cache).get("cpu_s" if o.job.kind == "run" else "cpu_s_engines"),
             "wall_s": (o.answer or {}).get("wall_s") if o.job.kind == "run" else
             (sum(v["wall_s"] for v in (o.answer or {}).get("runs", {}).values()) if o.answer else None),
             **_src(o, cache)} for n, o in outcomes.items()]
    env = environment(load0)
    doc = {"schema": SCHEMA, "tier": tier, "created_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
           "options": {"workers": workers, "kc": kc, "intralayer": intralayer, "cache": str(cache),
                       "only": list(only) if only is not None else None},
           "counts": {"runs": len(runs), "ran": sum(not r["reused"] and not r["error"] for r in runs),
                      "reused": sum(r["reused"] for r in runs), "failed": sum(bool(r["error"]) for r in runs)},
           "sections": secs + [{"id": "env", "title": "5. Environment", "environment": env, "runs": runs}]}
    doc["wall_s"] = time.perf_counter() - t0
    render(doc, out)
    doc["wall_s"] = time.perf_counter() - t0
    from gnrvdw.files import atomic_write_text  # noqa: PLC0415
    atomic_write_text(out / "report.json", json.dumps(doc, indent=1, default=str) + "\n")
    return doc


def all_rows(doc: dict) -> list[dict]:
    """Every row with an id of a report document (Sections 1 and 4), for checks against the page."""
    return [r for s in doc["sections"] for r in s.get("rows", [])]
