"""Error estimate of a continuum run's headline metrics: one coarser rerun in memory and Richardson.

``error_estimate(scene, metrics, curve)`` reruns the scene with every mesh spacing and the load step doubled
(``continuum.ribbon.plan.coarsened`` for the mesh, "auto" or pinned alike; where a doubled step would pass the
engine's limit only the mesh is coarsened), past the first primary peak only when the run's curve is given
(``needed_end_nm``), and estimates the error of each metric m of the run as

    |m - m_coarse| / (2^p - 1)

with p the order measured for the combined refinement (mesh and step halved together), ORDERS below.  The
period is read between recorded peaks, so its error is at least one load step.  What it returns is
``result.json["error_estimate"]`` (docs/result.md).

Measured orders (examples/*.toml, metrics at scales 2, 1, 1/2, 1/4 of the auto mesh and default step):
* slides (unconstrained zigzag, L = 150 nm; mesh 1.94 / 0.97 / 0.48 nm, step 0.005 / 0.0025 / 0.00125 nm):
  peak 2.7329, 2.7247, 2.7224 nN, against 2.7215 at h = 0.25 nm: order 1.9; stiffness 71.79, 71.38, 71.29 N/m
  (71.26): order 2.2.  At the default the estimate is 0.10 % (peak) and 0.19 % (stiffness) for true 0.12 %, 0.16 %;
* peels (L = 5 nm, step 0.01 / 0.005 / 0.0025 / 0.00125 / 0.000625 nm at scales 2 ... 1/8 of step 0.005): the
  stiffness read by validation.stiffness (a tangent independent of the step) is 14.4815, 14.4828, 14.4834,
  14.4835, 14.4834 N/m (Eq 14: 14.4836), its changes (< 1e-4) at the level of the reading's own uncertainty:
  no order is seen and p = 2 is assumed, as for peak and plateau (changes < 1e-4).  One quadratic through the
  points below 10 % of the peak's displacement instead is set by the step: 13.05, 14.34, 14.44, 14.47 N/m at
  steps 0.02, 0.01, 0.005, 0.0025 nm with the mesh scaled alike (L = 7 nm, order 1.9).

Cost (benchmarks/bench_accuracy.py, median of 5): the rerun's Newton iterations barely drop with the mesh (a
ribbon of 50-500 unknowns costs per iteration, not per unknown) nor with the step (fewer, longer steps), so it
stops past the first primary peak: 0.05-0.27 of the run for slides and peels, 0.58 for peel-fixed (its highest
peak comes late); the whole path would cost 0.3-1.1.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from pathlib import Path

from gnrvdw.continuum import ParameterError, SolverError
from gnrvdw.continuum.loading import mode as loading_mode
from gnrvdw.continuum.ribbon.plan import coarsened

from .budget import check_budget
from .engines import continuum_engine
from .engines.continuum_engine import step_for
from .metrics import curve_metrics
from .recorder import RunRecorder
from .scene import SceneError

#: the headline metrics and the order of their error under the combined refinement (see the module docstring)
ORDERS = {"peak_force_nN": 2.0, "initial_stiffness_N_per_m": 2.0, "steady_force_nN": 2.0}
PERIOD = "period_nm"
HEADLINE = ("peak_force_nN", "initial_stiffness_N_per_m", PERIOD, "steady_force_nN")
FACTOR = 2.0
PEAK_REL = 5e-3
PLATEAU_FRACTION = 0.3


def coarse_scene(scene, end_nm: float | None = None):
    """(the scene with the load step doubled, its step factor), run to end_nm (default: the scene's end
    displacement).  The engine refines a step past its limit (``continuum_engine.step_for``), which inside
    ``coarsened`` is doubled too: a run at its limit is rerun at twice the limit."""
    ld = scene.loading
    end = ld.end_displacement_nm if end_nm is None else min(ld.end_displacement_nm, end_nm)
    step2 = FACTOR * step_for(scene)[0]
    if step2 > end * (1 + 1e-12):
        step2 = ld.step_nm  # too short a path: only the mesh is coarsened
    end = max(end, step2)
    loading = dataclasses.replace(ld, step_nm=step2, end_displacement_nm=end,
                                  lift_nm=ld.lift_nm if loading_mode(ld.mode).lift_phase else None)
    return dataclasses.replace(scene, loading=loading), step2 / ld.step_nm


def needed_end_nm(scene, metrics: dict, curve: dict | None) -> float | None:
    """Where both curves are cut for the comparison (the rerun stops there), or None for the whole path.

    The stiffness is read at the start; the peak at the first primary peak (the first within 0.5 % of the
    highest: stick-slip repeats its peaks, and each has the discretisation error of the highest), plus a margin
    of 10 % of the travel and four steps; a peel's plateau over the next 30 % of the post-peak travel (it spans
    >= 20 % of what the cut curve has after its peak).  The period is bounded by the sampling (one load step)
    and compared only where the cut curves define it."""
    if curve is None:
        return None
    d, f = curve["end_displacement_nm"], curve["force_nN"][scene.loading.controlled]
    known = [k for k in range(len(f)) if f[k] is not None]
    if not known:
        return None
    top = max(f[k] for k in known)
    first = next(k for k in known if f[k] >= top - PEAK_REL * abs(top))
    end = d[-1] - d[0]
    cut = d[first] - d[0] + 0.1 * end + 4.0 * scene.loading.step_nm
    if metrics.get("steady_force_nN") is not None:
        cut = max(cut, d[first] - d[0] + PLATEAU_FRACTION * (end - d[first] + d[0]))
    return cut if cut < end else None


def _cut(curve: dict, end_nm: float) -> dict:
    """The curve up to end_nm of displacement from its start (every per-step list cut alike)."""
    d = curve["end_displacement_nm"]
    n = sum(1 for x in d if x - d[0] <= end_nm + 1e-12)

    def cut(v):
        return {k: cut(x) for k, x in v.items()} if isinstance(v, dict) else list(v)[:n]
    return cut(curve)


def _run_in(folder: Path, scene) -> dict:
    """The result of a continuum run of the scene written into a throw-away folder: the runner's checks (the
    engine's limits, the memory and time estimate at the default limits), session and recorder, without its
    staging folder, checkpoints or progress bar (the runner imports this module for its error estimate, so this
    module drives the session itself)."""
    continuum_engine.check(scene)
    check_budget(scene, "continuum")
    recorder = RunRecorder(folder, scene, "continuum")
    try:
        session = continuum_engine.open_session(scene, folder, writer=True)
    except SceneError:
        recorder.close()
        raise
    try:
        wants = recorder.wants_fields
        st = session.start(wants)
        recorder.record(st)
        session.after_record(folder, 0, st)
        while not session.finished:
            st = session.advance(wants)
            k = recorder.n_steps
            recorder.record(st)
            session.after_record(folder, k, st)
        model, recorder.extra_metrics = session.finish(recorder)
        return recorder.finish(model=model, wall_s=0.0, plots=False)
    finally:
        recorder.close()
        session.close()


def coarse_metrics(scene, end_nm: float | None = None) -> tuple[dict, dict]:
    """The metrics of the coarse rerun (to end_nm, default the whole path) and what it was; no file is written."""
    scene2, step_factor = coarse_scene(scene, end_nm)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, coarsened(FACTOR):
        res = _run_in(Path(tmp), scene2)
        model, metrics = res["model"], res["metrics"]
    run = {"mesh_factor": FACTOR, "step_factor": step_factor, "step_nm": scene2.loading.step_nm,
           "end_displacement_nm": scene2.loading.end_displacement_nm, "mesh_nm": model.get("mesh_nm"),
           "h_max_nm": model.get("h_max_nm"), "wall_s": time.perf_counter() - t0}
    return metrics, run


def estimate(metrics: dict, coarse: dict, step_nm: float) -> dict:
    """Per headline metric: value, coarse value, abs and rel error, order, method (pure; see the module)."""
    out = {}
    for key in HEADLINE:
        v, c = metrics.get(key), coarse.get(key)
        if v is None:
            continue
        entry = {"value": v, "coarse": c, "abs": None, "rel": None, "order": None}
        if key == PERIOD and c is None:  # not covered by the (shortened) rerun
            entry["abs"] = step_nm
            entry["method"] = "sampling: read between recorded peaks, one load step"
        elif c is None:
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


def error_estimate(scene, metrics: dict, curve: dict | None = None) -> dict:
    """``result.json["error_estimate"]``: {"metrics": {key: {...}}, "coarse_run": {...}} (docs/result.md).

    With the run's ``curve`` the rerun stops where ``needed_end_nm`` says and the run's metrics are compared on
    its curve cut at the same displacement (``value`` stays the run's own).  Never fails the run: a coarse rerun
    that is refused or fails gives each metric ``abs = None`` and says why."""
    end = needed_end_nm(scene, metrics, curve)
    try:
        coarse, run = coarse_metrics(scene, end)
    except (SolverError, ParameterError, ValueError) as exc:
        why = f"none: the coarse rerun failed ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
        return {"metrics": {k: {"value": metrics.get(k), "coarse": None, "abs": None, "rel": None, "order": None,
                                "method": why} for k in HEADLINE if metrics.get(k) is not None},
                "coarse_run": None}
    if end is None:
        est = estimate(metrics, coarse, scene.loading.step_nm)
    else:  # like with like: the run's curve cut where the rerun stopped
        cut = curve_metrics(_cut(curve, run["end_displacement_nm"]), scene.loading.controlled, scene.loading.mode)
        est = estimate({k: (cut.get(k) if metrics.get(k) is not None else None) for k in HEADLINE}, coarse,
                       scene.loading.step_nm)
        for k, e in est.items():
            e["value"], e["cut_value"] = metrics[k], e["value"]
        for k in HEADLINE:  # defined by the whole run only (a period beyond the cut): the sampling bound
            if metrics.get(k) is not None and k not in est:
                est[k] = estimate({k: metrics[k]}, {}, scene.loading.step_nm)[k]
    for e in est.values():
        if e["abs"] is not None and e["value"]:
            e["rel"] = e["abs"] / abs(e["value"])
        if e["rel"] is not None and not math.isfinite(e["rel"]):
            e["rel"] = None
    return {"metrics": est, "coarse_run": run}


__all__ = ["error_estimate", "estimate", "coarse_metrics", "coarse_scene", "needed_end_nm", "ORDERS",
           "HEADLINE"]
