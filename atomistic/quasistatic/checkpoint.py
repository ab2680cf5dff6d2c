"""Checkpoints of a quasi-static run: its state after the last accepted step as plain arrays and numbers, and the
restore that continues from one exactly as the uninterrupted run would."""

from __future__ import annotations

import numpy as np

from ..errors import LammpsRunError
from ..newton import NewtonMinimiser
from .options import StepResult


def run_state(run) -> dict:
    """run (a QuasiStaticRun): everything needed to continue after the last step (plain arrays and numbers)."""
    p = run.prev
    r = run.sim.ribbon_idx
    return {"positions_A": run._hist[-1][1][r], "ref_A": run.ref_A,
            "energy_ref_eV": run.energy_ref_eV,
            "prev_step": p.step, "prev_disp_nm": p.end_displacement_nm,
            "prev_force_nN": np.array(p.force_nN), "prev_energy_eV": p.energy_eV,
            "prev_slip": p.slip, "prev_iterations": p.iterations,
            "history_disp_nm": np.array([h[0] for h in run._hist]),
            "history_positions_A": np.array([h[1][r] for h in run._hist]),
            "history_force_nN": np.array([h[2] for h in run._hist]),
            "grid_index": run.grid_index, "m_try": run.m_try, "good_at_m": run._good_at_m,
            "newton_fallbacks": run._newton_fallbacks,
            "newton_phases": np.array(sorted(run._newtons), dtype=str),
            **{f"newton_{ph}_{k}": v for ph, nw in run._newtons.items() for k, v in nw.state().items()},
            **({} if run.saddle is None else run.saddle.state())}


def restore_run(run, state: dict) -> None:
    """Put run (a QuasiStaticRun, on its simulation) back into a state of :func:`run_state`."""
    x = run.sim.positions_A()
    r = run.sim.ribbon_idx
    x[r] = np.asarray(state["positions_A"])
    run.sim.set_positions_A(x)
    run._hist = []
    if "history_disp_nm" in state:
        for d, xr, fr in zip(state["history_disp_nm"], state["history_positions_A"], state["history_force_nN"]):
            xh = x.copy()
            xh[r] = xr
            run._hist.append((float(d), xh, np.asarray(fr, float)))
    else:       # a checkpoint without history: restart it at the restored state
        run._hist = [(float(state["prev_disp_nm"]), x, np.asarray(state["prev_force_nN"], float))]
    run.ref_A = np.asarray(state["ref_A"])
    run.energy_ref_eV = float(state["energy_ref_eV"])
    run.prev = StepResult(step=int(state["prev_step"]), end_displacement_nm=float(state["prev_disp_nm"]),
                          force_nN=tuple(np.asarray(state["prev_force_nN"], float)), end_nm=(0, 0, 0),
                          tail_nm=(0, 0, 0), energy_eV=float(state["prev_energy_eV"]),
                          iterations=int(state.get("prev_iterations", 0)),
                          fmax_free_eV_per_A=0.0, net_force_free_eV_per_A=(0, 0, 0), converged=True,
                          slip=bool(state.get("prev_slip", False)))
    run.n_accepted = run.prev.step
    run.grid_index = int(state.get("grid_index", run.prev.step))
    run.m_try = int(state.get("m_try", 1))
    run._good_at_m = int(state.get("good_at_m", 0))
    run._calls_mark = run.sim.force_calls
    run._set_phase("load")
    # the Newton minimisers as they were (stiffness, L-BFGS pairs, stale flag): without them the resumed
    # run would recompute the stiffness where the uninterrupted one kept it and take another, equally
    # converged path; a checkpoint without them (a CG run's, or one written without them) starts afresh
    run._newtons = {}
    run._newton_fallbacks = int(state.get("newton_fallbacks", 0))
    for ph in (str(p) for p in np.atleast_1d(state.get("newton_phases", np.array([], dtype=str)))):
        nw = NewtonMinimiser(run.sim.evaluate_positions, run._newton_dofs(ph))
        pre = f"newton_{ph}_"
        try:
            nw.restore({k[len(pre):]: v for k, v in state.items() if k.startswith(pre)})
        except (KeyError, ValueError) as exc:
            raise LammpsRunError(f"the checkpoint's Newton state ({ph}) does not fit this run: {exc}") from None
        run._newtons[ph] = nw
    if run.saddle is not None:
        run.saddle.restore(state)
