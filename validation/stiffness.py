"""The initial stiffness of a load-displacement curve with its uncertainty: one reading for every engine.

The initial stiffness is the tangent of the controlled force at the start of the curve, f'(d0) (nN/nm = N/m),
read from the curve alone, so that the continuum's curve and the MD's are measured by the same code:

* candidates: least-squares polynomials f(d0 + x) ~ c0 + c1 x + ... + cp x^p of degree p = 1 ... MAX_DEGREE
  through the first n points (n = p + 2 ... N: the points before the first peak within ``window``, by default
  half, of its displacement, at most MAX_POINTS), each giving a slope c1.  The intercept c0 is free: a
  slide-lifted curve starts loaded.  Degree 2 and up matter for a peel, whose normal traction (Eq 8) is far from
  linear over the first picometres of opening: a line through the first 10 % of the rise under-reads it ~20 %;
* the curve's noise sigma (nN), from every point up to the first peak: the rms projection of five consecutive
  forces on the one direction every cubic on their abscissae is orthogonal to (white noise of deviation sigma
  gives sigma; a smooth curve only its fourth-derivative-sized remainder); a fit's standard error is
  se = sigma * sqrt((A^T A)^-1)_11;
* a fit's truncation error: the largest change of its slope when its degree is raised by one or two on the same
  points, b = max |c1(p, n) - c1(q, n)|, q = p + 1, p + 2 (two: an odd curve such as a sine has no even terms,
  and degree p + 1 alone can agree with p where both miss the same odd term);
* the reading is the candidate with the least error e = sqrt(b^2 + se^2): the window and degree where the
  truncation (growing with the window, falling with the degree) and the noise (falling with the window, growing
  with the degree) balance;
* its uncertainty (1 sigma, absolute) adds in quadrature to e the rms deviation from the reading of the admissible
  candidates, those whose own error is within ADMISSIBLE_FACTOR of the least: a reading that hinges on one lucky
  window does not get that window's small error.  On synthetic curves with white noise the truth lies within it
  in 65-76 % of the draws, within three times it in 96-99.5 % (tests/test_initial_stiffness.py);
* where the curve records its energy E (eV), the energy's curvature E''(d0) is a second reading of the same
  stiffness (F = dE/dd along the controlled path: the grip's other components are fixed or force-free), read the
  same way with degrees 2 ... MAX_DEGREE + 1.  The two are combined by their inverse variances, the uncertainty
  scaled up by sqrt(chi^2) where they disagree by more than their uncertainties (chi^2 > 1).  The energy matters
  most for the MD, whose minimiser leaves an error of first order in its forces on the grip (~2e-4 nN at the
  start of a 2.2 nm slide) but of second order in its energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from gnrvdw.units import N_per_m_from_eV_per_nm2

#: highest degree of a candidate fit (its truncation error is read with degrees up to MAX_DEGREE + UP)
MAX_DEGREE = 4
UP = 2
#: the candidates' points lie before the first peak, within this fraction of its displacement
WINDOW_OF_PEAK = 0.5
#: at most this many points (a finely sampled curve needs no more for a tangent)
MAX_POINTS = 64
#: candidates whose error is within this factor of the least are admissible (their spread enters the uncertainty);
#: 3 makes the stated uncertainty cover the truth in 65-76 % of noisy synthetic curves (2: 60-65 %)
ADMISSIBLE_FACTOR = 3.0


@dataclass(frozen=True)
class Reading:
    """One derivative read at the start of a curve: its value, 1-sigma uncertainty and the fit chosen."""

    value: float
    uncertainty: float
    degree: int = 0
    points: int = 0
    window_nm: float = 0.0
    noise: float = 0.0
    standard_error: float = float("nan")
    truncation: float = float("nan")
    spread: float = float("nan")
    admissible: int = 0


@dataclass(frozen=True)
class StiffnessReading:
    """The initial stiffness (N/m) and its 1-sigma uncertainty, from the force and (where given) the energy."""

    value: float
    uncertainty: float
    force: Reading
    energy: Reading | None = None
    chi2: float | None = None


def noise_level(x: np.ndarray, y: np.ndarray) -> float:
    """Standard deviation (units of y) of the curve's noise, from local cubics through five consecutive points."""
    if len(x) < 5:
        return 0.0
    r = []
    for i in range(len(x) - 4):
        xs = x[i:i + 5] - x[i + 2]
        v = np.vander(xs / (float(np.ptp(xs)) or 1.0), 4, increasing=True)
        w = np.linalg.svd(v.T)[2][-1]   # unit null vector of V^T: orthogonal to 1, x, x^2, x^3 on these points
        r.append(float(w @ y[i:i + 5]))
    return float(math.sqrt(np.mean(np.square(r))))


