"""Metrics of a load-displacement curve that mean the same for every engine.

All functions take plain arrays (nm, nN) so that the continuum solver and the
LAMMPS runs are measured by one piece of code.  Definitions (docs/result.md):

* ``peak_force_nN``: the largest force along the controlled direction;
* ``initial_stiffness_N_per_m``: the tangent of the controlled force at the start
  of the curve (zero load, or the lifted start of a slide-lifted curve), read by
  ``validation.stiffness``: local polynomial fits of degree 1-4 through the first
  points (before the first peak, within half its displacement), the one whose
  truncation error (the change with a higher degree) and noise (the fit's
  standard error from the curve's own noise) balance; where the curve records
  ``energy_eV``, its curvature E'' (F = dE/dd) read the same way is combined
  with it by inverse variance;
* ``initial_stiffness_uncertainty_N_per_m``: that reading's 1-sigma uncertainty
  (absolute, N/m): the chosen fit's error, the spread of the fits nearly as good
  (within 3x its error) and, with the energy, the two readings' disagreement;
* ``steady_force_nN``: plateau of a peel - the median of the longest stretch
  after the peak (spanning at least 20 % of the post-peak travel) whose fitted
  line stays within +-3 % of its mean and whose rms scatter about that line is
  at most 3 %; None when there is none;
* ``period_nm``: the smallest distance between primary force peaks (prominent,
  at least 80 % as high as the highest) by which the curve repeats itself;
  None with fewer than two periods covered or a force range below 1e-4 nN (round-off, eps1 = 0);
* ``max_strain`` / ``soliton_fwhm_nm``: from the axial-strain profile at the
  first slip (the last equilibrium before it when the engine gives it);
* ``critical_angle_deg``: angle of the detached part from the substrate at the
  first slip (peel-fixed, slide-lifted), measured as the direction of the grip
  force at the last equilibrium before the slip, atan(F_normal / |F_axial|):
  by Eq (42) the resultant is parallel to the detached ribbon, and unlike the
  shape it does not depend on how curved the short detached part still is;
* ``detached_line_angle_deg``: the geometric alternative, a line fitted to the
  middle (30-80 % of the height) of the detached part at the first slip.
"""

from __future__ import annotations

import math

import numpy as np

from gnrvdw.continuum.loading import mode as loading_mode

from .stiffness import WINDOW_OF_PEAK, Reading, StiffnessReading, read_initial_stiffness


