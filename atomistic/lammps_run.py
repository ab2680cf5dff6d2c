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
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .build import MOL_SUBSTRATE, NM, System, write_lammps_data
from .errors import AtomisticSetupError, LammpsRunError
from .lammps_loader import new_lammps, potential_file

EV_PER_A_IN_NN = 1.602176634          # 1 eV/Angstrom = 1.602 nN
MODES = ("peel", "peel-fixed", "slide", "slide-lifted")
INTRALAYER = {  # name -> (pair style with its arguments, default potential file, elements it has)
    "rebo": ("rebo", "CH.rebo", ("C", "H")),
    "airebo": ("airebo 3.0 1 1", "CH.airebo", ("C", "H")),
    "tersoff": ("tersoff", "BNC.tersoff", ("C",)),
}
MIN_STYLES = ("cg", "fire", "sd")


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
        return [f"pair_style hybrid/overlay {style} kolmogorov/crespi/full {self.cutoff_nm * NM:.6f} {int(bool(self.taper))}",
                f"pair_coeff * * {name} {intra_file} C {h} NULL",
                f"pair_coeff * * kolmogorov/crespi/full {kc_file} C {h_kc} C"] \
            + (["pair_coeff 2 3 none"] if h_kc == "NULL" else [])    # ribbon H - substrate: no sub-style acts


@dataclass(frozen=True)
class Minimiser:
    """Energy minimisation per load step: LAMMPS ``minimize 0 ftol maxiter maxeval`` with
    ``min_modify norm max`` (ftol bounds the largest per-atom force), etol = 0 so that only
    the force criterion stops it; if a line search stalls above ftol, ``fallback`` (FIRE)
    continues.  A step is accepted when the largest force on a free ribbon atom is
    <= accept_factor * ftol; otherwise the run stops with LammpsRunError."""

    style: str = "cg"
    ftol_eV_per_nm: float = 0.01            # 1e-3 eV/Angstrom
    max_iterations: int = 20000
    max_evaluations: int = 200000
    fallback: str | None = "fire"
    accept_factor: float = 1.0

    def __post_init__(self):
        if self.style not in MIN_STYLES:
            raise AtomisticSetupError(f"min_style = {self.style!r}: allowed {', '.join(map(repr, MIN_STYLES))}")
        if self.fallback is not None and self.fallback not in MIN_STYLES:
            raise AtomisticSetupError(f"min_fallback = {self.fallback!r}: allowed {', '.join(map(repr, MIN_STYLES))}")
        if not self.ftol_eV_per_nm > 0:
            raise AtomisticSetupError(f"ftol_eV_per_nm = {self.ftol_eV_per_nm!r}: must be > 0")
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise AtomisticSetupError(f"max_iterations = {self.max_iterations!r}: must be an integer >= 1")

    @property
    def ftol_eV_per_A(self) -> float:
        return self.ftol_eV_per_nm / NM


@dataclass(frozen=True)
class Loading:
    """Displacement control of the grip (see the module docstring)."""

    mode: str
    end_displacement_nm: float
    step_nm: float
    lift_nm: float = 0.0
    lateral: str = "free"
    normal: str = "free"

    def __post_init__(self):
        if self.mode not in MODES:
            raise AtomisticSetupError(f"mode = {self.mode!r}: allowed {', '.join(map(repr, MODES))}")
        if not (self.step_nm > 0 and self.end_displacement_nm >= self.step_nm):
            raise AtomisticSetupError(f"step_nm = {self.step_nm!r}: must be > 0 and <= end_displacement_nm")
        for key in ("lateral", "normal"):
            if getattr(self, key) not in ("free", "fixed"):
                raise AtomisticSetupError(f"{key} = {getattr(self, key)!r}: allowed 'free', 'fixed'")
        if self.mode in ("peel", "peel-fixed", "slide-lifted") and self.normal == "fixed":
            raise AtomisticSetupError(f"normal = 'fixed' cannot be combined with mode = {self.mode!r}")
        if self.mode == "slide-lifted" and not self.lift_nm > 0:
            raise AtomisticSetupError(f"lift_nm = {self.lift_nm!r}: slide-lifted needs lift_nm > 0")

    @property
    def controlled_axis(self) -> int:
        return 2 if self.mode in ("peel", "peel-fixed") else 0

    @property
    def n_steps(self) -> int:
        return int(math.ceil(self.end_displacement_nm / self.step_nm - 1e-9))

    def displacement_nm(self, k: int) -> float:
        return min(k * self.step_nm, self.end_displacement_nm)

    @property
    def n_lift_steps(self) -> int:
        return int(math.ceil(self.lift_nm / self.step_nm - 1e-9)) if self.mode == "slide-lifted" else 0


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


