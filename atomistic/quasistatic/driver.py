"""Quasi-static, displacement-controlled peeling and sliding with LAMMPS (units metal): the run's driver.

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

import time
from contextlib import contextmanager
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from gnrvdw.files import atomic_write_text
from gnrvdw.units import ANGSTROM_PER_NM, EV_PER_ANGSTROM_IN_NN

from ..errors import AtomisticSetupError, LammpsRunError
from ..newton import Dofs, NewtonMinimiser, NewtonOptions
from .checkpoint import restore_run, run_state
from .deck import input_deck
from .options import PREDICTORS, AdaptiveSteps, Loading, Minimiser, StepResult
from .phases import phase_dofs, phase_fixes
from .saddle import SaddleExit
from .simulation import RibbonSimulation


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
        #: the last accepted displacement is loading.displacement_nm(grid_index)
        self.grid_index = 0
        self.m_try = 1                             # adaptive: the next trial step in grid steps
        self._good_at_m = 0                        # adaptive: accepted steps in a row at m_try
        self.n_accepted = 0
        self.sim.command(f"min_style {minimiser.lammps_style}")
        self._newtons: dict[str, NewtonMinimiser] = {}     # min_style "newton": one per phase (its coordinates)
        # (not for a periodic box: its gathered coordinates are wrapped, LAMMPS CG runs there)
        self._use_newton = minimiser.style == "newton" and sim.system.periodic_nm is None
        self._newton_fallbacks = 0                 # minimisations LAMMPS CG finished after the Newton one failed
        self._log_first_step = False               # start_files: LAMMPS logs until the first load step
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
        """Switch the LAMMPS fixes to those of phase (see :mod:`atomistic.quasistatic.phases`)."""
        if phase == self.phase:
            return
        self.sim.commands([f"unfix {fid}" for fid in self._fixes])
        fixes = phase_fixes(self.loading, phase)
        self.sim.commands(fixes)
        self._fixes = [c.split()[1] for c in fixes]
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
        """The generalised coordinates of a phase (:func:`atomistic.quasistatic.phases.phase_dofs`)."""
        return phase_dofs(self.loading, self.sim, phase)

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
        return abs(float(f[self.sim.free_idx, self.axis].sum())) * EV_PER_ANGSTROM_IN_NN

    def _grip_force_nN(self) -> tuple[float, float, float]:
        # fix setforce's vector: the grip's total potential force before the fix changed it
        f = [float(self.sim.lmp.extract_fix("gsum", 0, 1, i)) for i in range(3)]
        return tuple(-v * EV_PER_ANGSTROM_IN_NN for v in f)   # the grip applies minus that

    def _measure(self, step: int, disp_nm: float, iters: int, energy: float, f: np.ndarray, fmax: float,
                 wall: float) -> tuple[StepResult, np.ndarray]:
        """The StepResult of the current (minimised) state and its (n_atoms, 3) positions; no side effects."""
        sim = self.sim
        x = sim.positions_A()
        u = (x - self.ref_A) / ANGSTROM_PER_NM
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
            work = 0.5 * (res.force_nN[a] + self.prev.force_nN[a]) / EV_PER_ANGSTROM_IN_NN * ANGSTROM_PER_NM \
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
                f"{res.fmax_free_eV_per_A * ANGSTROM_PER_NM:.3g} eV/nm > ftol {m.ftol_eV_per_nm:g} eV/nm after "
                f"{res.iterations} iterations); raise [atomistic] max_iterations or ftol_eV_per_nm")
        entry = (res.end_displacement_nm, x, np.asarray(res.force_nN, float))
        self._hist = [entry] if (self.prev is None or res.step == 0 or res.slip) else (self._hist + [entry])[-3:]
        if res.slip and self.newton is not None:
            self.newton.mark_stale()              # another branch: the stiffness of the last one is no guide
        self._at_accepted = True
        self._calls_mark = self.sim.force_calls
        self.prev = res
        self.n_accepted = res.step
        if self._log_first_step and res.step >= 1:
            self.sim.stop_log()
            self._log_first_step = False
        return res

    def start_files(self, folder: str | Path) -> None:
        """Before relax(), on every rank: folder/in.lammps, the start and the first load step as plain LAMMPS input
        (:mod:`atomistic.quasistatic.deck`; none with a substrate field), and LAMMPS's log in folder/log.lammps
        from the relaxation until the first load step is accepted -- the part the deck repeats (the whole run's
        log would hold every force call of the Newton minimiser)."""
        folder = Path(folder)
        if self.sim.writer and self.sim.setup_commands is not None:
            atomic_write_text(folder / "in.lammps", input_deck(self))
        self.sim.start_log(folder / "log.lammps")
        self._log_first_step = True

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
                self.sim.command(f"displace_atoms grip move 0 0 {dz * ANGSTROM_PER_NM:.10f} units box")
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
            x[g, self.axis] = x0[g, self.axis] + dd * ANGSTROM_PER_NM          # the grip's controlled component: exact
        if newton:
            if not predict:                                     # the plain start: only the grip moved
                x = x0.copy()
                x[self.sim.grip_idx, self.axis] += dd * ANGSTROM_PER_NM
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
            move[self.axis] = dd * ANGSTROM_PER_NM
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

    # --- checkpoints (atomistic.quasistatic.checkpoint) ---------------------------------------
    def state(self) -> dict:
        """Everything needed to continue after the last step (plain arrays and numbers)."""
        return run_state(self)

    def restore(self, state: dict) -> None:
        """Continue from a :meth:`state`, exactly as the uninterrupted run would."""
        restore_run(self, state)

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
