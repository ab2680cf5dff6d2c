"""What a run will cost, before any work: memory and time estimates, and the check against the limits.

``estimate(scene, engine)`` counts the problem's size from the scene alone -- the continuum rod's nodes from
its length and mesh rule, the plate's grid, the LAMMPS system's atoms from the ribbon and substrate areas --
without building a mesh or a system, so that ``length_nm = 1e9`` is refused in microseconds instead of
allocating a billion nodes.  ``check_budget`` raises :class:`validation.scene.SceneError` with one line
naming the estimate, the limit and the option that raises it.

The numbers are order-of-magnitude estimates meant to refuse the absurd (a run of years, terabytes), not
to predict a run to the second; each constant says what it was calibrated on.  The limits: memory half of
this machine's RAM (the rest for the OS, the other processes and the estimate's own error), time 24 h.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from gnrvdw.atomistic.quasistatic.options import Minimiser
from gnrvdw.constants import AREA_PER_ATOM_NM2
from gnrvdw.continuum import ParameterError
from gnrvdw.continuum.plate import plan as plate_plan
from gnrvdw.continuum.ribbon import plan as rod_plan

from .engines.continuum_engine import case_of
from .scene import Scene, SceneError

ENGINES = ("continuum", "lammps")

#: default time limit (h)
DEFAULT_MAX_TIME_H = 24.0

# --- continuum rod (continuum.ribbon) -------------------------------------------------------------------------
#: Python + numpy + scipy + the package, before the model (measured: 53 MB max RSS after the imports); rounded up
BASE_GB = 0.15
#: bytes per unknown of the rod: banded Hessian (bandwidth ~3 fields x 2), the quadrature arrays of one
#: evaluation (4 Gauss points x 3 across x ~20 float64 per point per node), the eigenvector iteration's copies.
#: Measured 1.5 kB per unknown (the 15000 nm unconstrained slide: 46 456 unknowns, 71 MB above the
#: imports); x2 for the slip searches' extra factorisations
ROD_BYTES_PER_DOF = 3_000
#: seconds per load step and node, on this machine's shared cores (2 cores, 2-3 other jobs): measured with
#: the solver's init_path/step loop on the paper's parameters -- Fig 4 (constrained zigzag slide, 150 nm,
#: 156 nodes) 3.0e-5, the unconstrained 150 nm slide 1.1e-4 (3.8 Newton iterations a step), 1500 / 15000 nm
#: slides 2.3e-5 / 2.9e-5 (10-40 steps), peels L = 7 / 100 nm 1.6e-5 / 1.0e-5; rounded up from the median.
#: Slip searches (dozens of iterations) are what makes the spread; the estimate is for refusing years, not hours
ROD_S_PER_NODE_STEP = 5e-5
#: ... plus a fixed cost per step whatever the size (Python and a few small factorisations): a 2 nm ribbon
#: (21 nodes) takes ~1 ms a step, where the per-node term alone says 0.1 ms
ROD_S_PER_STEP = 1e-3
#: refined sub-steps: the solver starts at step/16 and halves near instabilities (measured 1.1-1.3x the
#: requested steps on the examples)
SUBSTEP_FACTOR = 1.3
#: a stored field snapshot (recorder StepFields: node positions, 3 displacements, strain), float64 per node;
#: the plots read all stored snapshots back at the end
FIELD_BYTES_PER_NODE = 5 * 8

# --- continuum plate (continuum.plate) -------------------------------------------------------------------------
#: s per load step and node at 1e4 nodes: the whole b = L = 100 nm zigzag curve (examples/
#: slide_plate_zigzag_b100.toml, 11 025 nodes, 22.3 estimated steps, six slips) took 650-718 s with its error
#: estimate's coarse run, under load 4-9 on 2 cores (docs/plate/README.md, Speed): 2.6-2.9e-3 s, rounded up; a
#: smooth step alone is 1.3-1.8 s (1.2-1.6e-4 s): a curve is dominated by its slips
PLATE_S_PER_NODE_STEP = 3e-3
#: growth of the cost per node beyond 1e4 nodes: a load step grows as N^1.34 (CPU time, 441 to 11 025 nodes,
#: benchmarks/bench_plate.py), its sparse factorisation as N^1.5
PLATE_GROWTH = 0.35

# --- LAMMPS (atomistic) ----------------------------------------------------------------------------------------
#: LAMMPS + its Python module + the builder, before the system (measured ~300 MB per rank)
LAMMPS_BASE_GB = 0.3
#: bytes per atom: KC neighbour lists at a 1.6 nm cutoff (~600 neighbours x 4 B, full lists, x2 skin), REBO's
#: lists and per-atom arrays, the builder's numpy copies; rounded up
LAMMPS_BYTES_PER_ATOM = 10_000
#: energy + force evaluations per scene step: 30-390 over 28 recorded runs of the L = 2-5 nm scenes
#: (median ~150; the minimiser's own count, model.force_calls / steps)
FORCE_CALLS_PER_STEP = 150
#: the same under ``[atomistic] min_style = "newton"`` (the default): 3.4-8.8 per scene step on five L = 5 nm
#: examples, its stiffness matrices' finite differences included (docs/scene.md, "The defaults"); rounded up.  Its
#: sparse factorisations (n = 3 x ribbon atoms) are not counted: 0.15 s at n = 22 000 (L = 150 nm, SuperLU, one
#: core), against the 113 force calls of the finite differences (benchmarks/bench_newton_sparse.py)
NEWTON_FORCE_CALLS_PER_STEP = 10
#: bytes per coordinate (n = 3 x ribbon atoms) the Newton minimiser holds at its peak, per rank (atomistic.newton:
#: the sparse finite-difference K, ~47 non-zeros a row, its triplets while it is assembled, and SuperLU's factor
#: of K + sigma I): the peak RSS of one stiffness refresh is 3.8 kB a coordinate at L = 150 nm (84 MB, n = 21 956;
#: benchmarks/bench_newton_sparse.py), linear in n; rounded up
NEWTON_BYTES_PER_COORDINATE = 5_000
#: wall seconds per force call and atom, one rank: 6-8 us on a quiet core, 15-90 us on this shared machine
#: (the same 28 runs: wall_s / force_calls / n_atoms); rounded to the loaded median
LAMMPS_S_PER_ATOM_CALL = 2.5e-5


@dataclass(frozen=True)
class Estimate:
    """A run's cost: peak memory (GB), wall time (s) and what dominates each, with the sizes counted."""

    engine: str
    memory_gb: float
    time_s: float
    dominates: str
    size: dict = field(default_factory=dict)

    @property
    def time_h(self) -> float:
        return self.time_s / 3600.0