def _candidates(x: np.ndarray, y: np.ndarray, sigma: float, order: int):
    """(value, error, se, b, degree, n) of every candidate reading of the derivative of ``order`` at x = 0.

    One QR of the scaled Vandermonde matrix per window serves every degree: the fit of degree p uses its first
    p + 1 columns, whose QR is the leading block."""
    out = []
    scale_fact = math.factorial(order)
    for n in range(order + 2, len(x) + 1):
        h = float(x[n - 1]) or 1.0
        top = min(MAX_DEGREE + order - 1 + UP, n - 1)
        q, r = np.linalg.qr(np.vander(x[:n] / h, top + 1, increasing=True))
        rinv = np.linalg.solve(r, np.eye(top + 1))
        qy = q.T @ y[:n]
        scale = scale_fact / h**order
        val = [float(rinv[order, :p + 1] @ qy[:p + 1]) * scale for p in range(top + 1)]
        gain = [float(np.linalg.norm(rinv[order, :p + 1])) * scale for p in range(top + 1)]
        for p in range(order, min(MAX_DEGREE + order - 1, top - 1) + 1):
            b = max(abs(val[p] - val[u]) for u in range(p + 1, min(p + UP, top) + 1))
            se = gain[p] * sigma
            out.append((val[p], math.hypot(b, se), se, b, p, n))
    return out


def derivative_at_start(d: np.ndarray, y: np.ndarray, i_peak: int, order: int = 1,
                        window: float = WINDOW_OF_PEAK) -> Reading:
    """The derivative of ``order`` (1: slope, 2: curvature) of y(d) at d[0], from the points before the first
    peak (index i_peak) within ``window`` of its displacement (at least the first four points)."""
    x_all = d - d[0]
    # a repeated displacement (a step recorded twice) would make the fits singular: each point must advance
    advancing = x_all > np.maximum.accumulate(np.concatenate([[-np.inf], x_all[:-1]]))
    before_peak = np.arange(len(d)) <= i_peak
    sel = np.flatnonzero(advancing & before_peak & (x_all <= window * x_all[i_peak]))[:MAX_POINTS]
    if len(sel) < 4:
        sel = np.flatnonzero(advancing)[:4]
    x, ys = x_all[sel], y[sel]
    # the noise from every point up to the first peak: more groups than the window alone (a few give a noisy
    # sigma, whose low draws would understate the uncertainty)
    rise = np.flatnonzero(advancing & before_peak)[:MAX_POINTS]
    rise = rise if len(rise) > len(sel) else sel
    sigma = noise_level(x_all[rise], y[rise])
    cands = _candidates(x, ys, sigma, order)
    if not cands:  # too few points for a fit and its check: the secant, of unknown error
        ok = order == 1 and len(x) >= 2 and x[-1] > x[0]
        return Reading(float((ys[-1] - ys[0]) / (x[-1] - x[0])) if ok else float("nan"), float("nan"),
                       1, len(x), float(x[-1]) if len(x) else 0.0, sigma)
    best = min(cands, key=lambda c: c[1])
    adm = [c for c in cands if c[1] <= ADMISSIBLE_FACTOR * best[1]]
    spread = float(math.sqrt(np.mean([(c[0] - best[0]) ** 2 for c in adm])))
    return Reading(best[0], math.hypot(best[1], spread), best[4], best[5], float(x[best[5] - 1]), sigma,
                   best[2], best[3], spread, len(adm))


def _combined(a: Reading, b: Reading) -> tuple[float, float, float]:
    """(value, uncertainty, chi^2) of two readings of one quantity, weighted by their inverse variances; the
    uncertainty scaled by sqrt(chi^2) where they disagree beyond their uncertainties (the Birge ratio)."""
    v = np.array([a.value, b.value])
    # an exact reading (a polynomial curve, no noise) has zero error: a floor at round-off keeps the weights finite
    w = np.maximum([a.uncertainty, b.uncertainty], 1e-12 * np.abs(v).max()) ** -2.0
    mean = float(w @ v / w.sum())
    chi2 = float(w @ (v - mean) ** 2)
    return mean, float(w.sum() ** -0.5 * math.sqrt(max(1.0, chi2))), chi2


def read_initial_stiffness(d, f, i_peak: int, energy_eV=None, window: float = WINDOW_OF_PEAK) -> StiffnessReading:
    """The initial stiffness (N/m) of the curve (d nm, f nN; its first peak at index i_peak) with its 1-sigma
    uncertainty; ``energy_eV`` (the energy along the same points), where given, is read as a second reading."""
    d, f = np.asarray(d, float), np.asarray(f, float)
    force = derivative_at_start(d, f, i_peak, 1, window)
    energy = None
    if energy_eV is not None and len(energy_eV) == len(d):
        e = np.asarray(energy_eV, float)
        if np.all(np.isfinite(e)):
            r = derivative_at_start(d, e, i_peak, 2, window)
            energy = replace(r, value=float(N_per_m_from_eV_per_nm2(r.value)),
                             uncertainty=float(N_per_m_from_eV_per_nm2(r.uncertainty)))
    if energy is not None and all(math.isfinite(x.value) and math.isfinite(x.uncertainty) for x in (force, energy)):
        value, unc, chi2 = _combined(force, energy)
        return StiffnessReading(value, unc, force, energy, chi2)
    return StiffnessReading(force.value, force.uncertainty, force, energy)
