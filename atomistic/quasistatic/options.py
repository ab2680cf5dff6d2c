"""The options of a quasi-static run (minimiser, load path, adaptive steps) and the result of one load step."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gnrvdw.constants import COMPONENTS
from gnrvdw.units import ANGSTROM_PER_NM

from ..errors import AtomisticSetupError

MIN_STYLES = ("cg", "fire", "sd")
#: under min_style "newton", who takes the steps at a slip (Minimiser.slip_style)
SLIP_STYLES = ("cg", "newton")
#: "newton": the relaxation and the load steps are minimised by atomistic.newton (L-BFGS preconditioned by a
#: finite-difference stiffness matrix, LAMMPS evaluating); the step right after a slip, the redo of a step that
#: slipped and a step it cannot finish by LAMMPS CG (QuasiStaticRun._settle, _newton_minimise)
STYLES = MIN_STYLES + ("newton",)
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")
PREDICTORS = ("none", "secant", "quadratic")     # polynomial order 0, 1, 2 through the last accepted states


@dataclass(frozen=True)
class Minimiser:
    """Energy minimisation per load step.  style "newton" (the default, also the scene's): see :data:`STYLES` and
    :mod:`atomistic.newton`; the LAMMPS styles ("cg", ...) run LAMMPS ``minimize 0 ftol maxiter maxeval`` with
    ``min_modify norm max`` (ftol bounds the largest per-atom force) and ``min_modify line``
    ``line_search``, etol = 0 so that only the force criterion stops it; if a line search stalls
    above ftol, ``fallback`` (FIRE) continues; the Newton minimiser keeps the same stopping rules.
    A step is accepted when the largest force on a free ribbon atom is <= accept_factor * ftol; otherwise the run
    stops with LammpsRunError.  The scene's defaults (validation.engines.lammps_engine) and the budget
    (validation.budget) read style and slip_style from here."""

    style: str = "newton"
    ftol_eV_per_nm: float = 0.01            # 1e-3 eV/Angstrom
    max_iterations: int = 20000
    max_evaluations: int = 200000
    fallback: str | None = "fire"
    accept_factor: float = 1.0
    line_search: str = "quadratic"
    #: the grip-force stopping rule (see QuasiStaticRun._minimise): also minimise until the net residual
    #: force on the free ribbon atoms along the controlled direction, the error of the curve's grip force,
    #: is <= this; None: the per-atom rule only
    net_ftol_nN: float | None = None
    #: under style "newton", who takes the steps at a slip (the redo of a step that slipped and the step after):
    #: "cg", LAMMPS CG from the plain start, as a fixed-step CG run takes them (the reference branch); "newton",
    #: the Newton minimiser from the same plain start (CG only where it fails) -- on a long unconstrained ribbon
    #: CG needs thousands of iterations to carry the slid ribbon into its new basin
    slip_style: str = "newton"

    def __post_init__(self):
        if self.slip_style not in SLIP_STYLES:
            raise AtomisticSetupError(f"slip_min_style = {self.slip_style!r}: allowed "
                                      f"{', '.join(map(repr, SLIP_STYLES))}")
        if self.style not in STYLES:
            raise AtomisticSetupError(f"min_style = {self.style!r}: allowed {', '.join(map(repr, STYLES))}")
        if self.fallback is not None and self.fallback not in MIN_STYLES:
            raise AtomisticSetupError(f"min_fallback = {self.fallback!r}: allowed {', '.join(map(repr, MIN_STYLES))}")
        if self.line_search not in LINE_SEARCHES:
            raise AtomisticSetupError(f"line_search = {self.line_search!r}: allowed "
                                      f"{', '.join(map(repr, LINE_SEARCHES))}")
        if not self.ftol_eV_per_nm > 0:
            raise AtomisticSetupError(f"ftol_eV_per_nm = {self.ftol_eV_per_nm!r}: must be > 0")
        if self.net_ftol_nN is not None and not self.net_ftol_nN > 0:
            raise AtomisticSetupError(f"net_ftol_nN = {self.net_ftol_nN!r}: must be > 0 (or none)")
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise AtomisticSetupError(f"max_iterations = {self.max_iterations!r}: must be an integer >= 1")

    @property
    def ftol_eV_per_A(self) -> float:
        return self.ftol_eV_per_nm / ANGSTROM_PER_NM

    @property
    def lammps_style(self) -> str:
        """LAMMPS's min_style: the style, or CG under "newton" (its relaxation, plain starts and fallback)."""
        return "cg" if self.style == "newton" else self.style


@dataclass(frozen=True)
class Loading:
    """Displacement control of the grip (see the module docstring).

    The first ``start_steps`` load steps are ``min(start_step_nm, step_nm)`` long (0: all steps ``step_nm``):
    the initial stiffness is the tangent at zero displacement, read from the first points of the curve
    (validation.metrics: at most 6 points within 10 % of the first peak's displacement), and the MD's
    force-displacement is convex there (KC), so coarse first steps measure a secant instead -- L = 5 nm
    constrained zigzag slide: 25.6 N/m from steps of 0.0125 nm, 15.1 from steps of 0.0025 nm.

    controlled: the grip component under displacement control ("axial" slides, "normal" peels);
    prescribed: the grip components held at their prescribed values (the controlled one included; default: only
    it) -- the others are free, the grip moving rigidly along them under zero net force; lift_nm > 0: the grip is
    first lifted to lift_nm with every component held (not recorded), then moves along ``controlled`` at that
    height.  The scene's loading modes map onto these in ``continuum.loading`` (the validation adapter passes them).
    """

    controlled: str
    end_displacement_nm: float
    step_nm: float
    lift_nm: float = 0.0
    lateral: str = "free"
    normal: str = "free"
    start_steps: int = 0
    start_step_nm: float = 0.0
    prescribed: tuple = ()

    def __post_init__(self):
        if self.controlled not in ("axial", "normal"):
            raise AtomisticSetupError(f"controlled = {self.controlled!r}: allowed 'axial', 'normal'")
        pres = tuple(self.prescribed) or (self.controlled,)
        if self.controlled not in pres or any(c not in COMPONENTS for c in pres):
            raise AtomisticSetupError(f"prescribed = {self.prescribed!r}: components of {COMPONENTS} including "
                                      f"the controlled {self.controlled!r}")
        object.__setattr__(self, "prescribed", tuple(c for c in COMPONENTS if c in pres))
        if not (self.step_nm > 0 and self.end_displacement_nm >= self.step_nm):
            raise AtomisticSetupError(f"step_nm = {self.step_nm!r}: must be > 0 and <= end_displacement_nm")
        for key in ("lateral", "normal"):
            if getattr(self, key) not in ("free", "fixed"):
                raise AtomisticSetupError(f"{key} = {getattr(self, key)!r}: allowed 'free', 'fixed'")
        if (self.controlled == "normal" or self.lift_nm) and self.normal == "fixed":
            raise AtomisticSetupError("normal = 'fixed' cannot be combined with a lifted grip")
        if not self.lift_nm >= 0:
            raise AtomisticSetupError(f"lift_nm = {self.lift_nm!r}: must be >= 0")
        if self.lift_nm and self.controlled != "axial":
            raise AtomisticSetupError("lift_nm > 0 needs controlled = 'axial' (lift, then slide)")
        if not (isinstance(self.start_steps, int) and self.start_steps >= 0):
            raise AtomisticSetupError(f"start_steps = {self.start_steps!r}: must be an integer >= 0")
        if not self.start_step_nm >= 0:
            raise AtomisticSetupError(f"start_step_nm = {self.start_step_nm!r}: must be >= 0")

    @property
    def _start(self) -> tuple[int, float]:
        """(number of refined first steps, their length nm); (0, step_nm) when they are not shorter."""
        h = self.start_step_nm
        if self.start_steps and 0 < h < self.step_nm:
            return self.start_steps, h
        return 0, self.step_nm

    @property
    def controlled_axis(self) -> int:
        return COMPONENTS.index(self.controlled)

    @property
    def n_steps(self) -> int:
        n_s, h = self._start
        if self.end_displacement_nm <= n_s * h:
            return int(math.ceil(self.end_displacement_nm / h - 1e-9))
        return n_s + int(math.ceil(self.end_displacement_nm / self.step_nm - 1e-9)) - self._start_grid_index

    @property
    def _start_grid_index(self) -> int:
        """Index j of the last point j * step_nm of the regular grid that the refined start covers."""
        n_s, h = self._start
        return int(math.floor(n_s * h / self.step_nm + 1e-9))

    def displacement_nm(self, k: int) -> float:
        """After the refined start the steps rejoin the regular grid j * step_nm (the same points as without it)."""
        n_s, h = self._start
        d = k * h if k <= n_s else (self._start_grid_index + k - n_s) * self.step_nm
        return min(d, self.end_displacement_nm)

    @property
    def n_lift_steps(self) -> int:
        return int(math.ceil(self.lift_nm / self.step_nm - 1e-9)) if self.lift_nm else 0


@dataclass(frozen=True)
class AdaptiveSteps:
    """Adaptive load steps (:meth:`QuasiStaticRun.advance`): multiples m = 1, 2, 4, ... of the scene's step_nm,
    up to max_step_nm.  A long trial is rejected and halved when its iterations exceed
    max(min_trial_iterations, trial_iteration_factor x the last step's), when it releases energy (a slip),
    when the controlled force turns inside it (a smooth maximum or minimum: refined to the scene's step, so it
    is recorded where a fixed-step run records it), or when its grip force departs from the secant
    extrapolation of the last two by more than force_tol_nN (the curve bends: linear interpolation between
    the recorded points would miss it by about a quarter of that)."""

    max_step_nm: float = 0.02
    force_tol_nN: float = 0.2
    trial_iteration_factor: float = 3.0
    min_trial_iterations: int = 100
    grow_after: int = 2

    def check(self) -> None:
        if not self.max_step_nm > 0:
            raise AtomisticSetupError(f"adaptive_max_step_nm = {self.max_step_nm!r}: must be > 0")
        if not self.force_tol_nN > 0:
            raise AtomisticSetupError(f"adaptive_force_tol_nN = {self.force_tol_nN!r}: must be > 0")

    def max_multiple(self, loading: "Loading") -> int:
        """The largest power of 2 times step_nm that stays within max_step_nm (at least 1)."""
        m = 1
        while 2 * m * loading.step_nm <= self.max_step_nm * (1 + 1e-9):
            m *= 2
        return m


@dataclass
class StepResult:
    """One minimised load step.  Ribbon frame; forces are those the grip applies to the ribbon."""

    step: int
    end_displacement_nm: float
    force_nN: tuple[float, float, float]
    end_nm: tuple[float, float, float]
    tail_nm: tuple[float, float, float]
    energy_eV: float
    iterations: int
    fmax_free_eV_per_A: float            # largest force left on a free ribbon atom
    net_force_free_eV_per_A: tuple        # sum of the forces left on the free ribbon atoms
    converged: bool
    slip: bool = False
    released_eV: float = 0.0
    wall_s: float = 0.0
    force_calls: int = 0                  # energy + force evaluations for this step, rejected trials included
    positions_A: np.ndarray | None = field(default=None, repr=False)   # (n_ribbon, 3) ribbon frame