def prominent_peaks(x: np.ndarray, min_prominence: float) -> np.ndarray:
    """Indices of the local maxima of x (a flat top: its middle; never an end point) whose prominence -- height
    above the higher of the lowest points between it and the nearest higher sample on either side (or the end)
    -- is at least min_prominence.  The semantics of ``scipy.signal.find_peaks(x, prominence=...)`` (tested
    against it), without importing scipy.signal: that import costs ~0.8 s, more than a whole Fig 4 run."""
    x = np.asarray(x, float)
    n = len(x)
    peaks = []
    i = 1
    while i < n - 1:
        if x[i - 1] < x[i]:
            ahead = i + 1
            while ahead < n - 1 and x[ahead] == x[i]:
                ahead += 1
            if x[ahead] < x[i]:
                peaks.append((i + ahead - 1) // 2)
                i = ahead
        i += 1
    out = []
    for p in peaks:
        higher_left = np.flatnonzero(x[:p] > x[p])
        higher_right = np.flatnonzero(x[p + 1:] > x[p])
        lo = higher_left[-1] + 1 if len(higher_left) else 0
        hi = p + 1 + higher_right[0] if len(higher_right) else n
        base = max(x[lo:p + 1].min(), x[p:hi].min())
        if x[p] - base >= min_prominence:
            out.append(p)
    return np.asarray(out, dtype=int)


def first_peak_index(d: np.ndarray, f: np.ndarray) -> int:
    """Index of the first prominent local maximum of f (the global maximum if none)."""
    if len(f) < 3:
        return int(np.argmax(f))
    span = float(np.ptp(f)) or 1.0
    peaks = prominent_peaks(np.concatenate([f, [-np.inf]]), 0.05 * span)
    return int(peaks[0]) if len(peaks) else int(np.argmax(f))


def initial_stiffness_reading(d: np.ndarray, f: np.ndarray, energy_eV=None,
                              window: float = WINDOW_OF_PEAK) -> StiffnessReading:
    """The tangent (nN/nm = N/m) of the force at the start of the curve with its 1-sigma uncertainty
    (``validation.stiffness``); ``energy_eV`` along the same points, where given, is a second reading;
    ``window``: the fraction of the first peak's displacement the fits may use."""
    d, f = np.asarray(d, float), np.asarray(f, float)
    if len(d) < 2:
        return StiffnessReading(float("nan"), float("nan"), Reading(float("nan"), float("nan")))
    return read_initial_stiffness(d, f, first_peak_index(d, f), energy_eV, window)


def initial_stiffness(d: np.ndarray, f: np.ndarray, energy_eV=None) -> float:
    """Slope (nN/nm = N/m) of the force at the start of the curve: the value of :func:`initial_stiffness_reading`."""
    return initial_stiffness_reading(d, f, energy_eV).value


def steady_force(d: np.ndarray, f: np.ndarray, tol: float = 0.03, min_fraction: float = 0.2,
                 min_points: int = 5) -> float | None:
    """Plateau after the peak (nN), or None (see module docstring).

    A stretch is a plateau when the straight line fitted to its force stays within +-tol of the stretch's mean
    (no trend) and the force's rms deviation from that line is <= tol (fluctuation).  Asking every point to stay
    within +-tol instead finds no plateau in an atomistic peel, whose force oscillates by ~+-5 % as the peeling
    front crosses the lattice's rows (L = 7 nm zigzag ribbon, CC.KC-full: 0.234-0.258 nN beyond 3.5 nm of lift,
    a flat mean); the smooth continuum curve meets both forms alike.  Of the stretches that span >= min_fraction
    of the post-peak travel, the longest is taken and its median returned.
    """
    d, f = np.asarray(d, float), np.asarray(f, float)
    i0 = first_peak_index(d, f)
    x, y = d[i0:], f[i0:]
    if len(x) < min_points or x[-1] - x[0] <= 0:
        return None
    travel = x[-1] - x[0]
    x = x - x[0]
    # least-squares line of the windows [i, j] from prefix sums: for each start i, all ends at once (memory O(n),
    # time O(n^2) at worst), starts taken in order until none can be longer than the best found
    c = [np.concatenate([[0.0], np.cumsum(v)]) for v in (np.ones_like(x), x, y, x * x, x * y, y * y)]
    best = None
    for i in range(len(x) - min_points + 1):
        if best is not None and x[-1] - x[i] <= best[0]:
            break
        j = np.arange(i + min_points - 1, len(x))
        n, sx, sy, sxx, sxy, syy = (s[j + 1] - s[i] for s in c)
        mean = sy / n
        vxx = sxx - sx * sx / n
        vxy = sxy - sx * sy / n
        vyy = syy - sy * sy / n
        slope = np.where(vxx > 0, vxy / np.where(vxx > 0, vxx, 1.0), 0.0)
        rms = np.sqrt(np.maximum(vyy - slope * vxy, 0.0) / n)
        length = x[j] - x[i]
        ok = ((mean > 0) & (np.abs(slope) * length <= 2 * tol * mean) & (rms <= tol * mean)
              & (length >= min_fraction * travel))
        if ok.any():
            m = np.flatnonzero(ok)[np.argmax(length[ok])]
            if best is None or length[m] > best[0]:
                best = (length[m], i, j[m])
    if best is None:
        return None
    window = y[best[1]:best[2] + 1]
    if np.median(window) <= 0.02 * np.max(f):
        return None  # a long run of ~0 after complete peel-off is not a plateau
    return float(np.median(window))


#: a force curve whose whole range is below this (nN) is round-off, not a curve with a period: the superlubric
#: slide (eps1 = 0) leaves ~1e-6 nN of solver noise, whose "peaks" are one load step apart; the engines
#: resolve the grip force to ~1e-3 nN at best (LAMMPS net_ftol_nN 0.002, the rod's loose stop ~1.6e-3)
FORCE_NOISE_NN = 1e-4


def period(d: np.ndarray, f: np.ndarray, tol: float = 0.15) -> float | None:
    """Period (nm) of the controlled force in the controlled displacement, or None.

    Candidates are the distances from the first primary peak to the later ones
    (prominent peaks at least 80 % as high as the highest); the period is the
    smallest candidate T for which the curve repeats, f(d + T) ~ f(d) within
    ``tol`` of its range (RMS over the overlap).  The translation test matters:
    the two-branch armchair curve of Eq (41) has equal peaks every 0.75 a that
    are mirror images of each other, and its period is 1.5 a.  None when fewer
    than two periods are covered.
    """
    d, f = np.asarray(d, float), np.asarray(f, float)
    if len(f) < 5:
        return None
    span = float(np.ptp(f))
    if span <= FORCE_NOISE_NN:
        return None
    peaks = prominent_peaks(np.concatenate([f, [-np.inf]]), 0.2 * span)
    peaks = peaks[peaks < len(f)]
    primary = peaks[f[peaks] >= 0.8 * f[peaks].max()] if len(peaks) else peaks
    if len(primary) < 2:
        return None
    d0 = d[primary[0]]
    for T in d[primary[1:]] - d0:
        if (d[-1] - d[0]) < 2.0 * T * 0.95:
            return None
        x = d[(d >= d0) & (d + T <= d[-1])]
        if len(x) < 3:
            return None
        rms = float(np.sqrt(np.mean((np.interp(x + T, d, f) - np.interp(x, d, f)) ** 2)))
        if rms <= tol * span:
            return float(T)
    return None


def fwhm(s: np.ndarray, strain: np.ndarray) -> float | None:
    """Full width at half maximum (nm) of a strain profile about its maximum; None if a side never halves."""
    s, e = np.asarray(s, float), np.asarray(strain, float)
    i = int(np.argmax(e))
    half = 0.5 * e[i]
    if half <= 0:
        return None
    left = np.flatnonzero(e[:i] < half)
    right = np.flatnonzero(e[i:] < half)
    if not len(left) or not len(right):
        return None
    j, k = left[-1], i + right[0]
    x_left = np.interp(half, [e[j], e[j + 1]], [s[j], s[j + 1]])
    x_right = np.interp(half, [e[k], e[k - 1]], [s[k], s[k - 1]])
    return float(x_right - x_left)


def detached_angle_deg(s: np.ndarray, u: np.ndarray) -> float | None:
    """Angle (deg) from the substrate of the detached part: a line through its middle (w in 30-80 % of the max).

    s: (m,) reference positions; u: (m, 3) displacements (axial, lateral, normal).
    """
    s, u = np.asarray(s, float), np.asarray(u, float)
    x = s + u[:, 0]
    w = u[:, 2]
    w_max = float(np.max(w))
    if w_max <= 0.05:
        return None
    sel = (w >= 0.3 * w_max) & (w <= 0.8 * w_max)
    if sel.sum() < 2:
        return None
    slope = np.polyfit(x[sel], w[sel], 1)[0]
    return float(abs(math.degrees(math.atan(slope))))


def force_angle_deg(f_axial: float, f_normal: float) -> float | None:
    """Angle (deg) of the grip force from the substrate plane: parallel to the detached part by Eq (42)."""
    if not (math.isfinite(f_axial) and math.isfinite(f_normal)) or (f_axial == 0 and f_normal == 0):
        return None
    return float(math.degrees(math.atan2(abs(f_normal), abs(f_axial))))


def curve_metrics(curve: dict, controlled: str, mode: str, slip_fields=None) -> dict:
    """All metrics of result.json from the curve dict and the fields at the first slip (or None)."""
    m = loading_mode(mode)
    d = np.asarray(curve["end_displacement_nm"], float)
    forces = {k: np.asarray(v, float) for k, v in curve["force_nN"].items()}
    f = forces[controlled]
    energy = curve.get("energy_eV")
    stiff = initial_stiffness_reading(d, f, energy if energy is not None and len(energy) == len(d) else None)
    out = {
        "peak_force_nN": float(np.max(f)) if len(f) else None,
        "peak_nN": {k: (float(v[np.argmax(np.abs(v))]) if len(v) else None) for k, v in forces.items()},
        "initial_stiffness_N_per_m": stiff.value,
        "initial_stiffness_uncertainty_N_per_m": stiff.uncertainty,
        "steady_force_nN": steady_force(d, f) if m.steady_force else None,
        "period_nm": period(d, f),
        "max_strain": None, "soliton_fwhm_nm": None, "critical_angle_deg": None, "detached_line_angle_deg": None,
    }
    if slip_fields is not None:
        s, u, eps = slip_fields.s_nm, slip_fields.u_nm, slip_fields.axial_strain
        out["max_strain"] = float(np.max(eps))
        out["soliton_fwhm_nm"] = fwhm(s, eps)
        if m.critical_angle:
            out["detached_line_angle_deg"] = detached_angle_deg(s, u)
    slips = np.flatnonzero(np.asarray(curve.get("slip", []), bool))
    if m.critical_angle and len(slips) and slips[0] >= 1:
        i = slips[0] - 1  # the last equilibrium before the first jump
        out["critical_angle_deg"] = force_angle_deg(forces["axial"][i], forces["normal"][i])
    for k, v in list(out.items()):
        if isinstance(v, float) and not math.isfinite(v):
            out[k] = None
    return out


def _centre_line_direction(xy, inten, peak, guess):
    """Unit direction of a band's centre line (see :func:`soliton_2d`); ``guess`` where too few slices hold it."""
    steep = abs(guess[1]) >= abs(guess[0])
    across, along = (xy[:, 1], xy[:, 0]) if steep else (xy[:, 0], xy[:, 1])
    lo, hi = float(across.min()), float(across.max())
    keys = np.round(across, 6)
    levels = np.unique(keys)
    if levels.size > 200:  # scattered points: slices of equal width instead of the grid's own rows
        levels = np.linspace(lo, hi, 201)
        keys = levels[np.clip(np.searchsorted(levels, across), 0, 200)]
    pts = []
    for v in levels:
        if not (lo + 0.2 * (hi - lo) <= v <= hi - 0.2 * (hi - lo)):
            continue
        row = (keys == v) & (inten >= 0.5 * peak)
        if row.sum() >= 1:
            pts.append((v, float(np.average(along[row], weights=inten[row]))))
    if len(pts) < 3:
        return guess
    slope = np.polyfit(*np.array(pts).T, 1)[0]  # d(along) / d(across)
    t = np.array([slope, 1.0]) if steep else np.array([1.0, slope])
    return t / np.linalg.norm(t)


def soliton_2d(xy: np.ndarray, strain: np.ndarray, node_xy: np.ndarray, node_u: np.ndarray) -> dict:
    """Orientation, type, width and peak strain of a strain soliton in a sheet (plate runs, Fig. 14).

    xy: (c, 2) cell centres (x along the pulling direction); strain: (c, 3) small strains (e_xx, e_yy, g_xy);
    node_xy / node_u: (n, 2) / (n, >= 2) node positions and in-plane displacements (axial, lateral).

    * intensity: the largest principal strain magnitude of each cell;
    * ``soliton_angle_deg``: the band's direction from the pulling (x) direction, in (-90, 90]: the slope of its
      centre line, a straight line fitted through the intensity-weighted centroid of the cells above half the
      peak in each slice across the ribbon (slices along x for a band steeper than 45 deg, else along y),
      leaving out the outer 20 % at either end, where the free edges turn the band (the paper: "primarily
      tensile near the free edges").  The second moment of those cells, used for a first guess, is biased
      toward the slice direction where the ribbon's edges cut the band (a straight band at 66 deg across a
      30 nm wide strip: 62.4 deg by the moment, 66.0 by the centre line);
    * ``soliton_fwhm_nm``: FWHM of the intensity profile across the band (cells binned by their distance
      from the band's centre line along its normal);
    * ``soliton_type``: from the relative displacement across the band (mean displacement of the nodes
      1-2 FWHM beyond either side): "tensile" when it is within 25 deg of the band normal, "shear" within 25 deg
      of the band direction, "mixed" otherwise (the zigzag band of Fig. 14a: displacement at ~30 deg, band at
      60 deg from x); ``soliton_jump_angle_deg`` is that displacement's angle from x.
    """
    xy, e = np.asarray(xy, float), np.asarray(strain, float)
    exx, eyy, exy = e[:, 0], e[:, 1], 0.5 * e[:, 2]
    mean, rad = 0.5 * (exx + eyy), np.sqrt((0.5 * (exx - eyy)) ** 2 + exy**2)
    inten = np.maximum(np.abs(mean + rad), np.abs(mean - rad))
    peak = float(inten.max())
    out = {"soliton_angle_deg": None, "soliton_type": None, "soliton_fwhm_nm": None,
           "soliton_max_strain": peak, "soliton_jump_angle_deg": None}
    sel = inten >= 0.5 * peak
    if peak <= 0 or sel.sum() < 3:
        return out
    w = inten[sel]
    c = np.average(xy[sel], axis=0, weights=w)
    d = xy[sel] - c
    M = (w[:, None, None] * d[:, :, None] * d[:, None, :]).sum(axis=0) / w.sum()
    vals, vecs = np.linalg.eigh(M)
    t = _centre_line_direction(xy, inten, peak, vecs[:, 1])  # band direction
    ang = math.degrees(math.atan2(t[1], t[0]))
    ang = (ang + 90.0) % 180.0 - 90.0
    if ang <= -90.0 + 1e-9:
        ang += 180.0
    out["soliton_angle_deg"] = float(ang)
    nrm = np.array([-t[1], t[0]])
    # profile across the band, near its centre (within the band's own length along t)
    half_len = 2.0 * math.sqrt(max(vals[1], 0.0))
    along = (xy - c) @ t
    across = (xy - c) @ nrm
    near = np.abs(along) <= max(half_len, 1e-9)
    edges = np.unique(np.round(across[near], 6))
    if edges.size >= 5:
        span = float(np.ptp(across[near]))
        nb = max(5, int(min(200, near.sum() ** 0.5 * 2)))
        bins = np.linspace(across[near].min(), across[near].max() + 1e-9, nb + 1)
        k = np.digitize(across[near], bins) - 1
        prof = np.array([inten[near][k == i].mean() if np.any(k == i) else 0.0 for i in range(nb)])
        mid = 0.5 * (bins[1:] + bins[:-1])
        out["soliton_fwhm_nm"] = fwhm(mid, prof) if span > 0 else None
    fw = out["soliton_fwhm_nm"] or 1.0
    nxy, nu = np.asarray(node_xy, float), np.asarray(node_u, float)[:, :2]
    na = (nxy - c) @ t
    nn = (nxy - c) @ nrm
    band = np.abs(na) <= max(half_len, fw)
    side_p = band & (nn > 1.0 * fw) & (nn < 2.0 * fw)
    side_m = band & (nn < -1.0 * fw) & (nn > -2.0 * fw)
    if side_p.any() and side_m.any():
        jump = nu[side_p].mean(axis=0) - nu[side_m].mean(axis=0)
        if np.linalg.norm(jump) > 0:
            ja = math.degrees(math.atan2(jump[1], jump[0]))
            out["soliton_jump_angle_deg"] = float((ja + 90.0) % 180.0 - 90.0)  # a direction: folded to [-90, 90)
            cosn = abs(float(jump @ nrm)) / float(np.linalg.norm(jump))
            a_n = math.degrees(math.acos(min(1.0, cosn)))  # angle between the jump and the band normal
            out["soliton_type"] = "tensile" if a_n <= 25.0 else ("shear" if a_n >= 65.0 else "mixed")
    return out
