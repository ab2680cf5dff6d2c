"""Error estimate of a continuum run's headline metrics: one coarser rerun in memory and Richardson.

``error_estimate(scene, metrics)`` reruns the scene with every mesh spacing and the load step doubled
(``continuum.ribbon.plan.coarsened`` for the mesh, "auto" or pinned alike; the step capped at the engine's
limit, then only the mesh is coarsened) and estimates the error of each metric m of the run as

    |m - m_coarse| / (2^p - 1)

with p the order measured for the combined refinement (mesh and step halved together), ORDERS below.  The
period is read between recorded peaks, so its error is at least one load step.  What it returns is
``result.json["error_estimate"]`` (docs/result.md).

Measured orders (examples/*.toml, metrics at scales 2, 1, 1/2, 1/4 of the auto mesh and default step):
* slides (unconstrained zigzag, L = 150 nm; mesh 1.94 / 0.97 / 0.48 nm, step 0.005 / 0.0025 / 0.00125 nm):
  peak 2.7329, 2.7247, 2.7224 nN, against 2.7215 at h = 0.25 nm: order 1.9; stiffness 71.79, 71.38, 71.29 N/m
  (71.26): order 2.3.  At the default the estimate is 0.10 % (peak) and 0.19 % (stiffness) for true 0.12 %, 0.16 %;
* peels (L = 7 nm; mesh 0.13 / 0.064 / 0.032 / 0.016 nm, step 0.02 / 0.01 / 0.005 / 0.0025 nm): the stiffness
  (14.34, 14.44, 14.47 N/m at scales 1, 1/2, 1/4) is set by the step (the mesh part is order 4 and 1e-4 at
  the auto mesh): order 1.9.  At the default step 0.01 nm the coarse step 0.02 nm leaves too few points for the
  quadratic of metrics.initial_stiffness (13.05 N/m), so the estimate there (3 %) is ~3x the error (0.9 %);
  from step 0.005 nm on it is within the asymptotic range.  Peak and plateau change < 1e-4: p = 2 is assumed.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time

from continuum import ParameterError, SolverError
from continuum.ribbon.plan import coarsened

#: the headline metrics and the order of their error under the combined refinement (see the module docstring)
ORDERS = {"peak_force_nN": 2.0, "initial_stiffness_N_per_m": 2.0, "steady_force_nN": 2.0}
PERIOD = "period_nm"
HEADLINE = ("peak_force_nN", "initial_stiffness_N_per_m", PERIOD, "steady_force_nN")
FACTOR = 2.0


def coarse_scene(scene):
    """(the scene with the load step doubled - capped at the engine's limit and the end displacement -, factor)."""
    from .engines.continuum_engine import max_step_nm  # noqa: PLC0415 - the engine imports the scene module

    ld = scene.loading
    cap = min(max_step_nm(scene)[0], ld.end_displacement_nm)
    step2 = FACTOR * ld.step_nm
    if step2 > cap * (1 + 1e-12):
        step2 = ld.step_nm  # at the limit already: only the mesh is coarsened
    loading = dataclasses.replace(ld, step_nm=step2, lift_nm=ld.lift_nm if ld.mode == "slide-lifted" else None)
    return dataclasses.replace(scene, loading=loading), step2 / ld.step_nm


def coarse_metrics(scene) -> tuple[dict, dict]:
    """The metrics of the coarse rerun and what it was (mesh factor, step, wall time); no file is written."""
    from .engines import continuum_engine  # noqa: PLC0415
    from .metrics import curve_metrics  # noqa: PLC0415
    from .recorder import RunRecorder  # noqa: PLC0415

    scene2, step_factor = coarse_scene(scene)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, coarsened(FACTOR):
        rec = RunRecorder(tmp, scene2, "continuum", writer=False)
        model = continuum_engine.run(scene2, rec, progress=False)
        metrics = curve_metrics(rec.curve(), scene2.loading.controlled, scene2.loading.mode, None)
    run = {"mesh_factor": FACTOR, "step_factor": step_factor, "step_nm": scene2.loading.step_nm,
           "mesh_nm": model.get("mesh_nm"), "h_max_nm": model.get("h_max_nm"),
           "wall_s": time.perf_counter() - t0}
    return metrics, run


def estimate(metrics: dict, coarse: dict, step_nm: float) -> dict:
    """Per headline metric: value, coarse value, abs and rel error, order, method (pure; see the module)."""
    out = {}
    for key in HEADLINE:
        v, c = metrics.get(key), coarse.get(key)
        if v is None:
            continue
        entry = {"value": v, "coarse": c, "abs": None, "rel": None, "order": None}
        if c is None:
            entry["method"] = "none: the coarse rerun does not define it"
        elif key == PERIOD:
            entry["abs"] = max(abs(v - c), step_nm)
            entry["method"] = "sampling: read between recorded peaks, one load step (or the coarse difference)"
        else:
            p = ORDERS[key]
            entry["abs"] = abs(v - c) / (FACTOR**p - 1.0)
            entry["order"] = p
            entry["method"] = f"richardson: |value - coarse| / (2^{p:g} - 1), mesh and step x2"
        if entry["abs"] is not None and v:
            entry["rel"] = entry["abs"] / abs(v)
        out[key] = entry
    return out


def error_estimate(scene, metrics: dict) -> dict:
    """``result.json["error_estimate"]``: {"metrics": {key: {...}}, "coarse_run": {...}} (docs/result.md).

    Never fails the run: a coarse rerun that is refused or fails gives each metric ``abs = None`` and says why."""
    try:
        coarse, run = coarse_metrics(scene)
    except (SolverError, ParameterError, ValueError) as exc:
        why = f"none: the coarse rerun failed ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
        return {"metrics": {k: {"value": metrics.get(k), "coarse": None, "abs": None, "rel": None, "order": None,
                                "method": why} for k in HEADLINE if metrics.get(k) is not None},
                "coarse_run": None}
    est = estimate(metrics, coarse, scene.loading.step_nm)
    for e in est.values():
        if e["rel"] is not None and not math.isfinite(e["rel"]):
            e["rel"] = None
    return {"metrics": est, "coarse_run": run}


__all__ = ["error_estimate", "estimate", "coarse_metrics", "coarse_scene", "ORDERS", "HEADLINE"]
