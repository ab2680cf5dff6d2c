"""Quasi-static, displacement-controlled peeling and sliding with LAMMPS (units metal).

Potentials (pair_style hybrid/overlay):
  * inside the ribbon: REBO (default), AIREBO or Tersoff; the substrate's type is mapped
    to NULL, so the rigid substrate has no intralayer energy at all;
  * between the layers: kolmogorov/crespi/full (CC.KC-full default; edge H atoms stay out of it
    unless ``Interactions.hydrogen_interlayer``, which needs CH_taper.KC / CH.KC), which acts only
    between different molecule IDs (ribbon 1,
    substrate 2).  Substrate-substrate pairs are excluded from the neighbour lists
    (``neigh_modify exclude molecule/intra``): they carry no energy, and the substrate's
    KC normals -- computed from no neighbours -- are then exactly +z, which is the
    normal of the flat rigid sheet anyway.

The run is in the ribbon frame (the data file of :mod:`atomistic.build`): x axial, y
lateral, z normal, so every loading direction is a Cartesian component.

Load step k: the grip (ribbon atoms within grip_nm of the pulled end) is displaced by
``step_nm`` in the controlled direction (normal for peels, axial for slides), then the
energy is minimised with
  * the substrate frozen (fix setforce 0 0 0);
  * the grip's controlled component held (setforce 0) and, per mode, its other
    components held (peel-fixed; slide-lifted's height) or free but common to all grip
    atoms (fix aveforce: the grip moves as one rigid group);
  * the scene constraints: lateral fixed holds the lateral motion of the grip and of one line of
    carbons at the ribbon's centre (the continuum's centreline), normal fixed every atom's height.
The force the grip applies to the ribbon is minus the total potential force on the grip
atoms, read from the first setforce fix (its vector is the group's force before the fix
acts).  Paper note: the paper's FE runs are dynamic-implicit with mass scaling (Sec. 4);
the atomistic reference here is strictly quasi-static (minimisation), which follows the
same equilibrium branch until a branch ends; a slip is then detected from the energy
released in the step.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import time
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from .build import NM, System, write_lammps_data
from .errors import AtomisticSetupError, LammpsRunError
from .lammps_loader import potential_file
from .newton import Dofs, NewtonMinimiser, NewtonOptions
from .session import INTRALAYER_POTENTIALS, LammpsSession, kc_pair_style

EV_PER_A_IN_NN = 1.602176634          # 1 eV/Angstrom = 1.602 nN
EV_PER_A2_IN_N_PER_M = 16.02176634    # 1 eV/Angstrom^2 = 16.02 N/m
COMPONENTS = ("axial", "lateral", "normal")    # the ribbon frame's x, y, z
#: name -> (pair style with its arguments, default potential file, elements it has)
INTRALAYER = {k: v[:3] for k, v in INTRALAYER_POTENTIALS.items()}
MIN_STYLES = ("cg", "fire", "sd")
#: under min_style "newton", who takes the steps at a slip (Minimiser.slip_style)
SLIP_STYLES = ("cg", "newton")
#: "newton": the relaxation and the load steps are minimised by atomistic.newton (L-BFGS preconditioned by a
#: finite-difference stiffness matrix, LAMMPS evaluating); the step right after a slip, the redo of a step that
#: slipped and a step it cannot finish by LAMMPS CG (QuasiStaticRun._settle, _newton_minimise)
STYLES = MIN_STYLES + ("newton",)
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")
PREDICTORS = ("none", "secant", "quadratic")     # polynomial order 0, 1, 2 through the last accepted states


def _kc_elements(path: Path) -> set[tuple[str, str]]:
    pairs = set()
    for line in path.read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) >= 12:
            pairs.add((words[0], words[1]))
    return pairs


@dataclass(frozen=True)
class Interactions:
    """The force field.  cutoff_nm is the KC cutoff; taper switches on its Tap(r) smoothing.

    The taper is ON by default (LAMMPS's default is off).  Without it the KC energy jumps by
    A (z0/Rcut)^6 ~ 1e-6 eV wherever a pair crosses the cutoff; conjugate gradients then stall
    at largest forces of ~1e-3 eV/A ("linesearch alpha is zero"; ``pair_modify shift`` does not
    help, KC/full has no energy offset), the stall point depends on round-off, and a resumed or
    re-ordered run lands on a different state (reaction forces differ by ~5 % in a tiny slide).
    With the taper CG reaches 1e-5 eV/A and runs are reproducible to 1e-6 nN.  The price:
    LAMMPS's Tap(r/Rcut) is a 7th-order polynomial over the whole range (0.5 at Rcut/2), which
    weakens the adhesion of a flat ribbon by ~15 % at Rcut = 1.6 nm (36.7 vs 43.0 meV/atom for a
    2.5 x 0.8 nm ribbon, against the paper's epsilon0 = 41.1 meV/atom, Sec. 2.1/Appendix) while
    the AA-AB corrugation changes by only ~4 %; the loss falls roughly as Rcut^-4 (a larger
    cutoff_nm recovers it at a cost ~Rcut^2).  The paper smooths its own cutoff over the last
    2 A only (Eq. A4), which KC/full does not offer.  The equilibrium spacing is recomputed for
    the options in use (:func:`kc_equilibrium_spacing_nm`).
    """

    intralayer: str = "rebo"
    interlayer_file: str = "CC.KC-full"
    cutoff_nm: float = 1.6
    taper: bool = True
    intralayer_file: str | None = None      # None: the default file of the intralayer style
    exclude_substrate_pairs: bool = True
    #: whether edge H atoms take part in the interlayer KC (needs C-H rows: CH_taper.KC, CH.KC).  Off by
    #: default: KC's repulsion acts only along the layer normals, C exp(-lambda (r - z0)) with a tiny isotropic
    #: C (8.8e-5 meV for C-H in CH_taper.KC), so an edge H that tilts down over a hollow site feels almost only
    #: the -A (z0/r)^6 attraction and falls into the substrate: in an unconstrained 20 nm zigzag slide an H came
    #: within 1.9 A of substrate atoms and the minimiser could not converge.  With it off the H atoms only
    #: passivate the edges (REBO), which removes the bare edges' stress, and the interface is C-C KC, the
    #: continuum model's (per-carbon) interface.
    hydrogen_interlayer: bool = False

    def __post_init__(self):
        if self.intralayer not in INTRALAYER:
            raise AtomisticSetupError(f"intralayer = {self.intralayer!r}: allowed {', '.join(map(repr, INTRALAYER))}")
        if not (isinstance(self.cutoff_nm, (int, float)) and 0.5 <= self.cutoff_nm <= 5.0):
            raise AtomisticSetupError(f"cutoff_nm = {self.cutoff_nm!r}: must be in [0.5, 5] nm")

    def files(self) -> tuple[Path, Path]:
        """(intralayer file, interlayer file), resolved; a missing file is an AtomisticSetupError."""
        out = []
        for key, name in (("intralayer_file", self.intralayer_file or INTRALAYER[self.intralayer][1]),
                          ("interlayer_file", self.interlayer_file)):
            try:
                out.append(potential_file(name))
            except FileNotFoundError as exc:
                raise AtomisticSetupError(f"{key} = {name!r}: {exc}") from None
        return out[0], out[1]

    def pair_commands(self, has_hydrogen: bool) -> list[str]:
        intra_file, kc_file = self.files()
        style, _, elements = INTRALAYER[self.intralayer]
        kc_pairs = _kc_elements(kc_file)
        if ("C", "C") not in kc_pairs:
            raise AtomisticSetupError(f"interlayer_file = {self.interlayer_file!r}: has no C-C parameters")
        kc_h = has_hydrogen and self.hydrogen_interlayer
        if has_hydrogen:
            if "H" not in elements:
                raise AtomisticSetupError(f"intralayer = {self.intralayer!r} has no hydrogen parameters; "
                                          "use edges = 'bare' or intralayer = 'rebo'/'airebo'")
            if kc_h and ("C", "H") not in kc_pairs:
                raise AtomisticSetupError(f"interlayer_file = {self.interlayer_file!r} has no C-H parameters; "
                                          "with hydrogen_interlayer use 'CH_taper.KC' or 'CH.KC'")
        # without H atoms, type 2 is mapped to C: it has no atoms, but every type pair needs a coefficient;
        # H atoms kept out of the interlayer potential are mapped to NULL in its pair_coeff
        h = "H" if has_hydrogen else "C"
        h_kc = ("H" if kc_h else "NULL") if has_hydrogen else "C"
        name = style.split()[0]
        return [f"pair_style hybrid/overlay {style} {kc_pair_style(self.cutoff_nm * NM, self.taper)}",
                f"pair_coeff * * {name} {intra_file} C {h} NULL",
                f"pair_coeff * * kolmogorov/crespi/full {kc_file} C {h_kc} C"] \
            + (["pair_coeff 2 3 none"] if h_kc == "NULL" else [])    # ribbon H - substrate: no sub-style acts

    def intralayer_commands(self, has_hydrogen: bool) -> list[str]:
        """The intralayer potential alone (the substrate is an external field, ``substrate_field``)."""
        intra_file, _ = self.files()
        style, _, elements = INTRALAYER[self.intralayer]
        if has_hydrogen and "H" not in elements:
            raise AtomisticSetupError(f"intralayer = {self.intralayer!r} has no hydrogen parameters; "
                                      "use edges = 'bare' or intralayer = 'rebo'/'airebo'")
        if has_hydrogen and self.hydrogen_interlayer:
            raise AtomisticSetupError("hydrogen_interlayer needs the explicit substrate: the substrate field acts "
                                      "on carbons only")
        h = "H" if has_hydrogen else "C"
        # substrate atoms (type 3), if any are kept, interact with nothing
        return [f"pair_style hybrid/overlay {style}", f"pair_coeff * * {style.split()[0]} {intra_file} C {h} NULL",
                "pair_coeff * 3 none"]


@dataclass(frozen=True)
class Minimiser:
    """Energy minimisation per load step: LAMMPS ``minimize 0 ftol maxiter maxeval`` with
    ``min_modify norm max`` (ftol bounds the largest per-atom force) and ``min_modify line``
    ``line_search``, etol = 0 so that only the force criterion stops it; if a line search stalls
    above ftol, ``fallback`` (FIRE) continues.  style "newton": see :data:`STYLES` and :mod:`atomistic.newton`
    (the same stopping rules).  A step is accepted when the largest force on a
    free ribbon atom is <= accept_factor * ftol; otherwise the run stops with LammpsRunError."""

    style: str = "cg"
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
    slip_style: str = "cg"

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
        return self.ftol_eV_per_nm / NM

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


def _ranges(ids) -> str:
    """'1:40 57 60:62' for LAMMPS ``group id``."""
    ids = sorted(int(i) for i in ids)
    out, start, prev = [], None, None
    for i in ids:
        if start is None:
            start = prev = i
        elif i == prev + 1:
            prev = i
        else:
            out.append(f"{start}:{prev}" if prev > start else f"{start}")
            start = prev = i
    if start is not None:
        out.append(f"{start}:{prev}" if prev > start else f"{start}")
    return " ".join(out)


class RibbonSimulation(LammpsSession):
    """A :class:`~atomistic.session.LammpsSession` holding one :class:`~atomistic.build.System` (ribbon frame).

    Low-level: energy/forces of the current state, positions in and out.  All MPI ranks
    must call the same methods in the same order (LAMMPS is SPMD); only rank 0 writes
    files (``self.writer``).
    """

    def __init__(self, system: System, interactions: Interactions = Interactions(), *,
                 workdir: str | Path | None = None, log: str | None = None, screen: bool = False,
                 substrate_field=None):
        """substrate_field: an :class:`~atomistic.substrate_field.SubstrateField` in the ribbon frame (see
        ``substrate_field.for_system``): the substrate is that analytic field acting on the ribbon's carbons
        instead of KC with substrate atoms (the system then normally has none; any it has feel nothing)."""
        self.system = system
        self.interactions = interactions
        has_h = bool((system.ribbon & (system.symbols == "H")).any())
        # checks files before LAMMPS starts
        pair = interactions.pair_commands(has_h) if substrate_field is None else interactions.intralayer_commands(has_h)
        super().__init__(screen=screen, log=log)
        self.writer = self.rank == 0
        self._tmp = None
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="gnrvdw_lmp_")
            workdir = self._tmp.name
        self.workdir = Path(workdir)
        data = self.workdir / "structure.data"
        if self.writer:
            self.workdir.mkdir(parents=True, exist_ok=True)
            write_lammps_data(system, data)
        # only rank 0 opens the data file (read_data broadcasts it), so no barrier is needed here
        boundary = "p p f" if system.periodic_nm is not None else "f f f"
        groups = system.groups()
        self.n_atoms = len(system.symbols)
        self.ribbon_idx = np.flatnonzero(system.ribbon)
        self.grip_idx = np.flatnonzero(system.grip)
        self.tail_idx = np.flatnonzero(system.tail)
        self.free_idx = np.flatnonzero(system.ribbon & ~system.grip)
        self.force_calls = 0          # energy + force evaluations so far (see minimize)
        self.read_data(data, header=("units metal", "dimension 3", f"boundary {boundary}", "atom_style full",
                                     "atom_modify map array sort 0 0.0", "newton on"))
        cmds = [*pair,
                f"group ribbon id {_ranges(groups['ribbon'])}",
                (f"group substrate id {_ranges(groups['substrate'])}" if groups["substrate"] else "group substrate empty"),
                f"group grip id {_ranges(groups['grip'])}",
                f"group tail id {_ranges(groups['tail'])}",
                *([f"group midline id {_ranges(groups['midline'])}"] if groups.get("midline") else []),
                "group free subtract ribbon grip",
                "neighbor 2.0 bin", "neigh_modify every 1 delay 0 check yes"]
        if interactions.exclude_substrate_pairs:
            cmds.append("neigh_modify exclude molecule/intra substrate")
        cmds += ["fix freeze substrate setforce 0.0 0.0 0.0",
                 "thermo_style custom step pe fnorm fmax", "thermo_modify norm no lost error"]
        self.commands(cmds)
        self.field = None
        if substrate_field is not None:
            # defined before the run's fixes, so the grip's setforce reads the field's force too
            from .substrate_field import LammpsField  # noqa: PLC0415

            on = np.zeros(self.n_atoms + 1, bool)          # by atom ID: the ribbon's carbons
            on[1:] = system.ribbon & (system.symbols == "C")
            try:
                self.command("group dcfield type 1")
                x_by_id = np.vstack([np.zeros((1, 3)), system.ribbon_frame_nm() * NM])   # KC normals' neighbours
                self.field = LammpsField(self.lmp, substrate_field, on, "dcfield", positions_by_id_A=x_by_id)
            except Exception:
                self.close()
                raise

    # --- plumbing -------------------------------------------------------------------
    def barrier(self) -> None:
        """Wait until every MPI rank gets here (a collective gather): rank 0 may still be writing files."""
        if self.lmp is not None and self.nprocs > 1:
            self.lmp.gather_atoms("type", 0, 1)

    def close(self) -> None:
        super().close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    # --- state ------------------------------------------------------------------------
    def evaluate(self) -> tuple[float, np.ndarray]:
        """(potential energy eV, (n_atoms, 3) forces eV/A) of the current state, after the active fixes."""
        self.run0()
        self.force_calls += 1
        return self.energy_eV(), self.gather("f")

    def evaluate_positions(self, x_A: np.ndarray) -> tuple[float, np.ndarray]:
        """(energy, forces) at positions x_A (see LammpsSession.evaluate_positions), counted in force_calls."""
        self.force_calls += 1
        return super().evaluate_positions(x_A)

    def minimize(self, ftol_eV_per_A: float, max_iterations: int, max_evaluations: int) -> tuple[int, int]:
        """LAMMPS ``minimize 0 ftol maxiter maxeval``; returns (iterations, force evaluations).

        LAMMPS keeps its evaluation count (``Min::neval``) to itself; it prints it in the log
        ("Iterations, force evaluations = I E"), so the minimisation is logged to a scratch file
        and that line is read back.  The setup's evaluation is counted too (+1).  Only rank 0
        writes the log: other ranks count 1 evaluation per iteration (their count is not used).
        """
        n0 = int(self.lmp.extract_global("ntimestep"))
        log = self.workdir / "minimize.log"
        self.command(f"log {log}")
        try:
            super().minimize(ftol_eV_per_A, max_iterations, max_evaluations)
        finally:
            self.command("log none")
        iters = int(self.lmp.extract_global("ntimestep")) - n0
        neval = iters
        if self.writer:
            m = re.search(r"Iterations, force evaluations\s*=\s*(\d+)\s+(\d+)", log.read_text())
            if m:
                neval = int(m.group(2))
        self.force_calls += neval + 1
        return iters, neval + 1

    def rigid_translation_stiffness_N_per_m(self, x_A: np.ndarray, axis: int = 0, h_A: float = 0.01) -> float:
        """The energy's second difference for the whole ribbon moved rigidly by -h_A, 0, +h_A along ``axis``
        (ribbon frame) from positions x_A: a rigid translation leaves the ribbon's own energy unchanged, so this
        is the interface's stiffness for the ribbon as it stands there.  h_A = 0.01 A: its h^2 error is 0.06 %
        (23.083 / 23.094 / 23.140 / 23.321 N/m at h = 0.005 / 0.01 / 0.02 / 0.04 A, the built 5 nm zigzag
        ribbon on full KC), while the well's curvature changes by tens of % over 0.07 A (docs/compare.md)."""
        e = []
        for u in (-h_A, 0.0, h_A):
            x = np.array(x_A, dtype=float, copy=True)
            x[self.ribbon_idx, axis] += u
            e.append(self.evaluate_positions(x)[0])
        return (e[0] - 2.0 * e[1] + e[2]) / h_A ** 2 * EV_PER_A2_IN_N_PER_M

    def write_dump(self, path: str | Path, step: int) -> None:
        """Append one frame of the ribbon (id mol type x y z, sorted by ID; LAMMPS writes it on rank 0).

        The frame's timestep is the load step, so a resumed run can drop the frames it redoes.
        """
        self.command(f"reset_timestep {int(step)}")
        self.command(f"write_dump ribbon custom {path} id mol type x y z modify sort id append yes format float %.12g")

    def force_call_s(self, repeats: int = 5) -> float:
        """Wall seconds of one energy+force evaluation (``run 0``, which includes its setup)."""
        self.run0()
        t = time.perf_counter()
        for _ in range(repeats):
            self.run0()
        return (time.perf_counter() - t) / repeats


@dataclass
class SaddleExit:
    """The lowest stiffness mode of an accepted state, and the kick that leaves a saddle along it.

    The mode: LOBPCG on the reduced Hessian over the load phase's generalised coordinates, its products by one-sided
    finite differences of LAMMPS's forces (h_A along the normalised vector: one force call each; central
    differences give the same eigenvalues to 1e-5), preconditioned by the Newton minimiser's Cholesky factor of K
    (an earlier state's stiffness: ~14 products a check), warm-started with the last mode plus a random vector
    (so a mode of another symmetry is not missed).  The soft mode is tiny: on the L = 5 nm unconstrained armchair
    slide (CC.KC-full) the lowest eigenvalue goes +0.0010, +0.0004, -0.0002, -0.0008, -0.0014, -0.0020 eV/A^2 at
    0.020, 0.0225, ..., 0.0325 nm on the symmetric path (the stiffness diagonal is ~70).  tol_eV_per_A2: a
    lowest eigenvalue below minus it is a saddle; kick_A: the largest atom move of the kick along the mode."""

    h_A: float = 1e-3
    tol_eV_per_A2: float = 1e-4
    kick_A: float = 0.05
    max_iterations: int = 12
    residual_tol: float = 5e-3
    exits: int = 0
    checks: int = 0
    unconverged: int = 0
    _last: np.ndarray | None = None

    def state(self) -> dict:
        """The counters (the check count seeds its random start vector) and the last mode (the warm start): a
        resumed run checks exactly as the uninterrupted one."""
        return {"saddle_counts": np.array([self.checks, self.exits, self.unconverged]),
                "saddle_last_mode": np.zeros(0) if self._last is None else self._last}

    def restore(self, state: dict) -> None:
        if "saddle_counts" in state:
            self.checks, self.exits, self.unconverged = (int(v) for v in state["saddle_counts"])
            last = np.asarray(state["saddle_last_mode"], float)
            self._last = last if len(last) else None

    def lowest_mode(self, evaluate, x: np.ndarray, newton: NewtonMinimiser) -> tuple[float, np.ndarray]:
        """(lowest eigenvalue eV/A^2, its mode as generalised coordinates scaled to a largest atom move of 1 A)."""
        from scipy.sparse.linalg import LinearOperator, lobpcg  # noqa: PLC0415
        dofs = newton.dofs
        n = dofs.n
        g0 = dofs.force(evaluate(x)[1])
        self.checks += 1

        def hv(V):
            V = np.asarray(V).reshape(n, -1)
            out = np.empty_like(V)
            for j in range(V.shape[1]):
                v = V[:, j]
                nv = float(np.linalg.norm(v))
                if nv == 0.0:
                    out[:, j] = 0.0
                    continue
                g = dofs.force(evaluate(dofs.apply(x, (self.h_A / nv) * v))[1])
                out[:, j] = -(g - g0) * (nv / self.h_A)          # H v: the gradient is minus the force
            return out

        A = LinearOperator((n, n), matvec=hv, matmat=hv, dtype=float)
        M = None
        if newton.has_stiffness:
            M = LinearOperator((n, n), matvec=newton.solve_stiffness, matmat=newton.solve_stiffness, dtype=float)
        rng = np.random.default_rng(self.checks)
        X = rng.standard_normal((n, 2))
        if self._last is not None and len(self._last) == n:
            X[:, 0] = self._last
        # residual tolerance 5e-3: the finite-difference products carry ~1e-3 of noise, near which LOBPCG stalls
        # (it then returns its best iterate: counted in `unconverged`)
        with threadpool_limits(1, user_api="blas"), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            lam, V = lobpcg(A, X, M=M, largest=False, tol=self.residual_tol, maxiter=self.max_iterations)
        self.unconverged += any("not reaching the requested tolerance" in str(w.message) for w in caught)
        i = int(np.argmin(lam))
        v = V[:, i]
        self._last = v.copy()
        return float(lam[i]), v / max(dofs.largest_move_A(v), 1e-300)


class QuasiStaticRun:
    """Drives one displacement-controlled run on a :class:`RibbonSimulation`.

    Use ``relax()`` once (step 0), then either ``step(k)`` for k = 1..n_steps (the scene's grid)
    or ``advance()`` until ``finished`` (with ``adaptive`` the steps are multiples of the grid
    step, longer where the curve is smooth); ``state()`` / ``restore(state)`` make a checkpoint.
    ``slip_threshold_eV``: a step whose energy released (work done by the grip minus energy
    change) exceeds it is a slip.  ``predictor``: each step starts from the polynomial extrapolation of
    the last accepted states of every ribbon atom to the new grip displacement ("secant": the last converged
    increment scaled to the new step, as continuation methods do; "quadratic": through the last three), the
    grip's controlled component moved exactly; with "none" (or right after a slip) only the grip moves.
    """

    def __init__(self, sim: RibbonSimulation, loading: Loading, minimiser: Minimiser = Minimiser(), *,
                 slip_threshold_eV: float = 0.01, start_ftol_eV_per_nm: float | None = None,
                 predictor: str = "none", adaptive: "AdaptiveSteps | None" = None, saddle_exit: bool = False):
        self.sim = sim
        self.loading = loading
        self.minimiser = minimiser
        self.slip_threshold_eV = slip_threshold_eV
        #: force tolerance of the relaxation and of the first ``loading.start_steps`` steps (None: the
        #: minimiser's).  The grip force is a sum over the grip, and what the tolerance leaves on the free atoms
        #: lags coherently along the soft sliding mode: at ftol 0.01 eV/nm the first steps of the L = 5 nm
        #: constrained zigzag slide read +10 % (0.0437 vs 0.0398 nN at 0.0025 nm) and the initial stiffness
        #: 16.7 N/m against 15.16 at 1e-4 eV/nm; 1e-3 eV/nm gives 15.06 (-0.7 %).
        self.start_ftol_eV_per_nm = start_ftol_eV_per_nm
        if predictor not in PREDICTORS:
            raise AtomisticSetupError(f"predictor = {predictor!r}: allowed {', '.join(map(repr, PREDICTORS))}")
        # the predictor extrapolates gathered (wrapped) coordinates: only for a non-periodic box
        self.predictor = predictor if sim.system.periodic_nm is None else "none"
        self._order = PREDICTORS.index(self.predictor)     # 0 none, 1 secant, 2 quadratic
        self.adaptive = adaptive
        if adaptive is not None:
            adaptive.check()
        self.axis = loading.controlled_axis
        self.ref_A: np.ndarray | None = None       # (n_atoms, 3) relaxed flat start
        self.energy_ref_eV = 0.0
        self.prev: StepResult | None = None
        self.phase = None
        self._fixes: list[str] = []
        # the predictor's history on the current branch, newest last: (displacement nm, (n_atoms, 3) positions,
        # grip force nN); restarted by a slip
        self._hist: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._at_accepted = True                   # LAMMPS holds the last accepted state (no trial since)
        self._calls_mark = 0
        self.grid_index = 0                        # the last accepted displacement is loading.displacement_nm(grid_index)
        self.m_try = 1                             # adaptive: the next trial step in grid steps
        self._good_at_m = 0                        # adaptive: accepted steps in a row at m_try
        self.n_accepted = 0
        self.sim.command(f"min_style {minimiser.lammps_style}")
        self._newtons: dict[str, NewtonMinimiser] = {}     # min_style "newton": one per phase (its coordinates)
        # (not for a periodic box: its gathered coordinates are wrapped, LAMMPS CG runs there)
        self._use_newton = minimiser.style == "newton" and sim.system.periodic_nm is None
        self._newton_fallbacks = 0                 # minimisations LAMMPS CG finished after the Newton one failed
        #: saddle exits (min_style "newton" only): every accepted state's lowest stiffness mode is checked, and a
        #: state where it is negative is left along it (SaddleExit) -- the continuum's exits along negative
        #: curvature.  A start exactly mirror-symmetric (an unconstrained armchair or zigzag slide) has no force
        #: along an antisymmetric mode, so a minimiser climbs the symmetric branch past its bifurcation.
        if saddle_exit and not self._use_newton:
            raise AtomisticSetupError("saddle_exit needs min_style 'newton' (its stiffness matrix preconditions the "
                                      "lowest-mode search) and a non-periodic box")
        self.saddle = SaddleExit() if saddle_exit else None
        self.sim.command(f"min_modify norm max line {minimiser.line_search}")

    # --- fixes per phase ------------------------------------------------------------
    def _set_phase(self, phase: str) -> None:
        """phase: 'relax' (grip and ribbon free), 'lift' (grip held), 'load' (the mode's grip conditions).

        The scene constraints act in 'lift' and 'load' only: relaxed under them, the start was not an
        equilibrium of the free ribbon -- the held atoms kept the forces of the built lattice (edge
        relaxation), and the grip read them as a reaction at zero displacement (1.9 nN lateral in the L = 5 nm
        constrained zigzag slide with every lateral coordinate held, 0.29 nN with the midline)."""
        if phase == self.phase:
            return
        # fixes act in the order they are defined: gsum first, so its vector is the grip's raw
        # potential force; then the grip's free directions (aveforce), then the scene constraints
        self.sim.commands([f"unfix {fid}" for fid in self._fixes])
        held = set(self.loading.prescribed)
        if phase == "relax":
            grip = ["fix gsum grip setforce NULL NULL NULL"]
        elif phase == "lift" or len(held) == 3:
            grip = ["fix gsum grip setforce 0.0 0.0 0.0"]
        else:   # prescribed components held, the others free: the rigid grip moves along them under zero net force
            grip = ["fix gsum grip setforce " + " ".join("0.0" if c in held else "NULL" for c in COMPONENTS),
                    "fix gave grip aveforce " + " ".join("NULL" if c in held else "0.0" for c in COMPONENTS)]
        cons = []
        if self.loading.lateral == "fixed" and phase != "relax":
            # the continuum's lateral constraint holds the centreline: hold the lateral motion of one line of
            # carbons at the centre (System.midline) and of the rigid grip, not of every atom -- freezing every
            # atom's lateral coordinate blocks the Poisson contraction and REBO's internal relaxation and
            # stiffens the ribbon from the uniaxial ~261 to ~348 N/m (zigzag; see atomistic.build)
            cons += ["fix clat midline setforce NULL 0.0 NULL", "fix clatg grip setforce NULL 0.0 NULL"]
        if self.loading.normal == "fixed" and phase != "relax":
            # every atom's height: a flat sheet under in-plane load has no normal contraction to block
            cons.append("fix cnorm ribbon setforce NULL NULL 0.0")
        self.sim.commands(grip + cons)
        self._fixes = [c.split()[1] for c in grip + cons]
        self.phase = phase

    @contextmanager
    def _start_tolerance(self, k: int):
        """The minimiser with the start tolerance while step k (0 = the relaxation) is one of the first steps."""
        m = self.minimiser
        tight = self.start_ftol_eV_per_nm
        if tight is not None and k <= self.loading.start_steps and tight < m.ftol_eV_per_nm:
            self.minimiser = replace(m, ftol_eV_per_nm=tight)
        try:
            yield
        finally:
            self.minimiser = m

    # --- one minimisation --------------------------------------------------------------
    def _largest_free_force(self, f: np.ndarray) -> float:
        """Largest force (eV/A) on a free ribbon atom; f: (n_atoms, 3)."""
        free = self.sim.free_idx
        return float(np.linalg.norm(f[free], axis=1).max()) if len(free) else 0.0

    def _minimise(self, step: int, max_iterations: int | None = None) -> tuple[int, float, np.ndarray, float]:
        """Minimise from the current state.  max_iterations caps a trial (no fallback then: the trial
        is rejected instead).  The force calls are counted by the simulation (sim.force_calls)."""
        m = self.minimiser
        sim = self.sim
        cap = max_iterations is not None
        iters, _ = sim.minimize(m.ftol_eV_per_A, max_iterations if cap else m.max_iterations, m.max_evaluations)
        energy, f = sim.evaluate()
        fmax = self._largest_free_force(f)
        if fmax > m.ftol_eV_per_A * m.accept_factor and m.fallback and m.fallback != m.lammps_style and not cap:
            sim.command(f"min_style {m.fallback}")
            it, _ = sim.minimize(m.ftol_eV_per_A, m.max_iterations, m.max_evaluations)
            iters += it
            sim.command(f"min_style {m.lammps_style}")
            energy, f = sim.evaluate()
            fmax = self._largest_free_force(f)
        # the grip-force rule: the grip force is read as minus the grip's potential force, which equals the
        # load the ribbon carries only when the free atoms are balanced as a whole.  Their net residual force
        # (along the controlled direction) is the error of the grip force (the soft modes -- the ribbon
        # sliding over the weak corrugation, its uniform stretch -- leave every per-atom force below ftol
        # while their sum is still ~1e-2 nN on a 5 nm ribbon), so minimise on with ftol / 4, / 16, ... until
        # it is below net_ftol_nN
        rounds = 0
        while (m.net_ftol_nN is not None and fmax <= m.ftol_eV_per_A * m.accept_factor and rounds < 4
               and self._net_free_force_nN(f) > m.net_ftol_nN and iters < (max_iterations or m.max_iterations)):
            rounds += 1
            it, _ = sim.minimize(m.ftol_eV_per_A / 4 ** rounds, max_iterations or m.max_iterations,
                                 m.max_evaluations)
            iters += it
            energy, f = sim.evaluate()
            fmax = self._largest_free_force(f)
        return iters, energy, f, fmax

    @property
    def newton(self) -> NewtonMinimiser | None:
        """The load phase's NewtonMinimiser (None before its first use)."""
        return self._newtons.get("load")

    def _newton_dofs(self, phase: str = "load") -> Dofs:
        """The generalised coordinates of a phase (see ``_set_phase``).  'relax': every ribbon atom's three
        components; 'load': each free atom's components that no scene constraint holds, and one rigid translation
        per grip component that fix aveforce leaves free."""
        ld, sim = self.loading, self.sim
        if phase == "relax":
            r = np.repeat(sim.ribbon_idx, 3)
            return Dofs(r, np.tile(np.arange(3), len(sim.ribbon_idx)), [])
        held_all = {"normal"} if ld.normal == "fixed" else set()
        held_grip = set(ld.prescribed) | held_all | ({"lateral"} if ld.lateral == "fixed" else set())
        mid = (sim.system.midline if ld.lateral == "fixed" and sim.system.midline is not None
               else np.zeros(sim.n_atoms, bool))
        atoms, comps = [], []
        for a in sim.free_idx:
            for c, name in enumerate(COMPONENTS):
                if name in held_all or (name == "lateral" and mid[a]):
                    continue
                atoms.append(int(a))
                comps.append(c)
        groups = [(sim.grip_idx, c) for c, name in enumerate(COMPONENTS) if name not in held_grip]
        return Dofs(np.array(atoms, int), np.array(comps, int), groups)

    def _newton_minimise(self, step: int, x: np.ndarray, max_iterations: int | None):
        """Minimise from positions x with the phase's NewtonMinimiser; where it fails (no convergence within its
        iterations, a line search that finds no decrease, a stiffness no shift makes positive definite) LAMMPS CG
        continues from its best state, unless the trial is capped (it is rejected then).  Returns _minimise's
        tuple."""
        m = self.minimiser
        if self.phase not in self._newtons:
            self._newtons[self.phase] = NewtonMinimiser(self.sim.evaluate_positions, self._newton_dofs(self.phase))
        newton = self._newtons[self.phase]

        def converged(f):
            # LAMMPS's own rule (norm max over every atom, after the fixes) and the grip-force rule
            return (float(np.sqrt((f * f).sum(axis=1)).max()) <= m.ftol_eV_per_A
                    and (m.net_ftol_nN is None or self._net_free_force_nN(f) <= m.net_ftol_nN))

        ok, iters, energy, f, xb = newton.solve(x, converged, max_iterations or m.max_iterations)
        if ok or max_iterations is not None:
            if not ok:
                self.sim.set_positions_A(xb)
                energy, f = self.sim.evaluate()
            return iters, energy, f, self._largest_free_force(f)
        self._newton_fallbacks += 1
        self.sim.set_positions_A(xb)
        it, energy, f, fmax = self._minimise(step)
        return iters + it, energy, f, fmax

    def _net_free_force_nN(self, f: np.ndarray) -> float:
        """Net residual force on the free atoms along the controlled direction (the error of the curve's force;
        the other components, e.g. a ribbon drifting sideways in an unconstrained slide or peel, converge
        very slowly and only enter the lateral reactions)."""
        return abs(float(f[self.sim.free_idx, self.axis].sum())) * EV_PER_A_IN_NN

    def _grip_force_nN(self) -> tuple[float, float, float]:
        # fix setforce's vector: the grip's total potential force before the fix changed it
        f = [float(self.sim.lmp.extract_fix("gsum", 0, 1, i)) for i in range(3)]
        return tuple(-v * EV_PER_A_IN_NN for v in f)   # the grip applies minus that

    def _measure(self, step: int, disp_nm: float, iters: int, energy: float, f: np.ndarray, fmax: float,
                 wall: float) -> tuple[StepResult, np.ndarray]:
        """The StepResult of the current (minimised) state and its (n_atoms, 3) positions; no side effects."""
        sim = self.sim
        x = sim.positions_A()
        u = (x - self.ref_A) / NM
        m = self.minimiser
        converged = fmax <= m.ftol_eV_per_A * m.accept_factor
        res = StepResult(step=step, end_displacement_nm=disp_nm, force_nN=self._grip_force_nN(),
                         end_nm=tuple(u[sim.grip_idx].mean(axis=0)), tail_nm=tuple(u[sim.tail_idx].mean(axis=0)),
                         energy_eV=energy - self.energy_ref_eV, iterations=iters, fmax_free_eV_per_A=fmax,
                         net_force_free_eV_per_A=tuple(f[sim.free_idx].sum(axis=0)), converged=converged,
                         wall_s=wall, positions_A=x[sim.ribbon_idx],
                         force_calls=sim.force_calls - self._calls_mark)
        if self.prev is not None and step > 0:
            a = self.axis
            work = 0.5 * (res.force_nN[a] + self.prev.force_nN[a]) / EV_PER_A_IN_NN * NM \
                * (disp_nm - self.prev.end_displacement_nm)          # eV: nN -> eV/A -> eV/nm, times nm
            released = work - (res.energy_eV - self.prev.energy_eV)
            res.released_eV = float(max(released, 0.0))
            res.slip = bool(released > self.slip_threshold_eV)
        return res, x

    def _result(self, step: int, disp_nm: float, iters: int, energy: float, f: np.ndarray, fmax: float,
                wall: float) -> StepResult:
        res, x = self._measure(step, disp_nm, iters, energy, f, fmax, wall)
        return self._commit(res, x)

    def _commit(self, res: StepResult, x: np.ndarray) -> StepResult:
        """Accept res (x: its positions): the convergence check, then the predictor's history."""
        m = self.minimiser
        if not res.converged:
            raise LammpsRunError(
                f"step {res.step}: the minimiser did not converge (largest force on a free ribbon atom "
                f"{res.fmax_free_eV_per_A * NM:.3g} eV/nm > ftol {m.ftol_eV_per_nm:g} eV/nm after "
                f"{res.iterations} iterations); raise [atomistic] max_iterations or ftol_eV_per_nm")
        entry = (res.end_displacement_nm, x, np.asarray(res.force_nN, float))
        self._hist = [entry] if (self.prev is None or res.step == 0 or res.slip) else (self._hist + [entry])[-3:]
        if res.slip and self.newton is not None:
            self.newton.mark_stale()              # another branch: the stiffness of the last one is no guide
        self._at_accepted = True
        self._calls_mark = self.sim.force_calls
        self.prev = res
        self.n_accepted = res.step
        return res

    def relax(self) -> StepResult:
        """Step 0: relax the flat start (AB or BA) with the grip and the ribbon free, then minimise again under
        the mode's grip conditions and the scene constraints (see ``_set_phase``); the relaxed state is the
        reference of u and energy, and the reaction at zero displacement is only the minimiser's residual."""
        t = time.perf_counter()
        self._set_phase("relax")
        self.ref_A = self.sim.positions_A()
        newton = self._use_newton
        with self._start_tolerance(0):
            iters, energy, f, fmax = (self._newton_minimise(0, self.ref_A, None) if newton else self._minimise(0))
        if "relax" in self._newtons:        # its phase does not come back: only its counters are kept
            self._newtons["relax"].release()
        self.ref_A = self.sim.positions_A()
        self.energy_ref_eV = energy
        if self.loading.lift_nm:
            self._set_phase("lift")
            nl = self.loading.n_lift_steps
            for k in range(1, nl + 1):
                dz = (min(k * self.loading.step_nm, self.loading.lift_nm)
                      - min((k - 1) * self.loading.step_nm, self.loading.lift_nm))
                self.sim.command(f"displace_atoms grip move 0 0 {dz * NM:.10f} units box")
                it, energy, f, fmax = self._minimise(0)
                iters += it
        self._set_phase("load")
        with self._start_tolerance(0):
            it, energy, f, fmax = (self._newton_minimise(0, self.sim.positions_A(), None) if newton
                                   else self._minimise(0))
        iters += it
        self.prev = None
        return self._result(0, 0.0, iters, energy, f, fmax, time.perf_counter() - t)

    def _trial(self, k: int, grid_k: int, d_nm: float, max_iterations: int | None,
               predict: bool, newton: bool = False) -> tuple[StepResult, np.ndarray]:
        """Minimise at grip displacement d_nm (grid point grid_k) from the last accepted state; nothing is
        committed.  newton: with the NewtonMinimiser (from the predicted or the plain start), else LAMMPS."""
        t = time.perf_counter()
        self._set_phase("load")
        dd = d_nm - self.prev.end_displacement_nm
        x0 = self._hist[-1][1]
        if predict:
            x = x0.copy()
            r = self.sim.ribbon_idx
            x[r] = self._extrapolate([h[1][r] for h in self._hist], d_nm)
            g = self.sim.grip_idx
            x[g, self.axis] = x0[g, self.axis] + dd * NM          # the grip's controlled component: exact
        if newton:
            if not predict:                                     # the plain start: only the grip moved
                x = x0.copy()
                x[self.sim.grip_idx, self.axis] += dd * NM
            self._at_accepted = False
            with self._start_tolerance(grid_k):
                iters, energy, f, fmax = self._newton_minimise(k, x, max_iterations)
            return self._measure(k, d_nm, iters, energy, f, fmax, time.perf_counter() - t)
        if predict:
            self.sim.set_positions_A(x)
        else:     # only the grip moves (LAMMPS moves it: the plain scheme exactly as before)
            if not self._at_accepted:       # a rejected trial left its state: back to the accepted one
                self.sim.set_positions_A(x0)
            move = [0.0, 0.0, 0.0]
            move[self.axis] = dd * NM
            self.sim.command(f"displace_atoms grip move {move[0]:.10f} {move[1]:.10f} {move[2]:.10f} units box")
        self._at_accepted = False
        with self._start_tolerance(grid_k):
            iters, energy, f, fmax = self._minimise(k, max_iterations)
        return self._measure(k, d_nm, iters, energy, f, fmax, time.perf_counter() - t)

    def _extrapolate(self, values: list, d_nm: float):
        """Lagrange extrapolation to d_nm through the last min(order + 1, len) history points (values in order)."""
        n = min(self._order + 1, len(self._hist))
        ds = [h[0] for h in self._hist[-n:]]
        out = 0.0
        for i, (di, vi) in enumerate(zip(ds, values[-n:])):
            w = 1.0
            for j, dj in enumerate(ds):
                if j != i:
                    w *= (d_nm - dj) / (di - dj)
            out = out + w * vi
        return out

    def _can_predict(self) -> bool:
        # the history is restarted by a slip: the increment of a jump says nothing about the next branch
        return self._order > 0 and len(self._hist) >= 2

    def _settle(self, k: int, grid_k: int) -> StepResult:
        """The accepted result of one step to d_nm (no cap).  A predicted step that slips is redone from
        the last equilibrium with only the grip moved: near a fold the predictor could carry the state
        into another basin while the current branch still exists, and the plain start is the one a
        fixed-step run without predictor uses, so the slip lands on the same branch end.  With min_style
        "newton" the NewtonMinimiser takes the step (from the plain start where there is no prediction, except
        right after a slip: that step is LAMMPS CG's from the plain start, as a fixed-step run takes it), and
        a step of it that slips is redone the same way."""
        d_nm = self.loading.displacement_nm(grid_k)
        pred = self._can_predict()
        newton_slips = self._use_newton and self.minimiser.slip_style == "newton"
        newton = self._use_newton and (pred or not self.prev.slip or newton_slips)
        res, x = self._trial(k, grid_k, d_nm, None, pred, newton)
        # the redo is the slip minimiser's from the plain start: not when this trial already was that
        if res.slip and (pred or newton != newton_slips):
            first = res
            if self.newton is not None:
                self.newton.mark_stale()
            res, x = self._trial(k, grid_k, d_nm, None, False, newton_slips)
            res.iterations += first.iterations
        if self.saddle is not None:
            res, x = self._exit_saddle(k, d_nm, res, x)
        res.force_calls = self.sim.force_calls - self._calls_mark
        return self._commit(res, x)

    def _saddle_mode(self, x: np.ndarray) -> np.ndarray | None:
        """The lowest stiffness mode at positions x where it is negative (x is a saddle), else None; LAMMPS is left
        at x.  None too before the Newton minimiser's first load step (no preconditioner yet)."""
        newton = self._newtons.get("load")
        if self.saddle is None or newton is None:
            return None
        lam, mode = self.saddle.lowest_mode(self.sim.evaluate_positions, x, newton)
        self.sim.set_positions_A(x)
        return mode if lam < -self.saddle.tol_eV_per_A2 else None

    def _exit_saddle(self, k: int, d_nm: float, res: StepResult, x: np.ndarray) -> tuple[StepResult, np.ndarray]:
        """res (positions x) if its lowest stiffness mode is not negative, else the minimum reached from x moved
        along that mode (the side of lower energy), measured as a step result (a slip where it releases energy)."""
        t = time.perf_counter()
        mode = self._saddle_mode(x)
        if mode is None:
            return res, x
        newton = self._newtons["load"]
        xs = [newton.dofs.apply(x, sgn * self.saddle.kick_A * mode) for sgn in (1.0, -1.0)]
        x1 = min(xs, key=lambda y: self.sim.evaluate_positions(y)[0])
        self.saddle.exits += 1
        newton.mark_stale()                       # another branch: K of the saddle is no guide
        self._at_accepted = False
        with self._start_tolerance(k):
            iters, energy, f, fmax = self._newton_minimise(k, x1, None)
        out, x = self._measure(k, d_nm, res.iterations + iters, energy, f, fmax, res.wall_s + time.perf_counter() - t)
        return out, x

    def step(self, k: int) -> StepResult:
        """Load step k of the scene's grid (after step k - 1 or a restore at it)."""
        res = self._settle(k, k)
        self.grid_index = k
        return res

    @property
    def finished(self) -> bool:
        return self.grid_index >= self.loading.n_steps

    def advance(self) -> StepResult:
        """The next accepted load step: one grid step, or with ``adaptive`` m grid steps (m a power of 2).

        A long trial (m > 1) is rejected and halved when it does not converge within its iteration cap,
        releases more than slip_threshold_eV, its controlled force turns inside it, or its grip force departs
        from the secant extrapolation of the last two accepted forces by more than ``force_tol_nN``; at m = 1
        the step is taken as the fixed-step run takes it, so a slip lands on the same grid point (within one
        scene step).  After a
        rejection the step does not grow; after a slip it restarts at one grid step; it doubles after
        ``grow_after`` accepted steps in a row.
        """
        if self.finished:
            raise LammpsRunError("the load path is finished")
        k = self.n_accepted + 1
        ad = self.adaptive
        i = self.grid_index
        if ad is None:
            return self.step(i + 1)
        # the first start_steps steps (refined or not) are all one grid step long: they carry the initial
        # stiffness, read from the points within 10 % of the first peak's displacement; growing from the second
        # step left an early peak (L = 20 nm unconstrained armchair, 0.0375 nm) three points there, whose straight
        # line read the secant of the convex MD curve (37.2 N/m against the tangent's 34.1)
        n_fixed = max(self.loading._start[0], self.loading.start_steps)
        m = 1 if i < n_fixed else min(self.m_try, self.loading.n_steps - i)
        iters, rejected = 0, False
        while m > 1:
            d = self.loading.displacement_nm(i + m)
            pred = self._can_predict()
            cap = max(ad.min_trial_iterations, int(ad.trial_iteration_factor * max(self.prev.iterations, 1)))
            res, x = self._trial(k, i + m, d, cap, pred, self._use_newton and pred)
            iters += res.iterations
            ok = res.converged and not res.slip
            if ok and len(self._hist) >= 2:
                (d1, _, f1), (d2, _, f2) = self._hist[-2:]
                expected = f2 + (f2 - f1) * ((d - d2) / (d2 - d1))      # the secant of the last two forces
                a = self.axis
                # a turning point of the controlled force inside the step -- the parabola through the last two
                # forces and the trial's has slopes of opposite signs at the step's ends: refine, so that a
                # smooth peak is recorded at the grid point a fixed-step run records it at
                ca, cb, _ = np.polyfit([d1, d2, d], [f1[a], f2[a], res.force_nN[a]], 2)
                ok = (float(np.abs(np.asarray(res.force_nN) - expected).max()) <= ad.force_tol_nN
                      and (2 * ca * d2 + cb) * (2 * ca * d + cb) > 0)
            if ok and self._saddle_mode(x) is not None:
                ok = False          # a long step that ends past a bifurcation is refined: the exit is one grid step
            if ok:
                res.iterations = iters
                res.force_calls = self.sim.force_calls - self._calls_mark
                self._commit(res, x)
                break
            rejected = True
            m //= 2
        else:
            res = self._settle(k, i + 1)
            res.iterations += iters
            m = 1
        self.grid_index = i + m
        if res.slip:
            self.m_try, self._good_at_m = 1, 0
        elif rejected:
            self.m_try, self._good_at_m = m, 0
        else:
            self._good_at_m += 1
            if self._good_at_m >= ad.grow_after:
                self.m_try, self._good_at_m = min(2 * m, ad.max_multiple(self.loading)), 0
            else:
                self.m_try = m
        return res

    # --- checkpoints ------------------------------------------------------------------------
    def state(self) -> dict:
        """Everything needed to continue after the last step (plain arrays and numbers)."""
        p = self.prev
        r = self.sim.ribbon_idx
        return {"positions_A": self._hist[-1][1][r], "ref_A": self.ref_A,
                "energy_ref_eV": self.energy_ref_eV,
                "prev_step": p.step, "prev_disp_nm": p.end_displacement_nm,
                "prev_force_nN": np.array(p.force_nN), "prev_energy_eV": p.energy_eV,
                "prev_slip": p.slip, "prev_iterations": p.iterations,
                "history_disp_nm": np.array([h[0] for h in self._hist]),
                "history_positions_A": np.array([h[1][r] for h in self._hist]),
                "history_force_nN": np.array([h[2] for h in self._hist]),
                "grid_index": self.grid_index, "m_try": self.m_try, "good_at_m": self._good_at_m,
                "newton_fallbacks": self._newton_fallbacks,
                "newton_phases": np.array(sorted(self._newtons), dtype=str),
                **{f"newton_{ph}_{k}": v for ph, nw in self._newtons.items() for k, v in nw.state().items()},
                **({} if self.saddle is None else self.saddle.state())}

    def restore(self, state: dict) -> None:
        x = self.sim.positions_A()
        r = self.sim.ribbon_idx
        x[r] = np.asarray(state["positions_A"])
        self.sim.set_positions_A(x)
        self._hist = []
        if "history_disp_nm" in state:
            for d, xr, fr in zip(state["history_disp_nm"], state["history_positions_A"], state["history_force_nN"]):
                xh = x.copy()
                xh[r] = xr
                self._hist.append((float(d), xh, np.asarray(fr, float)))
        else:       # a checkpoint without history: restart it at the restored state
            self._hist = [(float(state["prev_disp_nm"]), x, np.asarray(state["prev_force_nN"], float))]
        self.ref_A = np.asarray(state["ref_A"])
        self.energy_ref_eV = float(state["energy_ref_eV"])
        self.prev = StepResult(step=int(state["prev_step"]), end_displacement_nm=float(state["prev_disp_nm"]),
                               force_nN=tuple(np.asarray(state["prev_force_nN"], float)), end_nm=(0, 0, 0),
                               tail_nm=(0, 0, 0), energy_eV=float(state["prev_energy_eV"]),
                               iterations=int(state.get("prev_iterations", 0)),
                               fmax_free_eV_per_A=0.0, net_force_free_eV_per_A=(0, 0, 0), converged=True,
                               slip=bool(state.get("prev_slip", False)))
        self.n_accepted = self.prev.step
        self.grid_index = int(state.get("grid_index", self.prev.step))
        self.m_try = int(state.get("m_try", 1))
        self._good_at_m = int(state.get("good_at_m", 0))
        self._calls_mark = self.sim.force_calls
        self._set_phase("load")
        # the Newton minimisers as they were (stiffness, L-BFGS pairs, stale flag): without them the resumed
        # run would recompute the stiffness where the uninterrupted one kept it and take another, equally
        # converged path; a checkpoint without them (a CG run's, or from before they were stored) starts afresh
        self._newtons = {}
        self._newton_fallbacks = int(state.get("newton_fallbacks", 0))
        for ph in (str(p) for p in np.atleast_1d(state.get("newton_phases", np.array([], dtype=str)))):
            nw = NewtonMinimiser(self.sim.evaluate_positions, self._newton_dofs(ph))
            pre = f"newton_{ph}_"
            try:
                nw.restore({k[len(pre):]: v for k, v in state.items() if k.startswith(pre)})
            except (KeyError, ValueError) as exc:
                raise LammpsRunError(f"the checkpoint's Newton state ({ph}) does not fit this run: {exc}") from None
            self._newtons[ph] = nw
        if self.saddle is not None:
            self.saddle.restore(state)

    def describe(self) -> dict:
        m = self.minimiser
        ad = self.adaptive
        cg = (f"LAMMPS minimize, min_style {m.lammps_style} (norm max, line search {m.line_search})"
              + (f", {m.fallback} fallback" if m.fallback else ""))
        out = {"algorithm": cg, "etol": 0.0, "ftol_eV_per_nm": m.ftol_eV_per_nm, "max_iterations": m.max_iterations,
               "max_evaluations": m.max_evaluations, "accept_factor": m.accept_factor,
               "net_ftol_nN": m.net_ftol_nN,
               "predictor": self.predictor,
               "slip_min_style": m.slip_style if m.style == "newton" else None,
               "adaptive_steps": None if ad is None else asdict(ad)}
        if m.style == "newton":
            nw = self._newtons.values()
            out["algorithm"] = ("newton: L-BFGS preconditioned by a finite-difference stiffness matrix (atoms "
                                "coloured by distance), Armijo backtracking on the energy, LAMMPS evaluating; "
                                f"{cg} for the steps after a slip, a slip's redo and where it fails"
                                if self._use_newton else cg + " (newton needs a non-periodic box)")
            out["newton"] = {**asdict(next(iter(nw)).options if nw else NewtonOptions()),
                             "stiffness_matrices": sum(n.hessians for n in nw),
                             "stiffness_force_calls": sum(n.hessian_calls for n in nw),
                             "shifted_stiffness_matrices": sum(n.shifts for n in nw),
                             "fallbacks": self._newton_fallbacks}
        if self.saddle is not None:
            out["saddle_exit"] = {"checks": self.saddle.checks, "exits": self.saddle.exits,
                                  "unconverged": self.saddle.unconverged,
                                  "tol_eV_per_A2": self.saddle.tol_eV_per_A2, "kick_A": self.saddle.kick_A}
        return out


def save_checkpoint(path: str | Path, n_steps: int, state: dict, extra: dict | None = None) -> None:
    """Atomic (temp file + os.replace) npz holding the step count n and the run state."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, n_steps=n_steps, **{k: np.asarray(v) for k, v in state.items()},
                 **{f"extra_{k}": np.asarray(v) for k, v in (extra or {}).items()})
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def load_checkpoint(path: str | Path) -> tuple[int, dict, dict]:
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    n = int(data.pop("n_steps"))
    extra = {k[6:]: data.pop(k) for k in list(data) if k.startswith("extra_")}
    return n, data, extra


@lru_cache(maxsize=None)
def kc_equilibrium_spacing_nm(interlayer_file: str = "CC.KC-full", cutoff_nm: float = 1.6, taper: bool = True,
                              bond_nm: float = 0.142) -> float:
    """Spacing d minimising the energy of an infinite rigid AB bilayer under kolmogorov/crespi/full.

    Periodic 2-layer cell (in-plane ~4 nm square, whole lattice cells); Brent on d.
    """
    from scipy.optimize import minimize_scalar  # noqa: PLC0415

    from .build import honeycomb  # noqa: PLC0415

    a = bond_nm * NM
    cx, cy = math.sqrt(3.0) * a, 3.0 * a
    nx, ny = math.ceil(40.0 / cx), math.ceil(40.0 / cy)
    Lx, Ly = nx * cx, ny * cy
    bottom = honeycomb(0, Lx, 0, Ly, a, 0.0)
    top = honeycomb(0, Lx, 0, Ly, a, a)
    top[:, 1] = np.mod(top[:, 1], Ly)
    kc = potential_file(interlayer_file)
    nb, n = len(bottom), len(bottom) + len(top)
    x = np.zeros((n, 3))
    x[:nb, :2], x[nb:, :2], x[nb:, 2] = bottom, top, 3.4
    with LammpsSession() as ses:
        # the bottom layer is type 2, molecule 2; the top type 1, molecule 1 (KC/full acts between molecules)
        ses.create_atoms([[0.0, Lx], [0.0, Ly], [-10.0, 20.0]], x, [2] * nb + [1] * len(top), boundary="p p f",
                         atom_style="full", extra=["newton on"])
        ses.commands([f"group top id {nb + 1}:{n}", "set atom * mol 2", "set group top mol 1",
                      f"pair_style hybrid/overlay {kc_pair_style(cutoff_nm * NM, taper)}",
                      f"pair_coeff * * kolmogorov/crespi/full {kc} C C", "thermo_style custom step pe"])
        state = {"z": 3.4}

        def energy(z):
            ses.command(f"displace_atoms top move 0 0 {z - state['z']:.12f} units box")
            state["z"] = z
            ses.run0()
            return ses.energy_eV() / len(top)

        res = minimize_scalar(energy, bounds=(3.0, 3.9), method="bounded", options={"xatol": 1e-6})
        return float(res.x) / NM
