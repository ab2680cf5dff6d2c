"""Elastic constants of the MD ribbon potential: Et, nu (in-plane) and D (bending), from LAMMPS.

The continuum ribbon of the paper uses Et = 345 N/m, nu = 0.16, D = 1.5 eV
(Sec. 5.1, Akinwande et al. 2017), but the MD reference runs REBO (or AIREBO,
Tersoff), whose constants differ; a continuum-vs-MD cross-check must use the
constants of the potential actually simulated.  This module measures them with
two independent LAMMPS routes for the in-plane pair and two tube chiralities
for D, each with its fitting range, residual and uncertainty.

Routes (data from :mod:`atomistic.elastic_runs`):

* **energy** -- E(eps_a, eps_t) per undeformed area on a grid of fixed box
  strains (atoms relaxed), fitted by a polynomial; with
  E = 1/2 C11 eps_a^2 + C12 eps_a eps_t + 1/2 C22 eps_t^2 + ..., minimising over
  the transverse strain gives nu = C12 / C22 and Et = C11 - C12^2 / C22.  No
  stress enters.
* **stress** -- uniaxial stretching with the transverse box relaxed to zero
  stress (fix box/relax); Et is the slope of the virial 2D stress
  (-P_aa * L_z) at zero strain, nu = -d eps_t / d eps_a.
* **bending** -- relaxed (n, n) and (n, 0) tubes: the excess energy per atom
  over the flat sheet is dE = D A / (2 R^2) + O(R^-4) (A the area per atom of
  the flat sheet), so D(R) = 2 dE R^2 / A is fitted as D + b / R^2 + c / R^4 and
  extrapolated to R -> infinity.

Why the in-plane models carry |.|^3 terms: Brenner's angular function G(cos
theta) in REBO/AIREBO is a piecewise quintic with a knot at cos theta = -1/2,
i.e. exactly at graphene's 120 degree bond angle (the gC1 block of CH.rebo:
knots -1, -2/3, -1/2, -1/3, 1), continuous only up to the second derivative:
at the knot G = 0.0528, dG = 0.170, d2G = 0.370 on both sides, but the third
derivative is 2.35 below and 26.7 above.  The bond angles of a sheet leave 120 degrees only under a
deviatoric strain, proportional to eps_a - eps_t when there is no shear, so
E(eps) = analytic + k |eps_a - eps_t|^3 + ...: it is C2 but not C3 at zero
strain.  A plain polynomial across eps = 0 then biases Et by ~1 % per 0.1 %
of strain window (seen in development: 244.2 -> 251.1 N/m for windows of
0.05 % -> 0.4 %); with the |.|^3 terms the estimates are window-independent
to ~0.01 %.  The tangent modulus at zero strain is what is reported; the
secant moduli at +-0.4 % are written beside it to show the asymmetry.

Uncertainty of every estimate: max over the fitting windows of |value(window)
- value(primary window)| plus twice the least-squares standard error of the
primary window.  The combined value of a quantity is the mean of its
estimates (routes x directions, or tube kinds); its uncertainty is the largest
single uncertainty plus the largest deviation of an estimate from the mean.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from tqdm import tqdm

from gnrvdw.atomistic import elastic_runs as er
from gnrvdw.continuum.parameters import MaterialParams, write_parameter_file
from gnrvdw.files import atomic_savefig, atomic_write_text
from gnrvdw.units import N_per_m_from_eV_per_nm2

from .errors import FitConvergenceError, FitError

PAPER = {"Et_N_per_m": 345.0, "poisson": 0.16, "bending_eV": 1.5,
         "source": "Xue et al. JMPS 2022, Sec. 5.1 (after Akinwande et al. 2017)"}
#: Published values for the potentials, beside which ours are written.
LITERATURE = {
    "rebo": {"Et_N_per_m": 243.0, "poisson": 0.397, "bending_eV": 1.4,
             "source": "REBO-II: Lu & Huang, Int. J. Appl. Mech. 1 (2009) 443 (Et, nu); "
                       "Lu, Arroyo & Huang, J. Phys. D 42 (2009) 102002 (D with the dihedral term)"},
}

#: Grid strains of the energy route (both axes) and path strains of the stress route.
GRID_STRAINS = (-4e-3, -2e-3, -1e-3, -5e-4, -2.5e-4, 0.0, 2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3)
PATH_STRAINS = (-4e-3, -3e-3, -2e-3, -1.5e-3, -1e-3, -7.5e-4, -5e-4, -2.5e-4, 0.0,
                2.5e-4, 5e-4, 7.5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3, 4e-3)
#: Fitting windows (max |strain|) and the primary one.
STRAIN_WINDOWS = (1e-3, 2e-3, 4e-3)
PRIMARY_STRAIN_WINDOW = 2e-3
#: Tube families: n of (n, n) and (n, 0); radii ~0.34-2.0 nm, 20-208 atoms per period.
TUBE_INDICES = {"armchair": (5, 6, 7, 8, 10, 12, 14, 16, 20, 25, 30),
                "zigzag": (8, 10, 12, 14, 17, 20, 24, 28, 35, 43, 52)}
#: Bending windows: tubes with R >= R_min (nm), and the primary one.
TUBE_RMIN_NM = (0.4, 0.55, 0.7)
PRIMARY_TUBE_RMIN_NM = 0.55


# --------------------------------------------------------------------------------------
# result objects


@dataclass(frozen=True)
class WindowFit:
    """One least-squares fit of one quantity in one window.

    window       : max |strain| (in-plane) or R_min in nm (bending)
    residual_rms : rms residual of the fitted data, in ``residual_unit``
    """

    window: float
    n_points: int
    value: float
    stderr: float
    residual_rms: float
    residual_max: float
    residual_unit: str


@dataclass(frozen=True)
class Estimate:
    """One measured constant: value +- uncertainty, how, and over what range."""

    quantity: str
    value: float
    uncertainty: float
    unit: str
    method: str
    model: str
    primary_window: float
    windows: tuple[WindowFit, ...]

    def __post_init__(self):
        if not (math.isfinite(self.value) and math.isfinite(self.uncertainty)):
            raise FitConvergenceError(f"{self.quantity} ({self.method}): fit gave a non-finite value")

    def to_json(self) -> dict:
        d = asdict(self)
        d["windows"] = [asdict(w) for w in self.windows]
        return d


def _estimate(quantity, unit, method, model, fits: list[WindowFit], primary: float) -> Estimate:
    prim = min(fits, key=lambda f: abs(f.window - primary))
    spread = max(abs(f.value - prim.value) for f in fits)
    return Estimate(quantity, prim.value, spread + 2.0 * prim.stderr, unit, method, model,
                    prim.window, tuple(fits))


def combine(estimates: list[Estimate]) -> tuple[float, float]:
    """Mean of several estimates; uncertainty = largest single one + largest deviation from the mean."""
    values = np.array([e.value for e in estimates])
    mean = float(values.mean())
    return mean, float(max(e.uncertainty for e in estimates) + np.abs(values - mean).max())


# --------------------------------------------------------------------------------------
# least squares


def _lstsq(X: np.ndarray, y: np.ndarray, what: str):
    """Column-scaled linear least squares -> (coef (p,), cov (p, p), residuals (n,)).

    X : (n, p) design matrix; y : (n,) data.  Raises FitConvergenceError when the
    problem is under-determined, rank deficient or gives non-finite numbers.
    """
    n, p = X.shape
    if n <= p:
        raise FitConvergenceError(f"{what}: {n} points for {p} parameters; widen the window or add points")
    scale = np.abs(X).max(axis=0)
    scale[scale == 0] = 1.0
    Xs = X / scale
    coef, _, rank, sv = np.linalg.lstsq(Xs, y, rcond=None)
    if rank < p or not np.all(np.isfinite(coef)):
        raise FitConvergenceError(f"{what}: the least-squares problem is rank deficient (rank {rank} of {p})")
    resid = y - Xs @ coef
    s2 = float(resid @ resid) / (n - p)
    cov_s = s2 * np.linalg.pinv(Xs.T @ Xs)
    return coef / scale, cov_s / np.outer(scale, scale), resid


def _in_window(x: np.ndarray, w: float) -> np.ndarray:
    return np.abs(x) <= w * (1.0 + 1e-9)


# --------------------------------------------------------------------------------------
# energy route


def _grid_design(a: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Polynomial of E(eps_a, eps_t): 1, linear, quadratic, cubic, quartic, and the
    spline-knot terms |s|^3, s^3|s| with s = eps_a - eps_t (module docstring).  (n, 17)"""
    s = a - t
    return np.column_stack([
        np.ones_like(a), a, t,
        a * a, a * t, t * t,
        a**3, a * a * t, a * t * t, t**3, np.abs(s) ** 3,
        a**4, a**3 * t, a * a * t * t, a * t**3, t**4, s**3 * np.abs(s),
    ])


