"""Quasi-static displacement control of a model (:class:`PathModel`: the rod's or the plate's): init/step over an
immutable path state.

Each load step minimises the energy from the last state with a globalised
Newton method on the banded Hessian:

* Cholesky (``scipy.linalg.cholesky_banded``) succeeds -> Newton step; a failed
  Cholesky means the Hessian is indefinite -> the lowest eigenpair (shifted
  inverse iteration on banded Cholesky factors, :func:`lowest_eigenpair`; it
  agrees with ``eig_banded(select='i')``, which builds an n x n matrix and is
  too slow for every iterate of a long ribbon) gives the shift for a
  Levenberg-Marquardt step ``(H + sigma I) p = -g`` with ``sigma > -lambda_min``;
  backtracking (Armijo) line search on the energy, with a cap on the largest
  nodal move.
* Convergence: max |g| < gtol, or (Hessian positive definite, max |g| < gtol_loose
  and the Newton decrement -g.p/2 < etol): a strain soliton gliding through a
  long ribbon sees an almost flat landscape (forces ~1e-5 eV/nm, energy
  differences ~1e-9 eV, and discretisation ripples); without the decrement test
  Newton creeps along it for hundreds of iterations.  Such a soliton then stops
  where the remaining driving energy is below etol; it leaves through the tail
  when further loading pushes it (the paper's dynamic runs let it glide out at
  once; the force at the grip is the same either way).  The tolerances are the
  options' for the paper's corrugation and shrink with it on a slide
  (:func:`_corrugation_scale`), so that the grip force stays dE/d(delta) as
  eps1 -> 0; on a flat landscape (eps1 = 0) the neutral rigid translations are
  stable (:func:`_neutral_factor`).
* Never stop on a saddle: a point with a small gradient whose Hessian is not
  positive definite is left along the eigenvector of the negative eigenvalue and
  minimisation continues, so every accepted step is a *stable* equilibrium
  (unless the iteration limit is hit, which raises ``SolverError``).
* **Side of the symmetric saddle** (documented choice).  When the gradient has
  no component along the negative-curvature eigenvector d (the unconstrained
  armchair slide, whose straight path is a symmetric saddle), the sign of d is
  chosen so that the pulled end's lateral displacement increases (d_lateral(end) > 0);
  if that component vanishes, the sum of the lateral components, then the
  pulled end's axial, then the first non-zero component decide.  Like Fig. 10b,
  all jumps of such a run then go the same way, and the run is deterministic.
  Otherwise the sign is the descent one (g . d < 0).
* **Slips and adaptive steps.**  A trial step that needs many iterations, meets a
  saddle, or releases energy ``W - dE`` (grip work by the trapezoid rule minus
  the change of stored energy) beyond a tolerance is retried with half the step
  until the step is ``dt_min``; that last step is the slip: the branch ended,
  the solver descends to the next stable equilibrium and records the energy
  released.  After a good step the trial step doubles again (never beyond the
  requested one).  With ``hold_step_after_retry`` (the plate's) a step that had
  to be retried smaller, or a slip, is followed by a trial of the accepted size:
  in a cascade of slips each step otherwise walks the halvings again, and on a
  sheet each aborted trial costs factorisations.

A path maps the load parameter t (nm) to the grip's values on the prescribed
end components, see :class:`LoadPath`.

The linear algebra above is the rod's banded one (:class:`continuum.banded.BandedAlgebra`), every iterate
factorised (:class:`continuum.banded.FactorEveryIterate`); a model that carries its own ``algebra`` (and
``side_sign``) runs through the same code -- the plate of :mod:`continuum.plate`, with sparse matrices, whose ``iterates`` reuse one factorisation
over many iterates and test stability only where a point is accepted (a randomised certificate, the exact
inertia where it is unsure).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .banded import BandedAlgebra, FactorEveryIterate
from .errors import ParameterError, SolverError
from .parameters import InterfaceParams


@dataclass(frozen=True)
class LoadPath:
    """End values (axial, lateral, normal) as a function of the path parameter t (nm).

    kind "axial" / "normal": that component = t.  "lift-then-axial": normal = min(t, lift_nm),
    axial = max(t - lift_nm, 0) (slide-lifted: lift with the end in-plane fixed, then slide).
    ``t_end`` is where the path ends; ``t0`` where the recorded part starts.
    """

    kind: str
    t_end: float
    lift_nm: float = 0.0

    def __post_init__(self):
        if self.kind not in ("axial", "normal", "lift-then-axial"):
            raise ValueError(f"LoadPath.kind = {self.kind!r}")

    def end(self, t: float) -> np.ndarray:
        if self.kind == "axial":
            return np.array([t, 0.0, 0.0])
        if self.kind == "normal":
            return np.array([0.0, 0.0, t])
        return np.array([max(t - self.lift_nm, 0.0), 0.0, min(t, self.lift_nm)])

    def controlled(self, t: float) -> float:
        """The recorded end displacement along the controlled direction."""
        return max(t - self.lift_nm, 0.0) if self.kind == "lift-then-axial" else t


@dataclass(frozen=True)
class SolverOptions:
    """How :func:`minimize` and the path following (:func:`init_path`, :func:`step`, :func:`solve_path`) run.

    Load steps (lengths in nm of the path parameter t, see :class:`LoadPath`):

    * ``step_nm`` (nm, > 0): the requested load increment; the accepted states land on its grid, refined
      sub-steps in between, never a coarser one.
    * ``min_step_fraction`` (of step_nm, in (0, 1]): the smallest sub-step; a trial that is still suspicious at
      this size is accepted as a slip.
    * ``first_step_fraction`` (of step_nm, in (0, 1]): the first trial step of a path (then doubling): the start
      is where the curve is most nonlinear against its slope.
    * ``predictor`` (bool): start a trial from the secant extrapolation of the last two states (never for a
      final, slip-size attempt or after a slip).
    * ``hold_step_after_retry`` (bool): see the field's comment.

    Equilibrium (per Newton minimisation; gradients in eV/nm of the reduced unknowns, energies in eV):

    * ``gtol`` (eV/nm, > 0): max |dE/dq| of an equilibrium, with a positive definite Hessian.
    * ``etol_eV`` (eV, > 0) and ``gtol_loose`` (eV/nm, > 0): the loose stop, Newton decrement -g.p/2 < etol_eV
      while max |g| < gtol_loose (a soliton gliding on an almost flat landscape).  On a slide all three shrink
      with the corrugation (:func:`_corrugation_scale`).
    * ``max_move_nm`` (nm, > 0): the cap on the largest nodal move of one Newton iteration.
    * ``trial_iterations`` (int >= 1): a trial step that needs more Newton iterations is retried smaller (a
      possible slip).
    * ``max_iterations`` (int >= 1): the Newton iterations allowed for an accepted step (slips may need many);
      more raise SolverError.
    * ``negative_curvature`` (bool): see the field's comment.

    Slips (the energy a step releases, ``W - dE``: grip work by the trapezoid rule minus the change of stored
    energy):

    * ``release_tol_eV`` (eV, >= 0) + ``release_rel`` (>= 0, relative to |W| of the step): a trial that releases
      more is retried smaller; at the smallest step it is a slip.

    Every value is checked when the options are made (one-line ParameterError naming the option).
    """

    step_nm: float = 0.0025          # requested load increment (never coarsened)
    min_step_fraction: float = 1.0 / 8.0
    first_step_fraction: float = 1.0 / 16.0
    gtol: float = 1e-6               # max |dE/dq| at equilibrium, eV/nm
    etol_eV: float = 1e-6            # Newton-decrement tolerance (see minimize)
    gtol_loose: float = 1e-3         # ... applied only below this gradient, eV/nm
    max_move_nm: float = 0.1         # cap on the largest nodal move per Newton iteration
    trial_iterations: int = 6        # a trial step needing more is treated as a possible slip
    max_iterations: int = 4000       # per accepted step (slips may need many)
    release_tol_eV: float = 2e-5
    release_rel: float = 2e-3        # relative to |W| of the step
    predictor: bool = True
    #: after a step that had to be retried smaller, or a slip, the next step first tries the size that was
    #: accepted (then doubling again after each step that succeeded at once); False: twice that size, and the
    #: requested step after a slip (the rod's, where a trial is cheap).  A trial that aborts costs
    #: ``trial_iterations`` Newton iterations: around a cascade of slips every step otherwise re-walks the halvings
    hold_step_after_retry: bool = False
    #: False gives a plain globalised Newton that never follows negative curvature and may stop on saddles
    #: (the symmetric saddle of the unconstrained armchair slide); for comparison in tests only
    negative_curvature: bool = True

    def __post_init__(self):
        if not (_is_number(self.step_nm) and self.step_nm > 0 and math.isfinite(self.step_nm)):
            raise ParameterError(f"step_nm = {self.step_nm!r}: must be > 0")
        for k in ("min_step_fraction", "first_step_fraction"):
            v = getattr(self, k)
            if not (_is_number(v) and 0.0 < v <= 1.0):
                raise ParameterError(f"{k} = {v!r}: must be a number in (0, 1] (a fraction of step_nm)")
        for k in ("gtol", "etol_eV", "gtol_loose", "max_move_nm"):
            v = getattr(self, k)
            if not (_is_number(v) and v > 0 and math.isfinite(v)):
                raise ParameterError(f"{k} = {v!r}: must be a finite number > 0")
        for k in ("release_tol_eV", "release_rel"):
            v = getattr(self, k)
            if not (_is_number(v) and v >= 0 and math.isfinite(v)):
                raise ParameterError(f"{k} = {v!r}: must be a finite number >= 0")
        for k in ("trial_iterations", "max_iterations"):
            v = getattr(self, k)
            if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 1):
                raise ParameterError(f"{k} = {v!r}: must be an integer >= 1")
        for k in ("predictor", "hold_step_after_retry", "negative_curvature"):
            v = getattr(self, k)
            if not isinstance(v, bool):
                raise ParameterError(f"{k} = {v!r}: must be True or False")


def _is_number(value) -> bool:
    """A real number (int, float, numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


class PathModel(Protocol):
    """What the solver needs of a model: the rod's :class:`continuum.ribbon.model.RibbonModel` or the plate's
    :class:`continuum.plate.model.PlateModel`.

    ``evaluate(q, end)`` -> (energy eV, gradient, Hessian in the algebra's storage, reaction (3,) eV/nm);
    ``energy(q, end)``; ``n_dofs``; ``pres_comp`` (the prescribed end components' indices); ``spec.interface``
    (the corrugation scale of the stopping tolerances).  Optional: ``algebra`` (default :class:`BandedAlgebra`)
    and ``side_sign(d)`` (default :func:`_side_sign`, which reads the rod's ``red``, ``n_nodes`` and ``has``).
    """

    n_dofs: int
    pres_comp: Any

    def energy(self, q: np.ndarray, end: np.ndarray) -> float: ...

    def evaluate(self, q: np.ndarray, end: np.ndarray) -> tuple: ...


@dataclass(frozen=True)
class MinResult:
    q: np.ndarray
    energy: float
    reaction: np.ndarray
    stable: bool
    iterations: int
    left_saddle: int       # how many times a saddle was left along negative curvature
    converged: bool
    aborted: bool = False


@dataclass(frozen=True)
class PathState:
    """One accepted equilibrium on the path.  Arrays are not mutated after creation."""

    step: int
    t: float
    q: np.ndarray
    energy: float
    reaction: np.ndarray        # (3,) grip force on the prescribed components (eV/nm), 0 elsewhere
    stable: bool
    iterations: int = 0
    slip: bool = False
    released_eV: float = 0.0
    work_eV: float = 0.0        # grip work over this step (trapezoid)
    dt_try: float = 0.0
    q_prev: np.ndarray | None = None
    dt_prev: float = 0.0
    left_saddle: int = 0


# ----------------------------------------------------------------------------- minimiser

def _side_sign(model: PathModel, d: np.ndarray) -> float:
    """Deterministic side for a symmetric saddle: the pulled end's lateral motion positive (see module doc)."""
    red = model.red.reshape(-1, 3)
    n = model.n_nodes
    cands = []
    if model.has["lateral"]:
        r_end = red[n - 1, 1]
        if r_end >= 0:
            cands.append(d[r_end])
        lat = red[:, 1][red[:, 1] >= 0]
        cands.append(d[lat].sum())
    r_ax = red[n - 1, 0]
    if r_ax >= 0:
        cands.append(d[r_ax])
    scale = np.abs(d).max()
    for c in cands:
        if abs(c) > 1e-6 * scale:
            return 1.0 if c > 0 else -1.0
    nz = np.flatnonzero(np.abs(d) > 1e-6 * scale)
    return 1.0 if d[nz[0]] > 0 else -1.0


def _alg(model):
    return getattr(model, "algebra", BandedAlgebra)


def _iterates(model, alg, factor):
    make = getattr(alg, "iterates", None)
    return make(model, factor) if make is not None else FactorEveryIterate(alg, factor)


def minimize(model: PathModel, q0: np.ndarray, end: np.ndarray, opts: SolverOptions,
             max_iterations: int | None = None, abort_on_saddle: bool = False) -> MinResult:
    """Minimise E(q; end) from q0 to a stable equilibrium (gradient < gtol, Hessian positive definite)."""
    maxit = opts.max_iterations if max_iterations is None else max_iterations
    q = np.array(q0, dtype=float)
    pres = model.pres_comp
    alg = _alg(model)
    side = getattr(model, "side_sign", None) or (lambda d: _side_sign(model, d))
    left = 0
    # the loose stop's tolerances scale with the corrugation (see _corrugation_scale): exactly the options'
    # values for the paper's interface
    c = _corrugation_scale(model)
    gtol, gtol_loose, etol = opts.gtol * max(c, 1e-3), opts.gtol_loose * c, opts.etol_eV * c * c
    factor = _neutral_factor(alg) if _flat_landscape(model) else alg.factor
    its = _iterates(model, alg, factor)
    E, g, Hb, reac = model.evaluate(q, end)
    for it in range(maxit + 1):
        gmax = np.abs(g).max() if g.size else 0.0
        its.set(Hb)
        if gmax < gtol:
            if its.stable():
                return MinResult(q, E, _grip(reac, pres), True, it, left, True)
            if not opts.negative_curvature:
                # the "plain Newton" of the issue (for comparison only): stop on the saddle
                return MinResult(q, E, _grip(reac, pres), False, it, left, True)
            # a saddle: leave it along the negative-curvature eigenvector
            if abort_on_saddle:
                return MinResult(q, E, _grip(reac, pres), False, it, left, True, aborted=True)
            lam, d = its.lowest()
            d = d * side(d)
            q, E, g, Hb, reac = _escape(model, q, E, end, d, lam, opts)
            left += 1
            continue
        if it == maxit:
            break
        p = its.newton(g) if its.probably_stable() else None
        # Newton decrement: the energy the local quadratic model can still release.  A gliding strain
        # soliton in a long ribbon sits on an almost flat landscape (forces ~1e-5 eV/nm, energy
        # differences ~1e-9 eV): such a point is an equilibrium to within etol and we stop there.
        if p is not None and -0.5 * float(g @ p) < etol and gmax < gtol_loose:
            if its.stable():
                return MinResult(q, E, _grip(reac, pres), True, it, left, True)
            p = None  # a cheaper-than-exact stability guess was wrong (the plate's; never the rod's)
        if p is None and not opts.negative_curvature:
            p = -alg.solve_indefinite(Hb, g)  # plain Newton: heads for the nearest critical point, saddle or not
        elif p is None:
            if abort_on_saddle:
                return MinResult(q, E, _grip(reac, pres), False, it, left, False, aborted=True)
            lam, d = its.lowest()
            sigma = -lam * 1.5 + 1e-8 + 1e-3 * abs(lam)
            p = its.shifted_newton(sigma, g)
            gd = float(g @ d)
            if abs(gd) <= 1e-6 * np.linalg.norm(g):
                # no gradient along the unstable mode: add it, on the documented side
                p = p + d * side(d) * (0.01 / max(np.abs(d).max(), 1e-300))
        pm = np.abs(p).max()
        if pm > opts.max_move_nm:
            p *= opts.max_move_nm / pm
        slope = float(g @ p)
        if slope >= 0:  # not a descent direction (numerical): fall back to steepest descent
            p = -g * (opts.max_move_nm / max(gmax, 1e-300))
            slope = float(g @ p)
        alpha = 1.0
        full = None
        for _ in range(40):
            qn = q + alpha * p
            if alpha == 1.0:
                full = model.evaluate(qn, end)  # the full step is usually accepted: evaluate everything at once
                En = full[0]
            else:
                full = None
                En = model.energy(qn, end)
            if np.isfinite(En) and En <= E + 1e-4 * alpha * slope:
                break
            alpha *= 0.5
        else:
            # no decrease possible along p: at round-off level; accept the point as converged if gradient is small
            if gmax < 1e3 * opts.gtol and its.stable():
                return MinResult(q, E, _grip(reac, pres), True, it, left, True)
            raise SolverError(f"line search failed (|g| = {gmax:.3g} eV/nm)")
        q = qn
        E, g, Hb, reac = full if full is not None else model.evaluate(q, end)
    # an aborted minimisation is never accepted (step retries it or fails): a guess is enough for its flag
    its.set(Hb)
    return MinResult(q, E, _grip(reac, pres), its.probably_stable(), maxit, left, False, aborted=True)


def _flat_landscape(model) -> bool:
    """True when the interface has no in-plane corrugation at all (eps1 = 0 and no other shell)."""
    ip = getattr(getattr(model, "spec", None), "interface", None)
    return ip is not None and ip.u1e_eV_per_nm2 == 0.0 and ip.epsilon1_s16_meV == 0.0 and not any(
        any(getattr(ip, k)) for k in ("shell_s4_meV", "shell_s10_meV", "shell_s16_meV"))


#: relative shift that factors a Hessian whose lowest eigenvalue is an exact zero (a neutral mode)
NEUTRAL_SHIFT = 1e-10


def _neutral_factor(alg):
    """The factorisation for a landscape without corrugation (eps1 = 0): neutral modes are stable.

    On a flat landscape the energy does not change under a rigid in-plane translation along any direction the
    grip leaves free (the lateral one of a slide, the axial one of a peel): the Hessian has an exact zero
    eigenvalue, Cholesky fails on it (or on its round-off), and the saddle logic would push along it forever.
    Such an equilibrium is neutrally stable; H + NEUTRAL_SHIFT max|H| I gives a Levenberg step whose
    component along the neutral mode is the round-off of the gradient there (the gradient is exactly
    orthogonal to it), and a real instability, a clearly negative eigenvalue, still fails to factor.
    """
    def factor(H):
        f = alg.factor(H)
        if f is None:
            f = alg.factor(alg.shifted(H, NEUTRAL_SHIFT * max(float(abs(H).max()), 1e-300)))
        return f
    return factor


#: the corrugation at which the loose stop's tolerances were validated: half the paper's U1e = (beta - 1) eps1 / A0
#: (the KC fits of fitting/fits, U1e 0.7-0.85 of the paper's, keep the options' values)
_U1E_REF_EV_PER_NM2 = 0.5 * InterfaceParams().u1e_eV_per_nm2


def _corrugation_scale(model) -> float:
    """The factor on the stopping tolerances: min(1, U1e / U1e_ref) for a slide, 1 where the grip lifts the end.

    It multiplies the loose stop's gradient tolerance (its square the decrement's, and max(it, 1e-3) the
    strict gtol).

    The loose stop (max |g| < gtol_loose, decrement < etol) leaves a grip-force error of about sqrt(2 k etol)
    (k the ribbon's axial stiffness Et b / L: 5e-3 eV/nm for L = 150 nm), whatever the corrugation; the force
    itself scales as U1e (a rigid flake, Sec. 5.2) to sqrt(U1e) (Eq 22).  Absolute tolerances tuned for the
    paper's corrugation then accept the predictor's guess unchanged when the corrugation almost vanishes
    (eps1 = 1e-6 meV: force off dE/ddelta by a third of its range).  Scaling gtol_loose with U1e and etol with
    U1e^2 keeps that error the same fraction of the force down to eps1 -> 0, where only the strict gtol is left
    (the flat landscape has no gliding soliton for Newton to creep after).  Where the grip holds the end's
    normal displacement (peel, peel-fixed, slide-lifted) the adhesion Gamma0 b sets the force scale, which does
    not vanish with the corrugation, and the energy's round-off (terms of Gamma0 b L) would not let Newton
    reach a tighter gradient: the options' values stay.
    """
    if 2 in getattr(model, "pres_comp", ()):
        return 1.0
    spec = getattr(model, "spec", None)
    ip = getattr(spec, "interface", None)
    if ip is None:
        return 1.0
    return min(1.0, max(ip.u1e_eV_per_nm2, 0.0) / _U1E_REF_EV_PER_NM2)


def _escape(model, q, E, end, d, lam, opts):
    """Step off a saddle along d (unit eigenvector, lambda < 0) until the energy drops."""
    step = 0.02 / max(np.abs(d).max(), 1e-300)
    for _ in range(30):
        qn = q + step * d
        En = model.energy(qn, end)
        if En < E:
            break
        step *= 0.5
    En, g, Hb, reac = model.evaluate(qn, end)
    return qn, En, g, Hb, reac


def _grip(reaction, pres):
    out = np.zeros(3)
    out[pres] = reaction[pres]
    return out


# ----------------------------------------------------------------------------- path following

def init_path(model: PathModel, path: LoadPath, opts: SolverOptions, t0: float = 0.0,
              q0: np.ndarray | None = None) -> PathState:
    """The equilibrium at t0 (the flat AB start q = 0 for t0 = 0), as step 0."""
    q = np.zeros(model.n_dofs) if q0 is None else np.asarray(q0, float)
    res = minimize(model, q, path.end(t0), opts)
    if not res.converged:
        raise SolverError("no equilibrium at the start of the path")
    # the first steps are refined (step/16, doubling): the start of a path is where the curve is most
    # nonlinear relative to its slope (the peel's traction stiffens ~8.5 uz/z0), and the recorded initial
    # stiffness is a secant of the first points
    return PathState(0, t0, res.q, res.energy, res.reaction, res.stable, res.iterations,
                     dt_try=opts.step_nm * opts.first_step_fraction, left_saddle=res.left_saddle)


def _next_grid(t: float, t0: float, dt: float, t_end: float) -> float:
    k = math.floor((t - t0) / dt + 1e-9) + 1
    return min(t0 + k * dt, t_end)


def step(model: PathModel, path: LoadPath, state: PathState, opts: SolverOptions,
         t_grid0: float = 0.0) -> PathState:
    """Advance to the next accepted equilibrium: a requested grid point or a refined sub-step before it."""
    if state.t >= path.t_end - 1e-12:
        raise SolverError("the path is finished")
    target = _next_grid(state.t, t_grid0, opts.step_nm, path.t_end)
    dt_min = opts.step_nm * opts.min_step_fraction
    dt = min(max(state.dt_try, dt_min), target - state.t)
    end0 = path.end(state.t)
    use_pred = opts.predictor and state.q_prev is not None and state.dt_prev > 0 and not state.slip
    retried = False
    while True:
        # decided before snapping to the grid point: a minimum-size attempt that snaps up to the target
        # (at most 1.5 dt_min) is still the last one; deciding after the snap retried it forever
        final = dt <= dt_min * (1 + 1e-9)
        t_new = state.t + dt
        if target - t_new < 0.5 * dt_min:
            t_new = target
            dt = t_new - state.t
        end1 = path.end(t_new)
        # the secant predictor speeds up smooth branches; it is never used for a final (slip) attempt,
        # because near a fold it can jump into another basin while the current branch still exists
        pred = use_pred and not final
        q0 = state.q + (state.q - state.q_prev) * (dt / state.dt_prev) if pred else state.q
        res = minimize(model, q0, end1, opts,
                       max_iterations=None if final else opts.trial_iterations,
                       abort_on_saddle=not final)
        work = 0.5 * float((state.reaction + res.reaction) @ (end1 - end0))
        released = state.energy + work - res.energy if res.converged else np.inf
        tol = opts.release_tol_eV + opts.release_rel * abs(work)
        suspicious = res.aborted or not res.converged or res.left_saddle > 0 or released > tol
        if suspicious and pred:
            use_pred = False  # retry the same step from the last equilibrium itself
            continue
        if suspicious and not final:
            dt = max(0.5 * dt, dt_min)
            retried = True
            continue
        if not res.converged or (not res.stable and opts.negative_curvature):
            raise SolverError(f"no stable equilibrium found at load {path.controlled(t_new):.5g} nm "
                              f"after {res.iterations} iterations")
        slip = bool(released > tol)
        if opts.hold_step_after_retry and (slip or retried):
            dt_next = dt
        else:
            dt_next = opts.step_nm if slip else min(2.0 * dt, opts.step_nm)
        return PathState(state.step + 1, t_new, res.q, res.energy, res.reaction, res.stable,
                         res.iterations, slip, float(released),
                         work, dt_next, state.q, dt, res.left_saddle)


def solve_path(model: PathModel, path: LoadPath, opts: SolverOptions, t0: float = 0.0,
               callback=None) -> list[PathState]:
    """Run the whole path from t0 to path.t_end; returns the accepted states (step 0 first)."""
    st = init_path(model, path, opts, t0)
    states = [st]
    if callback:
        callback(st)
    while st.t < path.t_end - 1e-12:
        st = step(model, path, st, opts, t_grid0=t0)
        states.append(st)
        if callback:
            callback(st)
    return states