def machine_memory_gb() -> float:
    """Physical RAM of this machine (GB, 1e9 bytes)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 1e9
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8.0


def default_max_memory_gb() -> float:
    """Half of this machine's RAM: the rest for the OS, other jobs and the estimate's own error."""
    return 0.5 * machine_memory_gb()


def _case(scene: Scene):
    """The continuum loading case of a scene (what the continuum engine builds), without building anything."""
    return case_of(scene)


def _steps(scene: Scene) -> float:
    """Load steps the solver takes: the requested ones (+ the lift phase of slide-lifted), refined sub-steps."""
    ld = scene.loading
    n = ld.end_displacement_nm / ld.step_nm + (ld.lift_nm or 0.0) / ld.step_nm
    return SUBSTEP_FACTOR * n


def _rod_nodes(case) -> tuple[float, str]:
    """Nodes of the rod's mesh: continuum.ribbon.plan's own mesh rules, counted instead of built."""
    mp = rod_plan.mesh_plan(case)
    return mp.n_nodes(), "mesh " + mp.why.split(":")[0].split(";")[0]


def _continuum(scene: Scene) -> Estimate:
    case = _case(scene)
    steps = _steps(scene)
    stored = steps / scene.output.fields_every
    use_plate = (case.fidelity == "plate" or
                 (case.fidelity == "auto" and plate_plan.auto_choice(case)[0]))
    if use_plate:
        g, _ = plate_plan.grid_of(case)
        n = float(g.n_nodes)
        mem = BASE_GB + (plate_plan.memory_estimate_bytes(int(n)) + stored * n * FIELD_BYTES_PER_NODE) / 1e9
        t = steps * n * PLATE_S_PER_NODE_STEP * max(1.0, n / 1e4) ** PLATE_GROWTH
        what = (f"plate: {n:.3g} nodes ({g.nx + 1} x {g.ny + 1}, cells {g.hx:.3g} nm) x {steps:.3g} load steps "
                f"(step_nm = {scene.loading.step_nm:g})")
        return Estimate("continuum", mem, t, what, {"fidelity": "plate", "nodes": n, "steps": steps})
    n, mesh = _rod_nodes(case)
    n_fields = len(rod_plan.fields_for(case)[0])
    dofs = n * n_fields
    mem = BASE_GB + (dofs * ROD_BYTES_PER_DOF + stored * n * FIELD_BYTES_PER_NODE) / 1e9
    t = steps * (ROD_S_PER_STEP + n * ROD_S_PER_NODE_STEP)
    what = (f"rod: {n:.3g} nodes x {n_fields} fields ({mesh}, length_nm = {case.length_nm:g}) x {steps:.3g} "
            f"load steps (step_nm = {scene.loading.step_nm:g})")
    return Estimate("continuum", mem, t, what, {"fidelity": "rod", "nodes": n, "dofs": dofs, "steps": steps})


def _lammps(scene: Scene, ranks: int) -> Estimate:
    r, ld = scene.ribbon, scene.loading
    opts = scene.atomistic or {}
    cutoff = float(opts.get("cutoff_nm", 1.6))
    margin = float(opts.get("substrate_margin_nm", 0.2))
    # the substrate covers the footprint grown by cutoff + margin + the planned travel (atomistic.builder)
    lat = 0.0 if scene.constraints.lateral == "fixed" else 0.3
    travel = 0.0 if scene.loading.controlled == "normal" else ld.end_displacement_nm + 0.1
    carbons = r.length_nm * r.width_nm / AREA_PER_ATOM_NM2
    hydrogens = 2.0 * r.length_nm / 0.2 if opts.get("edges", "hydrogen") == "hydrogen" else 0.0
    # substrate = "dc": no substrate atoms, the ribbon's carbons in an analytic field (counted as ~1 atom each)
    sub = (0.0 if opts.get("substrate", "atoms") == "dc" else
           (r.length_nm + 2 * (cutoff + margin + travel)) * (r.width_nm + 2 * (cutoff + margin + lat)) / AREA_PER_ATOM_NM2)
    atoms = carbons + hydrogens + sub
    steps = ld.end_displacement_nm / ld.step_nm + (ld.lift_nm or 0.0) / ld.step_nm
    newton = opts.get("min_style", Minimiser.style) == "newton"
    calls = steps * (NEWTON_FORCE_CALLS_PER_STEP if newton else FORCE_CALLS_PER_STEP)
    newton_gb = NEWTON_BYTES_PER_COORDINATE * 3.0 * (carbons + hydrogens) / 1e9 if newton else 0.0
    mem = ranks * (LAMMPS_BASE_GB + newton_gb) + atoms * LAMMPS_BYTES_PER_ATOM / 1e9
    t = calls * atoms * LAMMPS_S_PER_ATOM_CALL / max(ranks, 1)
    what = (f"lammps: {atoms:.3g} atoms ({carbons + hydrogens:.3g} ribbon, {sub:.3g} substrate; length_nm = "
            f"{r.length_nm:g}, width_nm = {r.width_nm:g}) x ~{calls:.3g} force calls ({steps:.3g} steps)"
            + (f"; min_style = 'newton' holds ~{newton_gb:.3g} GB of sparse stiffness matrices a rank "
               "([atomistic] min_style = 'cg' needs none)" if newton else ""))
    return Estimate("lammps", mem, t, what, {"atoms": atoms, "force_calls": calls, "steps": steps,
                                             "newton_gb": newton_gb})


def estimate(scene: Scene, engine: str = "continuum", *, ranks: int = 1) -> Estimate:
    """Memory and time of running ``scene`` on ``engine`` ("continuum" or "lammps"; ``ranks`` MPI ranks)."""
    if engine == "continuum":
        try:
            return _continuum(scene)
        except ParameterError as exc:     # a case the continuum cannot build (e.g. a fidelity without a needed field)
            raise SceneError(str(exc)) from None
    if engine == "lammps":
        return _lammps(scene, ranks)
    raise SceneError(f"engine {engine!r}: allowed {', '.join(ENGINES)}")


def check_budget(scene: Scene, engine: str = "continuum", *, max_memory_gb: float | None = None,
                 max_time_h: float | None = None, ranks: int = 1) -> Estimate:
    """The estimate, or SceneError (one line) when it exceeds a limit (defaults: half the RAM, 24 h)."""
    est = estimate(scene, engine, ranks=ranks)
    mem_limit = default_max_memory_gb() if max_memory_gb is None else float(max_memory_gb)
    time_limit = DEFAULT_MAX_TIME_H if max_time_h is None else float(max_time_h)
    if est.memory_gb > mem_limit:
        raise SceneError(f"{scene.name}: the {engine} run needs ~{est.memory_gb:.3g} GB (limit {mem_limit:.3g} GB; "
                         f"raise it with --max-memory-gb): {est.dominates}")
    if est.time_h > time_limit:
        raise SceneError(f"{scene.name}: the {engine} run needs ~{est.time_h:.3g} h (limit {time_limit:.3g} h; "
                         f"raise it with --max-time-h): {est.dominates}")
    return est