def fit_energy_grid(grid: er.StrainEnergyGrid, windows=STRAIN_WINDOWS,
                    primary: float = PRIMARY_STRAIN_WINDOW) -> tuple[Estimate, Estimate, dict]:
    """Et and nu from E(eps_a, eps_t) (energy route) -> (Et estimate, nu estimate, details).

    grid.energy_eV_per_nm2 : (n, m) energy above the flat sheet per undeformed area.
    """
    A, T = np.meshgrid(grid.strain_axial, grid.strain_transverse, indexing="ij")
    E = N_per_m_from_eV_per_nm2(grid.energy_eV_per_nm2)  # N/m (= J/m^2)
    et_fits, nu_fits, cij = [], [], {}
    for w in windows:
        m = _in_window(A, w) & _in_window(T, w)
        what = f"energy route ({grid.direction}, window {w:g})"
        coef, cov, resid = _lstsq(_grid_design(A[m], T[m]), E[m], what)
        c11, c12, c22 = 2.0 * coef[3], coef[4], 2.0 * coef[5]
        if c22 <= 0 or c11 * c22 <= c12**2:
            raise FitConvergenceError(f"{what}: fitted stiffness not positive definite "
                                      f"(C11={c11:.4g}, C12={c12:.4g}, C22={c22:.4g} N/m)")
        et, nu = c11 - c12**2 / c22, c12 / c22
        # d(Et, nu)/d(coef[3], coef[4], coef[5]) for the standard errors
        j_et = np.array([2.0, -2.0 * c12 / c22, 2.0 * c12**2 / c22**2])
        j_nu = np.array([0.0, 1.0 / c22, -2.0 * c12 / c22**2])
        sub = cov[3:6, 3:6]
        rms, rmax = float(np.sqrt(np.mean(resid**2))), float(np.abs(resid).max())
        et_fits.append(WindowFit(w, int(m.sum()), float(et), float(np.sqrt(j_et @ sub @ j_et)), rms, rmax, "N/m"))
        nu_fits.append(WindowFit(w, int(m.sum()), float(nu), float(np.sqrt(j_nu @ sub @ j_nu)), rms, rmax, "N/m"))
        cij[f"{w:g}"] = {"C11_N_per_m": float(c11), "C12_N_per_m": float(c12), "C22_N_per_m": float(c22)}
    model = ("E(eps_a, eps_t) per undeformed area: full quartic polynomial + |s|^3 + s^3|s|, s = eps_a - eps_t; "
             "Et = C11 - C12^2/C22, nu = C12/C22")
    method = f"energy route: fixed-box strain grid, atoms relaxed, transverse strain minimised analytically ({grid.direction})"
    return (_estimate("Et_N_per_m", "N/m", method, model, et_fits, primary),
            _estimate("poisson", "1", method, model, nu_fits, primary),
            {"Cij_by_window": cij})


