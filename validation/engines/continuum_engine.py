"""Scene adapter of the continuum ribbon engine (:mod:`continuum.ribbon`).

``parse_options(table)`` validates the scene's ``[continuum]`` table:

* ``fidelity`` : "auto" (default) | "rod" (all fields the constraints leave free) | "rod-planar"
  (axial + normal) | "rod-inplane" (axial + lateral) | "chain" (axial only, the 1D Frenkel-Kontorova
  chain of Sec. 3.2) | "plate" (the 2D sheet of ``continuum.plate``; mode ``slide`` only).  "auto" is "rod"
  (the 90-degree peel without the unloaded lateral field), or "plate" for a slide wider than ~5.6 nm
  (``continuum.plate.plan.auto_choice``); ``model.why`` says which and why.
* ``mesh_nm`` : "auto" (default: lambda_z/5 where the ribbon peels, lambda_x/5 where it slides) or a
  positive number (uniform spacing, nm).
* ``grip_rotation`` : "auto" (default: "clamped" for ``slide`` - the end edge is displaced as a whole, as in
  the paper's shells and the rigid MD grip - and "free" for the lifted end of ``peel-fixed`` and
  ``slide-lifted``, a point grip like an AFM tip) | "clamped" | "free": the pulled end's in-plane rotation
  (see ``continuum.ribbon.plan.grip_clamps_rotation_for``).
* ``grip_nm`` : 0 (default: the grip holds the end node) or the length of a rigid flat grip segment at the
  pulled end, as the MD grip (a rigid patch of the atoms within ``[atomistic] grip_nm`` of the end).
* ``checkpoint_every`` : steps between checkpoints (default 20).

``run(scene, recorder, progress=True)`` drives the quasi-static solver step by
step, records every accepted step (refined sub-steps near instabilities
included; step 0 is the unloaded state, or the lifted state for
``slide-lifted``, whose lift phase is not recorded), and writes a checkpoint
``continuum_checkpoint.npz`` atomically every few steps so that ``--resume``
continues where the run stopped.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np

from continuum import ParameterError, SolverError
from continuum.plate import solver_options as plate_solver_options
from continuum.ribbon import Case, PathState, SolverOptions, build, init_path, step
from continuum.units import EV_PER_NM_IN_NN

from ..scene import SceneError
from . import plate_fields

DEFAULTS = {"fidelity": "auto", "mesh_nm": "auto", "grip_rotation": "auto", "grip_nm": 0.0, "checkpoint_every": 20}
GRIP_ROTATIONS = ("auto", "clamped", "free")
FIDELITIES = ("auto", "rod", "rod-planar", "rod-inplane", "chain", "plate")
CHECKPOINT = "continuum_checkpoint.npz"


def parse_options(table: dict) -> dict:
    """The [continuum] table with defaults filled in; SceneError on unknown keys or bad values."""
    table = dict(table or {})
    for key in table:
        if key not in DEFAULTS:
            raise SceneError(f"[continuum] unknown key {key!r}; allowed: {', '.join(DEFAULTS)}")
    out = {**DEFAULTS, **table}
    if out["fidelity"] not in FIDELITIES:
        raise SceneError(f"[continuum] fidelity = {out['fidelity']!r}: allowed {', '.join(map(repr, FIDELITIES))}")
    if out["grip_rotation"] not in GRIP_ROTATIONS:
        raise SceneError(f"[continuum] grip_rotation = {out['grip_rotation']!r}: allowed "
                         f"{', '.join(map(repr, GRIP_ROTATIONS))}")
    m = out["mesh_nm"]
    if m != "auto":
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m <= 0:
            raise SceneError(f"[continuum] mesh_nm = {m!r}: must be 'auto' or a number > 0")
        out["mesh_nm"] = float(m)
    g = out["grip_nm"]
    if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or g < 0:
        raise SceneError(f"[continuum] grip_nm = {g!r}: must be a number >= 0 (0 = a point grip)")
    out["grip_nm"] = float(g)
    c = out["checkpoint_every"]
    if isinstance(c, bool) or not isinstance(c, int) or c < 1:
        raise SceneError(f"[continuum] checkpoint_every = {c!r}: must be an integer >= 1")
    return out


def max_step_nm(scene) -> tuple[float, str]:
    """The largest load step the ribbon can follow, and why.

    Slides: the force varies with period >= sqrt(3) a / 2 (Eq 36); a / 8 gives >= 7 steps a period.
    Peels: the peak sits at 0.41 z0 (Fig. 3); z0 / 10 gives >= 4 steps to it.
    """
    ip = scene.interface
    if scene.loading.mode in ("slide", "slide-lifted"):
        return ip.bond_nm / 8.0, "a/8: the force period is >= sqrt(3) a/2"
    return ip.z0_nm / 10.0, "z0/10: the peel peak is at 0.41 z0"


def case_of(scene) -> Case:
    opts = scene.continuum or parse_options({})
    ld, r = scene.loading, scene.ribbon
    return Case(length_nm=r.length_nm, width_nm=r.width_nm, angle_deg=r.angle_deg, mode=ld.mode,
                end_displacement_nm=ld.end_displacement_nm, lift_nm=ld.lift_nm or 0.0,
                lateral=scene.constraints.lateral, normal=scene.constraints.normal,
                material=scene.material, interface=scene.interface,
                fidelity=opts.get("fidelity", "auto"), mesh_nm=opts.get("mesh_nm", "auto"),
                grip_rotation=opts.get("grip_rotation", "auto"), grip_nm=opts.get("grip_nm", 0.0))


def _check(scene) -> None:
    hmax, why = max_step_nm(scene)
    if scene.loading.step_nm > hmax * (1 + 1e-12):
        raise SceneError(f"[loading] step_nm = {scene.loading.step_nm!r}: too large for the ribbon to follow; "
                         f"must be <= {hmax:.4g} nm ({why})")
    if scene.loading.mode in ("peel", "peel-fixed", "slide-lifted") and scene.constraints.normal == "fixed":
        raise SceneError(f"[constraints] normal = 'fixed': mode = {scene.loading.mode!r} moves the ribbon off the "
                         "substrate; allowed: 'free'")
    if scene.loading.mode == "slide-lifted" and scene.ribbon.length_nm < 2.0 * scene.loading.lift_nm:
        raise SceneError(f"[loading] lift_nm = {scene.loading.lift_nm!r}: must be <= length_nm / 2 "
                         f"({scene.ribbon.length_nm / 2:.4g}) so that part of the ribbon stays on the substrate")


def _signature(scene) -> str:
    d = scene.to_dict()
    d.pop("output", None)
    d.pop("name", None)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _save_checkpoint(path: Path, n: int, state: PathState, sig: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    arrays = dict(n=n, sig=np.array(sig), step=state.step, t=state.t, q=state.q, energy=state.energy,
                  reaction=state.reaction, stable=state.stable, slip=state.slip, dt_try=state.dt_try,
                  dt_prev=state.dt_prev,
                  q_prev=state.q_prev if state.q_prev is not None else np.zeros(0))
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _load_checkpoint(path: Path, sig: str, n_dofs: int):
    try:
        with np.load(path) as z:
            if str(z["sig"]) != sig or z["q"].shape != (n_dofs,):
                return None
            qp = z["q_prev"]
            st = PathState(int(z["step"]), float(z["t"]), z["q"].copy(), float(z["energy"]), z["reaction"].copy(),
                           bool(z["stable"]), slip=bool(z["slip"]), dt_try=float(z["dt_try"]),
                           q_prev=qp.copy() if qp.size else None, dt_prev=float(z["dt_prev"]))
            return int(z["n"]), st
    except (OSError, KeyError, ValueError):
        return None


def run(scene, recorder, *, progress: bool = True) -> dict:
    """Run the scene on the continuum ribbon model; returns the "model" dict for result.json."""
    _check(scene)
    try:
        model, path, info = build(case_of(scene))
    except ParameterError as exc:
        raise SceneError(str(exc)) from None
    plate = info["fidelity"] == "plate"
    opts = plate_solver_options(scene.loading.step_nm) if plate else SolverOptions(step_nm=scene.loading.step_nm)
    t_rec0 = path.lift_nm if path.kind == "lift-then-axial" else 0.0
    info = {**info, "solver": ("Newton, sparse LDL^T (SuperLU, symmetric mode), shift-invert Lanczos for the lowest mode"
                               if plate else "Newton, banded Cholesky") + ", eigen-direction exits from saddles, adaptive steps",
            "step_nm": opts.step_nm}
    if path.kind == "lift-then-axial":
        info["lift_phase"] = f"lifted to {path.lift_nm:g} nm with the end in-plane fixed before step 0 (not recorded)"
    ck = Path(recorder.out_dir) / CHECKPOINT
    sig = _signature(scene)
    every = (scene.continuum or DEFAULTS).get("checkpoint_every", 20)

    state, n = None, 0
    if recorder.resume and ck.exists():
        loaded = _load_checkpoint(ck, sig, model.n_dofs)
        if loaded is not None and loaded[0] <= recorder.n_steps:
            n, state = loaded
            recorder.rewind(n)
    if state is None:
        recorder.rewind(0)
        try:
            if path.kind == "lift-then-axial":
                st = init_path(model, path, opts)
                while st.t < t_rec0 - 1e-12:
                    st = step(model, path, st, opts, t_grid0=0.0)
                state = PathState(0, st.t, st.q, st.energy, st.reaction, st.stable, st.iterations,
                                  dt_try=opts.step_nm * opts.first_step_fraction)
            else:
                state = init_path(model, path, opts)
        except SolverError as exc:
            raise SolverError(f"{scene.name}: {exc}") from None
        _record(recorder, model, path, state, None)
        n = 1
        if recorder.writer:
            _save_checkpoint(ck, n, state, sig)

    bar = None
    if progress:
        try:
            from tqdm import tqdm  # noqa: PLC0415
            total = path.t_end - t_rec0
            bar = tqdm(total=round(total, 6), unit="nm", desc=scene.name, leave=False,
                       initial=round(state.t - t_rec0, 6), mininterval=0.5,
                       bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} nm [{elapsed}<{remaining}]")
        except ImportError:  # pragma: no cover - tqdm is a dependency
            bar = None
    try:
        while state.t < path.t_end - 1e-12:
            prev = state
            try:
                state = step(model, path, state, opts, t_grid0=t_rec0)
            except SolverError as exc:
                raise SolverError(f"{scene.name}: {exc}") from None
            _record(recorder, model, path, state, prev)
            n += 1
            if bar is not None:
                bar.update(round(state.t - prev.t, 6))
            if recorder.writer and (n % every == 0 or state.t >= path.t_end - 1e-12):
                _save_checkpoint(ck, n, state, sig)
    finally:
        if bar is not None:
            bar.close()
    if plate:
        recorder.extra_metrics = plate_fields.finish(model, recorder, scene.name)
    return info


def _fields(model, path, st):
    from ..recorder import StepFields  # noqa: PLC0415
    end = path.end(st.t)
    if hasattr(model, "grid"):  # the plate: cross-section means along the axis
        return StepFields(*plate_fields.centreline(model, model.full(st.q, end)))
    return StepFields(model.spec.nodes_nm, model.full(st.q, end), model.axial_strain(st.q, end))


def _record(recorder, model, path, st: PathState, prev: PathState | None) -> None:
    end = path.end(st.t)
    Q = model.full(st.q, end)
    k = recorder.n_steps
    fields = _fields(model, path, st) if recorder.wants_fields(k, st.slip) else None
    pre = _fields(model, path, prev) if (st.slip and prev is not None) else None
    end_u, tail_u = Q[-1], Q[0]
    if hasattr(model, "grid"):  # the plate: the 2D fields around each slip; end and tail are edge means
        if st.slip and prev is not None:
            plate_fields.save_snapshot(recorder, "pre", k, model.full(prev.q, path.end(prev.t)))
            plate_fields.save_snapshot(recorder, "post", k, Q)
        end_u, tail_u = Q[model.edge].mean(axis=0), Q[model.grid.edge(0)].mean(axis=0)
    recorder.record_step(end_displacement_nm=path.controlled(st.t),
                         force_nN=tuple(float(x) for x in st.reaction * EV_PER_NM_IN_NN),
                         end_nm=tuple(float(x) for x in end_u), tail_nm=tuple(float(x) for x in tail_u),
                         energy_eV=st.energy, stable=st.stable, slip=st.slip,
                         released_eV=st.released_eV if st.slip else 0.0, iterations=st.iterations,
                         fields=fields, pre_slip_fields=pre)
