"""The plan of a report: the tiers, the scenes of each and the jobs that answer them.

Tiers: ``test`` (a handful of tiny runs, for the tests only), ``quick`` (every paper row, the sweeps, the
convergence families and one tiny LAMMPS compare), ``standard`` (+ the L = 5 nm compare matrix of
:mod:`gnrvdw.validation.matrix`), ``full`` (+ the L = 20 nm matrix, longer sweeps, finer convergence).
"""

from __future__ import annotations

import json
import tempfile
import tomllib
from pathlib import Path

import gnrvdw.validation.matrix as matrix
from ..compare import matched_continuum
from ..scene import dumps_scene, load_scene
from .claims import FX, G0B, TAU_X
from .results import example
from .runs import Job

TIERS = ("test", "quick", "standard", "full")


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


EXAMPLE_NAMES = ["peel_L7", "peel_L7_complete", "slide_zigzag_constrained", "slide_zigzag_constrained_normal_free",
                 "slide_armchair_constrained", "slide_armchair_constrained_normal_free", "slide_zigzag_unconstrained",
                 "slide_armchair_unconstrained", "slide_chiral45_unconstrained", "peel_fixed_zigzag_L100",
                 "peel_fixed_armchair_L100", "slide_lifted_zigzag_L100", "slide_lifted_armchair_L100"]

#: sweeps (paper figure, scene factory, lengths by tier)
SWEEP_L = {"quick": [0.5, 1.0, 2.0, 5.0, 10.0], "full": [0.25, 0.5, 0.75, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0]}
SLIDE_L = {"quick": [2.0, 5.0, 10.0, 20.0, 40.0], "full": [1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0]}


def length_sweeps(tier: str) -> dict[str, dict]:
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


WIDTHS = {"quick": [1.0, 2.0, 5.0], "full": [1.0, 2.0, 3.0, 5.0, 7.5, 10.0]}


def width_sweep(tier: str) -> dict[str, dict]:
    """Fig 13: unconstrained slides of L = 100 nm ribbons of several widths on the plate model."""
    out = {}
    for orient, end in (("zigzag", 0.13), ("armchair", 0.3)):
        for b in WIDTHS["full" if tier == "full" else "quick"]:
            n = f"fig13_{orient}_b{b:g}"
            out[n] = scene(n, 100.0, orient, "slide", end, 0.0025, width=b, continuum={"fidelity": "plate"})
    return out


#: convergence families of Section 3: name -> (title, base scene, metric, meshes (coarse..fine, reference last),
#: steps (coarse..fine, reference last), fidelity variants, closed form (label, value nN))
def families(tier: str) -> dict[str, dict]:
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


def family_jobs(fname: str, fam: dict) -> dict[str, dict]:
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


def _compare_matrix(kc: str | None, lengths: list[float]) -> dict[str, dict]:
    """The compare matrix (gnrvdw.validation.matrix) as scene mappings."""
    kcs = [kc] if kc else ["CC.KC-full", "CH_taper.KC"]
    return {n: tomllib.loads(text) for n, text in matrix.scenes(kcs, lengths).items()}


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
        jobs += [Job(n, d) for n, d in length_sweeps(tier).items()]
        jobs += [Job(n, d) for n, d in width_sweep(tier).items()]
    for fname, fam in families(tier).items():
        jobs += [Job(n, d) for n, d in family_jobs(fname, fam).items()]
    if tier != "test":
        md = {"md_zigzag_constrained_L2.5": MD_TINY}
        if tier in ("standard", "full"):
            md.update(_compare_matrix(kc, [5.0] if tier == "standard" else [5.0, 20.0]))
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
    d = _with(MD_TINY, atomistic=_md_options(kc, intralayer))
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "md.toml"
        p.write_text(dumps_scene(d))
        cont, _ = matched_continuum(load_scene(p))
    cont.pop("atomistic", None)
    return cont