# --------------------------------------------------------------------------------------
# stress route


def _path_design(e: np.ndarray) -> np.ndarray:
    """1, eps, eps^2, eps|eps| (the knot), eps^3.  (n, 5)"""
    return np.column_stack([np.ones_like(e), e, e * e, e * np.abs(e), e**3])


def fit_uniaxial(curve: er.UniaxialCurve, windows=STRAIN_WINDOWS,
                 primary: float = PRIMARY_STRAIN_WINDOW) -> tuple[Estimate, Estimate, dict]:
    """Et (slope of the virial stress) and nu (transverse strain ratio) from a uniaxial run."""
    x = curve.strain_axial
    et_fits, nu_fits = [], []
    for w in windows:
        m = _in_window(x, w)
        what = f"stress route ({curve.direction}, window {w:g})"
        X = _path_design(x[m])
        c, cov, r = _lstsq(X, curve.stress_axial_N_per_m[m], what)
        et_fits.append(WindowFit(w, int(m.sum()), float(c[1]), float(np.sqrt(cov[1, 1])),
                                 float(np.sqrt(np.mean(r**2))), float(np.abs(r).max()), "N/m"))
        c, cov, r = _lstsq(X, curve.strain_transverse[m], what + " transverse strain")
        nu_fits.append(WindowFit(w, int(m.sum()), float(-c[1]), float(np.sqrt(cov[1, 1])),
                                 float(np.sqrt(np.mean(r**2))), float(np.abs(r).max()), "strain"))
    ends = [i for i in (int(np.argmin(x)), int(np.argmax(x))) if x[i] != 0]
    secant = {f"{x[i]:+g}": float(curve.stress_axial_N_per_m[i] / x[i]) for i in ends}
    method = f"stress route: uniaxial stretch, transverse box relaxed (fix box/relax), 2D stress = -P*Lz ({curve.direction})"
    return (_estimate("Et_N_per_m", "N/m", method,
                      "sigma(eps) = s0 + Et eps + q eps^2 + k eps|eps| + c eps^3", et_fits, primary),
            _estimate("poisson", "1", method,
                      "eps_t(eps) = t0 - nu eps + q eps^2 + k eps|eps| + c eps^3", nu_fits, primary),
            {"secant_modulus_N_per_m": secant,
             "max_transverse_stress_N_per_m": float(np.abs(curve.stress_transverse_N_per_m).max())})


