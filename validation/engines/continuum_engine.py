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
* ``plate_edge`` : "rigid" (default: the plate's pulled edge displaced as a whole) | "axial" (only its axial
  displacement prescribed, its nodes' lateral and normal motion free): ``continuum.plate.model.PlateSpec.edge``;
  the paper is silent on it; the rod ignores it.
* ``edges`` : "none" (default: the paper's edge-free ribbon) | "fitted" | "auto": the rod's fitted edge term
  (``validation.engines.continuum_edges``); ``model.edges`` and ``model.edges_why`` say which and why.
* ``checkpoint_every`` : steps between checkpoints (default 20).

``ENGINE`` is the engine of ``validation.runner``: a session drives the quasi-static solver step by step; every
accepted step is recorded (refined sub-steps near instabilities included; step 0 is the unloaded state, or the
lifted state for ``slide-lifted``, whose lift phase is not recorded); its checkpoint state is the solver's
``PathState``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from gnrvdw.continuum import ParameterError, SolverError
from gnrvdw.continuum.loading import mode as loading_mode
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build, check as check_case
from gnrvdw.continuum.plate import solver_options as plate_solver_options
from gnrvdw.continuum.ribbon import plan
from gnrvdw.continuum.solver import PathState, SolverOptions, init_path, step
from gnrvdw.units import EV_PER_NM_IN_NN

from ..recorder import StepFields
from ..scene import CONTINUUM_DEFAULTS, SceneError, continuum_options
import gnrvdw.validation.engines.continuum_edges as continuum_edges
import gnrvdw.validation.engines.plate_fields as plate_fields
from .protocol import Step


def parse_options(table: dict) -> dict:
    """The [continuum] table with defaults filled in (``validation.scene.continuum_options``)."""
    return continuum_options(table)


def step_for(scene) -> tuple[float, str]:
    """The load step the continuum takes and a note when it refined the scene's: at most
    ``continuum.ribbon.plan.step_limit_nm`` (a/8 for slides, z0/25 for peels: peak and stiffness within ~1 %), times
    the error estimate's coarsening factor inside ``plan.coarsened``.  A load step is refined, never refused: the
    curve gets more points than asked for, none of its answers change for the worse."""
    limit, why = plan.step_limit_nm(case_of(scene))
    limit *= plan.mesh_scale()
    step_nm = scene.loading.step_nm
    if step_nm <= limit * (1 + 1e-12):
        return step_nm, ""
    return limit, (f"; load step refined from step_nm = {step_nm:g} to {limit:.4g} nm ({why}; peak and stiffness "
                   "within ~1 %)")


def case_of(scene) -> Case:
    """The scene's Case, with the edge term ``[continuum] edges`` chooses (``edges_of``)."""
    return edges_of(scene)[0]


def edges_of(scene) -> tuple[Case, str, str]:
    """(the Case with its edges, "fitted" | "none", why): ``continuum_edges.choose``."""
    case = _edge_free_case(scene)
    params, word, why = continuum_edges.choose(scene, case)
    return (case if params is None else replace(case, edges=params)), word, why


def _edge_free_case(scene) -> Case:
    opts = scene.continuum or continuum_options({})
    ld, r = scene.loading, scene.ribbon
    return Case(length_nm=r.length_nm, width_nm=r.width_nm, angle_deg=r.angle_deg, mode=ld.mode,
                end_displacement_nm=ld.end_displacement_nm, lift_nm=ld.lift_nm or 0.0,
                lateral=scene.constraints.lateral, normal=scene.constraints.normal,
                material=scene.material, interface=scene.interface,
                fidelity=opts.get("fidelity", "auto"), mesh_nm=opts.get("mesh_nm", "auto"),
                grip_rotation=opts.get("grip_rotation", "auto"), grip_nm=opts.get("grip_nm", 0.0),
                plate_edge=opts.get("plate_edge", "rigid"))


def check(scene) -> None:
    """The continuum's own limits (SceneError), before anything runs: what the model cannot build (``check_case``:
    the fields the mode needs, a pinned mesh too coarse for the scene's length scales, the plate's limits),
    constraints the mode cannot have, a lift longer than half the ribbon."""
    if scene.ribbon.structure is not None:
        raise SceneError("[ribbon] structure: the continuum engine has no atoms to take from a supplied ribbon; "
                         "run it with engine 'lammps', or give length_nm, width_nm and orientation instead")
    try:
        check_case(case_of(scene))
    except ParameterError as exc:
        raise SceneError(str(exc)) from None
    m = loading_mode(scene.loading.mode)
    if scene.constraints.normal not in m.allowed_normal:    # a Scene refuses it too; the adapter takes any Scene
        raise SceneError(f"[constraints] normal = {scene.constraints.normal!r}: mode = {scene.loading.mode!r} moves "
                         f"the ribbon off the substrate; allowed: {', '.join(map(repr, m.allowed_normal))}")
    if m.lift_phase and scene.ribbon.length_nm < 2.0 * scene.loading.lift_nm:
        raise SceneError(f"[loading] lift_nm = {scene.loading.lift_nm!r}: must be <= length_nm / 2 "
                         f"({scene.ribbon.length_nm / 2:.4g}) so that part of the ribbon stays on the substrate")


def resume_key(scene) -> dict:
    """What a resumed run must share with the run it continues: the scene but its name and output cadence."""
    d = scene.to_dict()
    d.pop("output", None)
    d.pop("name", None)
    d.pop("atomistic", None)    # the other engine's table
    d["continuum"] = {k: v for k, v in d["continuum"].items() if k != "checkpoint_every"}
    return d


def checkpoint_every(scene) -> int:
    return (scene.continuum or CONTINUUM_DEFAULTS).get("checkpoint_every", 20)


def open_session(scene, workdir: Path, *, writer: bool = True) -> "Session":
    return Session(scene, Path(workdir), writer)


class Session:
    """One continuum run of a scene (the runner's engine session; see ``validation.runner``)."""

    def __init__(self, scene, workdir: Path, writer: bool):
        self.scene, self.workdir, self.writer = scene, workdir, writer
        case, edges, why_edges = edges_of(scene)
        try:
            self.model, self.path, info = build(case)
        except ParameterError as exc:
            raise SceneError(str(exc)) from None
        info = {**info, "edges": edges, "edges_why": why_edges}
        self.plate = info["fidelity"] == "plate"
        step_nm, refined = step_for(scene)
        info = {**info, "why": info["why"] + refined}
        if self.plate:
            self.opts = plate_solver_options(step_nm)
        else:
            self.opts = SolverOptions(step_nm=step_nm)
        self.t_rec0 = self.path.lift_nm if self.path.kind == "lift-then-axial" else 0.0
        self.info = {**info, "solver": ("Newton, CG preconditioned by a kept sparse LDL^T (SuperLU, symmetric mode; "
                                        "acceptance by a randomised Lanczos certificate with it, its "
                                        "inertia where that is unsure), LOBPCG for the lowest mode"
                                        if self.plate else "Newton, banded Cholesky")
                     + ", eigen-direction exits from saddles, adaptive steps", "step_nm": self.opts.step_nm}
        if self.path.kind == "lift-then-axial":
            self.info["lift_phase"] = (f"lifted to {self.path.lift_nm:g} nm with the end in-plane fixed before "
                                       "step 0 (not recorded)")
        self.state_: PathState | None = None
        self.prev: PathState | None = None
        self.k = 0

    # --- the protocol ---------------------------------------------------------------------------------------------
    def start(self, wants):
        model, path, opts = self.model, self.path, self.opts
        try:
            if path.kind == "lift-then-axial":
                st = init_path(model, path, opts)
                while st.t < self.t_rec0 - 1e-12:
                    st = step(model, path, st, opts, t_grid0=0.0)
                st = PathState(0, st.t, st.q, st.energy, st.reaction, st.stable, st.iterations,
                               dt_try=opts.step_nm * opts.first_step_fraction)
            else:
                st = init_path(model, path, opts)
        except SolverError as exc:
            raise SolverError(f"{self.scene.name}: {exc}") from None
        self.state_, self.prev, self.k = st, None, 0
        return self._step(st, None, 0, wants)

    def advance(self, wants):
        prev = self.state_
        try:
            st = step(self.model, self.path, prev, self.opts, t_grid0=self.t_rec0)
        except SolverError as exc:
            raise SolverError(f"{self.scene.name}: {exc}") from None
        self.state_, self.prev = st, prev
        self.k += 1
        return self._step(st, prev, self.k, wants)

    @property
    def finished(self) -> bool:
        return self.state_ is not None and self.state_.t >= self.path.t_end - 1e-12

    def progress(self):
        done = 0.0 if self.state_ is None else self.state_.t - self.t_rec0
        return round(done, 6), round(self.path.t_end - self.t_rec0, 6), "nm"

    def state(self) -> dict:
        st = self.state_
        return dict(step=st.step, t=st.t, q=st.q, energy=st.energy, reaction=st.reaction, stable=st.stable,
                    slip=st.slip, dt_try=st.dt_try, dt_prev=st.dt_prev,
                    q_prev=st.q_prev if st.q_prev is not None else np.zeros(0))

    def restore(self, z: dict, n_steps: int) -> None:
        if z["q"].shape != (self.model.n_dofs,):
            raise SceneError(f"the checkpoint holds {z['q'].shape[0]} unknowns, the model {self.model.n_dofs}; "
                             "rerun without --resume")
        qp = z["q_prev"]
        self.state_ = PathState(int(z["step"]), float(z["t"]), z["q"].copy(), float(z["energy"]),
                                z["reaction"].copy(), bool(z["stable"]), slip=bool(z["slip"]),
                                dt_try=float(z["dt_try"]), q_prev=qp.copy() if qp.size else None,
                                dt_prev=float(z["dt_prev"]))
        self.prev, self.k = None, n_steps - 1

    def after_record(self, out_dir: Path, k: int, st) -> None:
        if self.plate and st.slip and self.prev is not None and self.writer:
            # the plate's 2D fields around each slip (strain maps and VTK at the end)
            plate_fields.save_snapshot(out_dir / "fields", "pre", k, self.model.full(self.prev.q, self.path.end(self.prev.t)))
            plate_fields.save_snapshot(out_dir / "fields", "post", k, self.model.full(self.state_.q, self.path.end(self.state_.t)))

    def finish(self, recorder):
        extra = plate_fields.finish(self.model, recorder, self.scene.name) if self.plate else {}
        return self.info, extra

    def close(self) -> None:
        pass

    # --- fields and records ---------------------------------------------------------------------------------------
    def _fields(self, st: PathState):
        model, end = self.model, self.path.end(st.t)
        if self.plate:  # cross-section means along the axis
            return StepFields(*plate_fields.centreline(model, model.full(st.q, end)))
        return StepFields(model.spec.nodes_nm, model.full(st.q, end), model.axial_strain(st.q, end))

    def _step(self, st: PathState, prev: PathState | None, k: int, wants):
        model, path = self.model, self.path
        Q = model.full(st.q, path.end(st.t))
        if self.plate:  # end and tail are edge means
            end_u, tail_u = Q[model.edge].mean(axis=0), Q[model.grid.edge(0)].mean(axis=0)
        else:
            end_u, tail_u = Q[-1], Q[0]
        return Step(end_displacement_nm=path.controlled(st.t),
                    force_nN=tuple(float(x) for x in st.reaction * EV_PER_NM_IN_NN),
                    end_nm=tuple(float(x) for x in end_u), tail_nm=tuple(float(x) for x in tail_u),
                    energy_eV=st.energy, stable=st.stable, slip=st.slip,
                    released_eV=st.released_eV if st.slip else 0.0, iterations=st.iterations,
                    fields=self._fields(st) if wants(k, st.slip) else None,
                    pre_slip_fields=self._fields(prev) if (st.slip and prev is not None) else None)