def _lammps_message(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return re.sub(r"\s*\((?:\.\./)*src/[^)]*\)", "", text) or type(exc).__name__


class RibbonSimulation:
    """A LAMMPS instance holding one :class:`~atomistic.build.System` (ribbon frame).

    Low-level: energy/forces of the current state, positions in and out.  All MPI ranks
    must call the same methods in the same order (LAMMPS is SPMD); only rank 0 writes
    files (``self.writer``).
    """

    def __init__(self, system: System, interactions: Interactions = Interactions(), *,
                 workdir: str | Path | None = None, log: str | None = None, screen: bool = False):
        self.system = system
        self.interactions = interactions
        has_h = bool((system.ribbon & (system.symbols == "H")).any())
        pair = interactions.pair_commands(has_h)       # checks files before LAMMPS starts
        self.lmp = new_lammps(screen=screen, log=log)
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.nprocs = int(self.lmp.extract_setting("world_size"))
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
        cmds = ["units metal", "dimension 3", f"boundary {boundary}", "atom_style full",
                "atom_modify map array sort 0 0.0", "newton on", f"read_data {data}", *pair,
                f"group ribbon id {_ranges(groups['ribbon'])}",
                f"group substrate id {_ranges(groups['substrate'])}",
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

    # --- plumbing -------------------------------------------------------------------
    def command(self, cmd: str) -> None:
        try:
            self.lmp.command(cmd)
        except Exception as exc:  # the LAMMPS module raises plain Exceptions
            raise LammpsRunError(f"LAMMPS error: {_lammps_message(exc)} (in '{cmd[:60]}')") from None

    def commands(self, cmds) -> None:
        for c in cmds:
            self.command(c)

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- state ------------------------------------------------------------------------
    def gather(self, name: str) -> np.ndarray:
        """(n_atoms, 3) per-atom vector ('x' or 'f') over all ranks, ordered by atom ID."""
        c = self.lmp.gather_atoms(name, 1, 3)
        return np.ctypeslib.as_array(c).reshape(-1, 3).copy()

    def positions_A(self) -> np.ndarray:
        return self.gather("x")

    def set_positions_A(self, x: np.ndarray) -> None:
        import ctypes  # noqa: PLC0415

        x = np.ascontiguousarray(x, dtype=np.float64).ravel()
        self.lmp.scatter_atoms("x", 1, 3, (ctypes.c_double * len(x))(*x))

    def evaluate(self) -> tuple[float, np.ndarray]:
        """(potential energy eV, (n_atoms, 3) forces eV/A) of the current state, after the active fixes."""
        self.command("run 0 post no")
        return float(self.lmp.get_thermo("pe")), self.gather("f")

    def write_dump(self, path: str | Path, step: int) -> None:
        """Append one frame of the ribbon (id mol type x y z, sorted by ID; LAMMPS writes it on rank 0).

        The frame's timestep is the load step, so a resumed run can drop the frames it redoes.
        """
        self.command(f"reset_timestep {int(step)}")
        self.command(f"write_dump ribbon custom {path} id mol type x y z modify sort id append yes format float %.12g")

    def force_call_s(self, repeats: int = 5) -> float:
        """Wall seconds of one energy+force evaluation (``run 0``, which includes its setup)."""
        self.command("run 0 post no")
        t = time.perf_counter()
        for _ in range(repeats):
            self.command("run 0 post no")
        return (time.perf_counter() - t) / repeats


class QuasiStaticRun:
    """Drives one displacement-controlled run on a :class:`RibbonSimulation`.

    Use ``relax()`` once (step 0), then ``step(k)`` for k = 1..n_steps; ``state()`` /
    ``restore(state)`` make a checkpoint.  ``slip_threshold_eV``: a step whose energy
    released (work done by the grip minus energy change) exceeds it is a slip.
    """

    def __init__(self, sim: RibbonSimulation, loading: Loading, minimiser: Minimiser = Minimiser(), *,
                 slip_threshold_eV: float = 0.01):
        self.sim = sim
        self.loading = loading
        self.minimiser = minimiser
        self.slip_threshold_eV = slip_threshold_eV
        self.axis = loading.controlled_axis
        self.ref_A: np.ndarray | None = None       # (n_atoms, 3) relaxed flat start
        self.energy_ref_eV = 0.0
        self.prev: StepResult | None = None
        self.phase = None
        self._fixes: list[str] = []
        self.sim.command(f"min_style {minimiser.style}")
        self.sim.command("min_modify norm max")

    # --- fixes per phase ------------------------------------------------------------
    def _set_phase(self, phase: str) -> None:
        """phase: 'relax' (grip free), 'lift' (grip held), 'load' (the mode's grip conditions)."""
        if phase == self.phase:
            return
        # fixes act in the order they are defined: gsum first, so its vector is the grip's raw
        # potential force; then the grip's free directions (aveforce), then the scene constraints
        self.sim.commands([f"unfix {fid}" for fid in self._fixes])
        mode = self.loading.mode
        if phase == "relax":
            grip = ["fix gsum grip setforce NULL NULL NULL"]
        elif phase == "lift" or mode == "peel-fixed":
            grip = ["fix gsum grip setforce 0.0 0.0 0.0"]
        elif mode == "peel":
            grip = ["fix gsum grip setforce NULL NULL 0.0", "fix gave grip aveforce 0.0 0.0 NULL"]
        elif mode == "slide":
            grip = ["fix gsum grip setforce 0.0 NULL NULL", "fix gave grip aveforce NULL 0.0 0.0"]
        else:  # slide-lifted, after the lift: height held, lateral free
            grip = ["fix gsum grip setforce 0.0 NULL 0.0", "fix gave grip aveforce NULL 0.0 NULL"]
        cons = []
        if self.loading.lateral == "fixed":
            # the continuum's lateral constraint holds the centreline: hold the lateral motion of one line of
            # carbons at the centre (System.midline) and of the rigid grip, not of every atom -- freezing every
            # atom's lateral coordinate blocks the Poisson contraction and REBO's internal relaxation and
            # stiffens the ribbon from the uniaxial ~261 to ~348 N/m (zigzag; see atomistic.build)
            cons += ["fix clat midline setforce NULL 0.0 NULL", "fix clatg grip setforce NULL 0.0 NULL"]
        if self.loading.normal == "fixed":
            # every atom's height: a flat sheet under in-plane load has no normal contraction to block
            cons.append("fix cnorm ribbon setforce NULL NULL 0.0")
        self.sim.commands(grip + cons)
        self._fixes = [c.split()[1] for c in grip + cons]
        self.phase = phase

    # --- one minimisation --------------------------------------------------------------
    def _largest_free_force(self, f: np.ndarray) -> float:
        """Largest force (eV/A) on a free ribbon atom; f: (n_atoms, 3)."""
        free = self.sim.free_idx
        return float(np.linalg.norm(f[free], axis=1).max()) if len(free) else 0.0

    def _minimise(self, step: int) -> tuple[int, float, np.ndarray, float]:
        m = self.minimiser
        sim = self.sim
        n0 = int(sim.lmp.extract_global("ntimestep"))
        sim.command(f"minimize 0.0 {m.ftol_eV_per_A:.6g} {m.max_iterations} {m.max_evaluations}")
        energy, f = sim.evaluate()
        fmax = self._largest_free_force(f)
        if fmax > m.ftol_eV_per_A * m.accept_factor and m.fallback and m.fallback != m.style:
            sim.command(f"min_style {m.fallback}")
            sim.command(f"minimize 0.0 {m.ftol_eV_per_A:.6g} {m.max_iterations} {m.max_evaluations}")
            sim.command(f"min_style {m.style}")
            energy, f = sim.evaluate()
            fmax = self._largest_free_force(f)
        iters = int(sim.lmp.extract_global("ntimestep")) - n0
        return iters, energy, f, fmax

    def _grip_force_nN(self) -> tuple[float, float, float]:
        # fix setforce's vector: the grip's total potential force before the fix changed it
        f = [float(self.sim.lmp.extract_fix("gsum", 0, 1, i)) for i in range(3)]
        return tuple(-v * EV_PER_A_IN_NN for v in f)   # the grip applies minus that

    def _result(self, step: int, disp_nm: float, iters: int, energy: float, f: np.ndarray, fmax: float,
                wall: float) -> StepResult:
        sim = self.sim
        x = sim.positions_A()
        u = (x - self.ref_A) / NM
        m = self.minimiser
        converged = fmax <= m.ftol_eV_per_A * m.accept_factor
        res = StepResult(step=step, end_displacement_nm=disp_nm, force_nN=self._grip_force_nN(),
                         end_nm=tuple(u[sim.grip_idx].mean(axis=0)), tail_nm=tuple(u[sim.tail_idx].mean(axis=0)),
                         energy_eV=energy - self.energy_ref_eV, iterations=iters, fmax_free_eV_per_A=fmax,
                         net_force_free_eV_per_A=tuple(f[sim.free_idx].sum(axis=0)), converged=converged,
                         wall_s=wall, positions_A=x[sim.ribbon_idx])
        if self.prev is not None and step > 0:
            a = self.axis
            work = 0.5 * (res.force_nN[a] + self.prev.force_nN[a]) / EV_PER_A_IN_NN * NM \
                * (disp_nm - self.prev.end_displacement_nm)          # eV: nN -> eV/A -> eV/nm, times nm
            released = work - (res.energy_eV - self.prev.energy_eV)
            res.released_eV = float(max(released, 0.0))
            res.slip = bool(released > self.slip_threshold_eV)
        if not converged:
            raise LammpsRunError(
                f"step {step}: the minimiser did not converge (largest force on a free ribbon atom "
                f"{fmax * NM:.3g} eV/nm > ftol {m.ftol_eV_per_nm:g} eV/nm after {iters} iterations); "
                "raise [atomistic] max_iterations or ftol_eV_per_nm")
        self.prev = res
        return res

    def relax(self) -> StepResult:
        """Step 0: relax the flat AB start with the grip free; it is the reference of u and energy."""
        t = time.perf_counter()
        self._set_phase("relax")
        self.ref_A = self.sim.positions_A()
        iters, energy, f, fmax = self._minimise(0)
        self.ref_A = self.sim.positions_A()
        self.energy_ref_eV = energy
        if self.loading.mode == "slide-lifted":
            self._set_phase("lift")
            nl = self.loading.n_lift_steps
            for k in range(1, nl + 1):
                dz = (min(k * self.loading.step_nm, self.loading.lift_nm)
                      - min((k - 1) * self.loading.step_nm, self.loading.lift_nm))
                self.sim.command(f"displace_atoms grip move 0 0 {dz * NM:.10f} units box")
                it, energy, f, fmax = self._minimise(0)
                iters += it
        self._set_phase("load")
        it, energy, f, fmax = self._minimise(0)
        iters += it
        self.prev = None
        return self._result(0, 0.0, iters, energy, f, fmax, time.perf_counter() - t)

    def step(self, k: int) -> StepResult:
        t = time.perf_counter()
        self._set_phase("load")
        d_prev, d = self.loading.displacement_nm(k - 1), self.loading.displacement_nm(k)
        move = [0.0, 0.0, 0.0]
        move[self.axis] = (d - d_prev) * NM
        self.sim.command(f"displace_atoms grip move {move[0]:.10f} {move[1]:.10f} {move[2]:.10f} units box")
        iters, energy, f, fmax = self._minimise(k)
        return self._result(k, d, iters, energy, f, fmax, time.perf_counter() - t)

    # --- checkpoints ------------------------------------------------------------------------
    def state(self) -> dict:
        """Everything needed to continue after the last step (plain arrays and numbers)."""
        p = self.prev
        return {"positions_A": self.sim.positions_A()[self.sim.ribbon_idx], "ref_A": self.ref_A,
                "energy_ref_eV": self.energy_ref_eV,
                "prev_step": p.step, "prev_disp_nm": p.end_displacement_nm,
                "prev_force_nN": np.array(p.force_nN), "prev_energy_eV": p.energy_eV}

    def restore(self, state: dict) -> None:
        x = self.sim.positions_A()
        x[self.sim.ribbon_idx] = np.asarray(state["positions_A"])
        self.sim.set_positions_A(x)
        self.ref_A = np.asarray(state["ref_A"])
        self.energy_ref_eV = float(state["energy_ref_eV"])
        self.prev = StepResult(step=int(state["prev_step"]), end_displacement_nm=float(state["prev_disp_nm"]),
                               force_nN=tuple(np.asarray(state["prev_force_nN"], float)), end_nm=(0, 0, 0),
                               tail_nm=(0, 0, 0), energy_eV=float(state["prev_energy_eV"]), iterations=0,
                               fmax_free_eV_per_A=0.0, net_force_free_eV_per_A=(0, 0, 0), converged=True)
        self._set_phase("load")

    def describe(self) -> dict:
        m = self.minimiser
        return {"algorithm": f"LAMMPS minimize, min_style {m.style} (norm max, line search quadratic)"
                             + (f", {m.fallback} fallback" if m.fallback else ""),
                "etol": 0.0, "ftol_eV_per_nm": m.ftol_eV_per_nm, "max_iterations": m.max_iterations,
                "max_evaluations": m.max_evaluations, "accept_factor": m.accept_factor}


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
    lmp = new_lammps()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "bilayer.data"
            n = len(bottom) + len(top)
            rows = [f"{i + 1} 2 2 0.0 {x:.10f} {y:.10f} 0.0" for i, (x, y) in enumerate(bottom)]
            rows += [f"{len(bottom) + i + 1} 1 1 0.0 {x:.10f} {y:.10f} 3.4" for i, (x, y) in enumerate(top)]
            path.write_text(f"bilayer\n\n{n} atoms\n2 atom types\n\n0 {Lx:.10f} xlo xhi\n0 {Ly:.10f} ylo yhi\n"
                            f"-10 20 zlo zhi\n\nMasses\n\n1 12.011\n2 12.011\n\nAtoms # full\n\n" + "\n".join(rows) + "\n")
            for c in ["units metal", "boundary p p f", "atom_style full", "atom_modify map array", "newton on",
                      f"read_data {path}", f"pair_style hybrid/overlay kolmogorov/crespi/full {cutoff_nm * NM:.6f} {int(bool(taper))}",
                      f"pair_coeff * * kolmogorov/crespi/full {kc} C C", "group top molecule 1", "thermo_style custom step pe"]:
                lmp.command(c)
            state = {"z": 3.4}

            def energy(z):
                lmp.command(f"displace_atoms top move 0 0 {z - state['z']:.12f} units box")
                state["z"] = z
                lmp.command("run 0 post no")
                return lmp.get_thermo("pe") / len(top)

            res = minimize_scalar(energy, bounds=(3.0, 3.9), method="bounded", options={"xatol": 1e-6})
            return float(res.x) / NM
    finally:
        lmp.close()