# --------------------------------------------------------------------------------------
# bending


def fit_bending(series: er.TubeSeries, rmins=TUBE_RMIN_NM, primary: float = PRIMARY_TUBE_RMIN_NM) -> Estimate:
    """D from tube energies: D(R) = 2 dE R^2 / A = D + b/R^2 + c/R^4, tubes with R >= R_min."""
    area = series.sheet.area_per_atom_nm2
    r = series.radius_nm
    y = 2.0 * series.excess_energy_eV * r**2 / area
    x = 1.0 / r**2
    fits = []
    for rmin in rmins:
        m = r >= rmin * (1.0 - 1e-9)
        what = f"bending ({series.kind} tubes, R >= {rmin:g} nm)"
        X = np.column_stack([np.ones(m.sum()), x[m], x[m] ** 2])
        c, cov, res = _lstsq(X, y[m], what)
        fits.append(WindowFit(float(rmin), int(m.sum()), float(c[0]), float(np.sqrt(cov[0, 0])),
                              float(np.sqrt(np.mean(res**2))), float(np.abs(res).max()), "eV"))
    return _estimate("bending_eV", "eV",
                     f"relaxed ({'n,n' if series.kind == 'armchair' else 'n,0'}) {series.kind} nanotubes, "
                     "axial period relaxed; excess energy per atom over the flat sheet",
                     "2 dE R^2 / A = D + b/R^2 + c/R^4 (R = mean atomic radius, A = flat-sheet area per atom)",
                     fits, primary)


# --------------------------------------------------------------------------------------
# entry point


def _check_out_dir(out_dir) -> Path:
    if out_dir is None:
        raise FitError("out_dir: required (a directory for material.toml, fit.json and the plots)")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise FitError(f"out_dir = {str(out)!r}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FitError(f"out_dir = {str(out)!r}: cannot be created ({exc.strerror})") from None
    return out


def measure(intralayer: str = "rebo", progress: bool = False) -> dict:
    """Run every LAMMPS measurement for one potential (raw data, no fits).

    Returns {"sheet": FlatSheet, "grid": {direction: StrainEnergyGrid},
    "uniaxial": {direction: UniaxialCurve}, "tubes": {kind: TubeSeries}}.
    """
    try:
        pot = er.intralayer(intralayer)
    except er.ElasticRunError as exc:
        raise FitError(str(exc)) from None
    steps = 1 + 2 * len(er.DIRECTIONS) + len(er.TUBE_KINDS)
    data = {"grid": {}, "uniaxial": {}, "tubes": {}}
    try:
        with tqdm(total=steps, desc=f"fit elastic ({pot.name})", disable=not progress, leave=False) as bar:
            sheet = er.relax_flat_sheet(pot.name)
            data["sheet"] = sheet
            bar.update()
            for d in er.DIRECTIONS:
                data["grid"][d] = er.strain_energy_grid(pot.name, d, GRID_STRAINS, GRID_STRAINS, sheet=sheet)
                bar.update()
                data["uniaxial"][d] = er.uniaxial_stretch(pot.name, d, PATH_STRAINS, sheet=sheet)
                bar.update()
            for k in er.TUBE_KINDS:
                data["tubes"][k] = er.nanotube_series(pot.name, k, TUBE_INDICES[k], sheet=sheet)
                bar.update()
    except er.ElasticRunError as exc:
        raise FitError(str(exc)) from None
    except er.ElasticRunFailure as exc:
        raise FitConvergenceError(str(exc)) from None
    except Exception as exc:  # LAMMPS raises plain Exceptions on run errors
        if type(exc) is Exception:
            raise FitConvergenceError(f"{pot.name}: LAMMPS failed: {str(exc).splitlines()[0]}") from None
        raise
    return data


def fit_measurements(data: dict) -> dict:
    """All fits on the output of :func:`measure` -> the fit.json dictionary (plus Estimate objects)."""
    sheet = data["sheet"]
    est = {"energy": {}, "stress": {}, "bending": {}}
    details = {"energy": {}, "stress": {}}
    for d in er.DIRECTIONS:
        e_et, e_nu, e_det = fit_energy_grid(data["grid"][d])
        s_et, s_nu, s_det = fit_uniaxial(data["uniaxial"][d])
        est["energy"][d] = {"Et_N_per_m": e_et, "poisson": e_nu}
        est["stress"][d] = {"Et_N_per_m": s_et, "poisson": s_nu}
        details["energy"][d], details["stress"][d] = e_det, s_det
    for k in er.TUBE_KINDS:
        est["bending"][k] = fit_bending(data["tubes"][k])

    def all_of(q):
        return [est[route][d][q] for route in ("energy", "stress") for d in er.DIRECTIONS]

    et, u_et = combine(all_of("Et_N_per_m"))
    nu, u_nu = combine(all_of("poisson"))
    dd, u_d = combine(list(est["bending"].values()))
    # the two in-plane routes, each combined over the two directions
    routes = {}
    for route in ("energy", "stress"):
        routes[route] = {q: dict(zip(("value", "uncertainty"),
                                     combine([est[route][d][q] for d in er.DIRECTIONS])))
                         for q in ("Et_N_per_m", "poisson")}
    agree = {q: abs(routes["energy"][q]["value"] - routes["stress"][q]["value"])
             <= routes["energy"][q]["uncertainty"] + routes["stress"][q]["uncertainty"]
             for q in ("Et_N_per_m", "poisson")}
    kinds = {k: {"value": e.value, "uncertainty": e.uncertainty} for k, e in est["bending"].items()}
    agree["bending_eV"] = (abs(kinds["armchair"]["value"] - kinds["zigzag"]["value"])
                           <= kinds["armchair"]["uncertainty"] + kinds["zigzag"]["uncertainty"])
    pot = er.intralayer(sheet.intralayer)
    result = {
        "intralayer": pot.name,
        "potential": pot.description,
        "Et_N_per_m": et, "Et_uncertainty_N_per_m": u_et,
        "poisson": nu, "poisson_uncertainty": u_nu,
        "bending_eV": dd, "bending_uncertainty_eV": u_d,
        "method": {
            "Et_N_per_m": "mean of the energy and stress routes, zigzag and armchair stretching",
            "poisson": "mean of the energy and stress routes, zigzag and armchair stretching",
            "bending_eV": "mean of armchair and zigzag nanotube series, extrapolated to R -> infinity",
            "uncertainty": ("per estimate: max |value(window) - value(primary)| + 2 x standard error; "
                            "combined: largest single uncertainty + largest deviation from the mean"),
            "strain_measure": "engineering box strain; Et is the tangent modulus at zero strain",
        },
        "routes": routes,
        "bending_by_kind": kinds,
        "independent_estimates_agree": agree,
        "estimates": {
            route: {d: {q: e.to_json() for q, e in est[route][d].items()} for d in er.DIRECTIONS}
            for route in ("energy", "stress")
        },
        "bending_estimates": {k: e.to_json() for k, e in est["bending"].items()},
        "details": details,
        "flat_sheet": {"bond_nm": sheet.bond_nm, "energy_per_atom_eV": sheet.energy_per_atom_eV,
                       "area_per_atom_nm2": sheet.area_per_atom_nm2, "n_atoms": sheet.n_atoms,
                       "residual_stress_N_per_m": list(sheet.residual_stress_N_per_m)},
        "ranges": {"grid_strains": list(GRID_STRAINS), "path_strains": list(PATH_STRAINS),
                   "strain_windows": list(STRAIN_WINDOWS), "primary_strain_window": PRIMARY_STRAIN_WINDOW,
                   "tube_indices": {k: list(v) for k, v in TUBE_INDICES.items()},
                   "tube_radius_nm": {k: [float(r) for r in s.radius_nm] for k, s in data["tubes"].items()},
                   "tube_rmin_nm": list(TUBE_RMIN_NM), "primary_tube_rmin_nm": PRIMARY_TUBE_RMIN_NM},
        "paper": PAPER,
        "literature": LITERATURE.get(pot.name),
    }
    return {"json": result, "estimates": est}


def fit_elastic(intralayer: str = "rebo", out_dir: Path | str | None = None, progress: bool = True) -> dict:
    """Measure and fit Et, nu, D of ``intralayer``; write material.toml, fit.json and plots into ``out_dir``.

    Returns the fit.json dictionary (with an added "files" list).  Bad input
    raises FitError, a failed run or fit FitConvergenceError (one-line messages).
    """
    try:
        er.intralayer(intralayer)
    except er.ElasticRunError as exc:
        raise FitError(str(exc)) from None
    out = _check_out_dir(out_dir)
    data = measure(intralayer, progress=progress)
    fitted = fit_measurements(data)
    result = fitted["json"]
    try:
        material = MaterialParams(youngs_2d_N_per_m=result["Et_N_per_m"], poisson=result["poisson"],
                                  bending_eV=result["bending_eV"])
    except ValueError as exc:
        raise FitConvergenceError(f"fitted constants are not a valid material: {exc}") from None
    comment = (f"Elastic constants of {result['potential']} from LAMMPS (gnrvdw fit elastic)\n"
               f"Et = {result['Et_N_per_m']:.3f} +- {result['Et_uncertainty_N_per_m']:.2g} N/m, "
               f"nu = {result['poisson']:.4f} +- {result['poisson_uncertainty']:.2g}, "
               f"D = {result['bending_eV']:.4f} +- {result['bending_uncertainty_eV']:.2g} eV; see fit.json")
    write_parameter_file(out / "material.toml", material=material, comment=comment)
    files = ["material.toml", "fit.json"] + _plots(data, fitted, out)
    result["files"] = files
    atomic_write_text(out / "fit.json", json.dumps(result, indent=2, sort_keys=False) + "\n")
    return result


# --------------------------------------------------------------------------------------
# plots


def _savefig(fig: Figure, path: Path) -> None:
    atomic_savefig(fig, path, format="png", dpi=120)


def _plots(data: dict, fitted: dict, out: Path) -> list[str]:
    est = fitted["estimates"]
    res = fitted["json"]
    et, nu, dd = res["Et_N_per_m"], res["poisson"], res["bending_eV"]
    names = []

    # energy vs strain: the uniaxial path energies (transverse relaxed) and 1/2 Et eps^2
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for d, mk in zip(er.DIRECTIONS, "os"):
        c = data["uniaxial"][d]
        e_nm = N_per_m_from_eV_per_nm2(c.energy_eV_per_nm2)
        ax1.plot(c.strain_axial * 100, e_nm * 1e3, mk, mfc="none", label=f"LAMMPS, {d}")
        nz = c.strain_axial != 0
        ax2.plot(c.strain_axial[nz] * 100, 2 * e_nm[nz] / c.strain_axial[nz] ** 2, mk, mfc="none",
                 label=f"2E/eps^2, {d}")
    xs = np.linspace(min(PATH_STRAINS), max(PATH_STRAINS), 200)
    ax1.plot(xs * 100, 0.5 * et * xs**2 * 1e3, "k-", label=f"Et eps^2/2, Et = {et:.2f} N/m")
    ax2.axhline(et, color="k", label="Et (tangent, eps -> 0)")
    for d in er.DIRECTIONS:
        e = est["energy"][d]["Et_N_per_m"]
        ax2.axhspan(e.value - e.uncertainty, e.value + e.uncertainty, color="0.8")
    ax1.set(xlabel="axial strain (%)", ylabel="energy per area (mJ/m^2)",
            title=f"{res['intralayer']}: uniaxial stretch, transverse relaxed")
    ax2.set(xlabel="axial strain (%)", ylabel="N/m", title="secant energy modulus (spline knot at 120 deg)")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    _savefig(fig, out / "energy_strain.png")
    names.append("energy_strain.png")

    # stress vs strain, and the transverse strain
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for d, mk in zip(er.DIRECTIONS, "os"):
        c = data["uniaxial"][d]
        ax1.plot(c.strain_axial * 100, c.stress_axial_N_per_m, mk, mfc="none", label=f"LAMMPS, {d}")
        ax2.plot(c.strain_axial * 100, c.strain_transverse * 100, mk, mfc="none", label=f"LAMMPS, {d}")
    ax1.plot(xs * 100, et * xs, "k-", label=f"Et eps, Et = {et:.2f} N/m")
    ax2.plot(xs * 100, -nu * xs * 100, "k-", label=f"-nu eps, nu = {nu:.4f}")
    ax1.set(xlabel="axial strain (%)", ylabel="2D stress (N/m)", title="stress route: -P_aa L_z")
    ax2.set(xlabel="axial strain (%)", ylabel="transverse strain (%)", title="relaxed transverse strain")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    _savefig(fig, out / "stress_strain.png")
    names.append("stress_strain.png")

    # bending energy vs curvature
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for i, (k, mk) in enumerate(zip(er.TUBE_KINDS, "os")):
        s = data["tubes"][k]
        kappa = 1.0 / s.radius_nm
        e_area = s.excess_energy_eV / s.sheet.area_per_atom_nm2
        ax1.plot(kappa, e_area, mk, color=f"C{i}", mfc="none", label=f"{k} tubes")
        ax2.plot(kappa**2, 2 * e_area / kappa**2, mk, color=f"C{i}", mfc="none", label=f"{k}: 2 dE R^2 / A")
        e = est["bending"][k]
        ax2.axhspan(e.value - e.uncertainty, e.value + e.uncertainty, color="0.85")
        # the primary-window fit D + b/R^2 + c/R^4, redrawn over its range
        m = s.radius_nm >= e.primary_window * (1.0 - 1e-9)
        p = np.polyfit(kappa[m] ** 2, 2 * e_area[m] / kappa[m] ** 2, 2)
        k2 = np.linspace(0.0, (kappa[m] ** 2).max(), 100)
        ax2.plot(k2, np.polyval(p, k2), "-", color=f"C{i}", lw=1, label=f"{k} fit, R >= {e.primary_window:g} nm")
    kk = np.linspace(0, 1.05 / min(s.radius_nm.min() for s in data["tubes"].values()), 200)
    ax1.plot(kk, 0.5 * dd * kk**2, "k-", label=f"D kappa^2 / 2, D = {dd:.3f} eV")
    ax2.axhline(dd, color="k", label=f"D = {dd:.3f} eV (R -> inf)")
    ax1.set(xlabel="curvature 1/R (1/nm)", ylabel="excess energy per area (eV/nm^2)",
            title=f"{res['intralayer']}: nanotube bending energy")
    ax2.set(xlabel="1/R^2 (1/nm^2)", ylabel="eV")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    _savefig(fig, out / "bending.png")
    names.append("bending.png")
    return names
