"""Weighted least-squares fit of the n-shell interface to scattered landscape energies, with its covariance.

The data are rigid-bilayer energies E_i at in-plane shifts u_i from AB and spacings z_i (meV per atom of one
layer, Angstrom), each with an error sigma_i (a first-principles table) or none (a noiseless LAMMPS grid).  The
model is the continuum potential of :mod:`gnrvdw.continuum.potential` times the area per atom, plus an optional
constant (the table's energy of separated layers, which a DMC or DFT table carries and a LAMMPS grid does not):

    E(u, z) = E_inf + U0(s) + sum_k f_k(u) (c4_k s^4 + c10_k s^10 + c16_k s^16),   s = z0 / z,
    U0(s)   = eps0 (2/3 s^10 - 5/3 s^4) + curvature0 s^4 (1 - s^6)^2 + anharmonicity0 s^4 (1 - s^6)^3,

with shell 1 written as Eq (4): c4_1 = -eps1, c10_1 = beta eps1, c16_1 = epsilon1_s16.  Given z0 the model is linear
in every other coefficient, so z0 is found by a one-dimensional minimisation of chi^2 over the linear solutions
(variable projection); the covariance comes from the full weighted Jacobian (z0's column by central differences).
Every term has zero slope at s = 1, so z0 is the AB minimum and eps0 the AB depth by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import potential as cpot
from gnrvdw.units import NM_PER_ANGSTROM

from .errors import FitConvergenceError, FitError

#: Most shells a landscape fit may carry (shell 19 has |G| = sqrt48 G1, continuum.parameters.MAX_HARMONICS).
MAX_FIT_HARMONICS = 19
#: Covariance scaling: "auto" multiplies (J^T W J)^-1 by the reduced chi^2 when it exceeds 1 (the scatter is then
#: larger than the stated errors, so they are taken as relative weights); "never" keeps the stated errors as they are.
COVARIANCE_SCALINGS = ("auto", "never")


@dataclass(frozen=True)
class LandscapeData:
    """Rigid-bilayer energies to fit: u from AB (Angstrom, x zigzag, y armchair), spacing, energy per atom of one
    layer (meV) and its error (meV; None: unit weights, as for a LAMMPS grid).  ``offset``: fit a constant E_inf."""

    ux_A: np.ndarray
    uy_A: np.ndarray
    z_A: np.ndarray
    energy_meV_per_atom: np.ndarray
    sigma_meV_per_atom: np.ndarray | None = None
    offset: bool = False
    bond_A: float = 1.42
    source: str = ""

    def __post_init__(self):
        n = np.asarray(self.z_A).size
        for name in ("ux_A", "uy_A", "z_A", "energy_meV_per_atom") + (
                ("sigma_meV_per_atom",) if self.sigma_meV_per_atom is not None else ()):
            v = np.asarray(getattr(self, name), dtype=float).ravel()
            if v.size != n:
                raise FitError(f"landscape data {name} has {v.size} values: must have one per point ({n})")
            if not np.all(np.isfinite(v)):
                raise FitError(f"landscape data {name} has a non-finite value at point {int(np.argmin(np.isfinite(v)))}")
            object.__setattr__(self, name, v)
        if self.sigma_meV_per_atom is not None and not np.all(self.sigma_meV_per_atom > 0):
            i = int(np.argmin(self.sigma_meV_per_atom > 0))
            raise FitError(f"landscape data point {i}: error {self.sigma_meV_per_atom[i]!r} meV must be > 0")
        if not np.all(self.z_A > 0):
            raise FitError(f"landscape data point {int(np.argmin(self.z_A > 0))}: spacing must be > 0 Angstrom")

    @property
    def size(self) -> int:
        return int(self.z_A.size)


@dataclass
class ShellFit:
    """A fitted n-shell interface: the coefficient vector ``theta`` (names in ``names``), its covariance and chi^2."""

    theta: np.ndarray
    names: list[str]
    covariance: np.ndarray
    harmonics: int
    offset: bool
    bond_A: float
    chi2: float
    dof: int
    covariance_scaled: bool
    residuals_meV: np.ndarray = field(repr=False)
    weighted: bool = True

    @property
    def chi2_reduced(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else math.nan

    @property
    def sigma(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))

    def value(self, name: str) -> float:
        return float(self.theta[self.names.index(name)])

    @property
    def offset_meV_per_atom(self) -> float:
        return self.value("E_inf_meV") if self.offset else 0.0

    def params_at(self, theta) -> InterfaceParams:
        """The InterfaceParams of a coefficient vector (the fitted one or a perturbed one)."""
        return params_from_theta(np.asarray(theta, float), self.names, self.harmonics, self.bond_A)

    @property
    def params(self) -> InterfaceParams:
        return self.params_at(self.theta)


def theta_names(harmonics: int, offset: bool) -> list[str]:
    names = (["E_inf_meV"] if offset else []) + ["z0_A", "epsilon0_meV", "curvature0_meV", "anharmonicity0_meV"]
    for k in range(1, harmonics + 1):
        names += [f"c4_{k}_meV", f"c10_{k}_meV", f"c16_{k}_meV"]
    return names


def params_from_theta(theta: np.ndarray, names: list[str], harmonics: int, bond_A: float) -> InterfaceParams:
    """InterfaceParams from the linear coefficients (shell 1: eps1 = -c4_1, beta = c10_1 / eps1)."""
    t = dict(zip(names, (float(v) for v in theta)))
    eps1 = -t["c4_1_meV"]
    if not eps1 > 0 or not t["c10_1_meV"] / eps1 > 1:
        raise FitError(f"first shell s^4, s^10 coefficients {t['c4_1_meV']:.6g}, {t['c10_1_meV']:.6g} meV: need "
                       f"eps1 = -c4 > 0 and beta = c10 / eps1 > 1 (is AB the landscape's minimum?)")
    rest = range(2, harmonics + 1)
    return InterfaceParams(epsilon0_meV=t["epsilon0_meV"], epsilon1_meV=eps1, beta=t["c10_1_meV"] / eps1,
                           z0_nm=NM_PER_ANGSTROM * t["z0_A"], bond_nm=NM_PER_ANGSTROM * bond_A,
                           curvature0_meV=t["curvature0_meV"], anharmonicity0_meV=t["anharmonicity0_meV"],
                           epsilon1_s16_meV=t["c16_1_meV"], harmonics=harmonics,
                           shell_s4_meV=[t[f"c4_{k}_meV"] for k in rest],
                           shell_s10_meV=[t[f"c10_{k}_meV"] for k in rest],
                           shell_s16_meV=[t[f"c16_{k}_meV"] for k in rest])


def registry_functions(ux_A, uy_A, harmonics: int, bond_A: float) -> np.ndarray:
    """(N, n): f_1 .. f_n of continuum.potential at shifts u from AB (Angstrom)."""
    ip = InterfaceParams(bond_nm=NM_PER_ANGSTROM * bond_A)
    return cpot.shell_registry(NM_PER_ANGSTROM * np.asarray(ux_A), NM_PER_ANGSTROM * np.asarray(uy_A), harmonics, ip)


def registry_grid_A(n_registry: int, bond_A: float) -> np.ndarray:
    """(N^2, 2) shifts u from AB on an N x N grid of the primitive cell (a1 = (sqrt3 a, 0), a2 = (sqrt3 a/2, 3a/2))."""
    if isinstance(n_registry, bool) or not isinstance(n_registry, int) or n_registry < 3:
        raise FitError(f"n_registry = {n_registry!r}: must be an integer >= 3")
    a1 = np.array([math.sqrt(3.0) * bond_A, 0.0])
    a2 = np.array([0.5 * math.sqrt(3.0) * bond_A, 1.5 * bond_A])
    i, j = np.meshgrid(np.arange(n_registry), np.arange(n_registry), indexing="ij")
    return (i.reshape(-1, 1) * a1 + j.reshape(-1, 1) * a2) / n_registry


def design_matrix(z_A, F: np.ndarray, z0_A: float, offset: bool) -> np.ndarray:
    """Columns of the linear coefficients (theta without z0) at fixed z0; F from :func:`registry_functions`."""
    s = z0_A / np.asarray(z_A, float)
    s4, s6 = s**4, s**6
    s10, s16 = s4 * s6, s4 * s6 * s6
    cols = ([np.ones_like(s)] if offset else []) + [2.0 / 3.0 * s10 - 5.0 / 3.0 * s4, s4 * (1 - s6) ** 2,
                                                    s4 * (1 - s6) ** 3]
    for k in range(F.shape[1]):
        cols += [F[:, k] * s4, F[:, k] * s10, F[:, k] * s16]
    return np.stack(cols, axis=1)


def _solve(A, y, w):
    c, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
    r = A @ c - y
    return c, float(np.sum((r * w) ** 2))


def fit_landscape(data: LandscapeData, harmonics: int, z0_bounds_A=(3.0, 4.0),
                  scale_covariance: str = "auto") -> ShellFit:
    """Weighted least squares (weights 1/sigma^2) of the n-shell interface to ``data``; see the module docstring."""
    if isinstance(harmonics, bool) or not isinstance(harmonics, int) or not 1 <= harmonics <= MAX_FIT_HARMONICS:
        raise FitError(f"harmonics = {harmonics!r}: must be an integer from 1 to {MAX_FIT_HARMONICS}")
    if scale_covariance not in COVARIANCE_SCALINGS:
        raise FitError(f"scale_covariance = {scale_covariance!r}: allowed: {', '.join(COVARIANCE_SCALINGS)}")
    names = theta_names(harmonics, data.offset)
    if data.size <= len(names):
        raise FitError(f"{data.size} landscape points for {len(names)} coefficients ({harmonics} shells): "
                       f"need more points than coefficients")
    F = registry_functions(data.ux_A, data.uy_A, harmonics, data.bond_A)
    w = np.ones(data.size) if data.sigma_meV_per_atom is None else 1.0 / data.sigma_meV_per_atom
    y = data.energy_meV_per_atom
    probe = design_matrix(data.z_A, F, float(np.mean(z0_bounds_A)), data.offset)
    rank = np.linalg.matrix_rank(probe * w[:, None])
    if rank < probe.shape[1]:
        raise FitError(f"harmonics = {harmonics}: the {data.size} points determine only {rank} of the "
                       f"{probe.shape[1]} linear coefficients (too few distinct shifts or spacings); use fewer shells")
    r = minimize_scalar(lambda z0: _solve(design_matrix(data.z_A, F, z0, data.offset), y, w)[1],
                        bounds=z0_bounds_A, method="bounded", options={"xatol": 1e-9})
    z0 = float(r.x)
    if not r.success or min(z0 - z0_bounds_A[0], z0_bounds_A[1] - z0) < 1e-6:
        raise FitConvergenceError(f"landscape fit: z0 = {z0:.6f} A at the edge of its bounds {z0_bounds_A} A "
                                  f"(is the AB minimum inside?)")
    c, chi2 = _solve(design_matrix(data.z_A, F, z0, data.offset), y, w)
    theta = np.insert(c, 1 if data.offset else 0, z0)
    J = _jacobian(data.z_A, F, theta, data.offset)
    dof = data.size - len(names)
    cov = np.linalg.pinv((J * w[:, None] ** 2).T @ J)
    scaled = bool(scale_covariance == "auto" and dof > 0 and chi2 / dof > 1.0)
    if scaled:
        cov = cov * (chi2 / dof)
    resid = model_energy(data.z_A, F, theta, data.offset) - y
    return ShellFit(theta=theta, names=names, covariance=cov, harmonics=harmonics, offset=data.offset,
                    bond_A=data.bond_A, chi2=chi2, dof=dof, covariance_scaled=scaled, residuals_meV=resid,
                    weighted=data.sigma_meV_per_atom is not None)


def model_energy(z_A, F, theta, offset: bool) -> np.ndarray:
    """E at the data points for a coefficient vector theta (z0 at index 1 with the offset, 0 without)."""
    iz = 1 if offset else 0
    lin = np.delete(theta, iz)
    return design_matrix(z_A, F, float(theta[iz]), offset) @ lin


def _jacobian(z_A, F, theta, offset: bool) -> np.ndarray:
    iz = 1 if offset else 0
    z0 = float(theta[iz])
    lin = np.delete(theta, iz)
    h = 1e-5 * z0
    dz = (design_matrix(z_A, F, z0 + h, offset) @ lin - design_matrix(z_A, F, z0 - h, offset) @ lin) / (2 * h)
    return np.insert(design_matrix(z_A, F, z0, offset), iz, dz, axis=1)


def propagate(fit: ShellFit, prediction, rel_step: float = 0.01) -> tuple[float, float]:
    """(value, sigma) of a scalar prediction(InterfaceParams) by linearisation: sigma^2 = g C g^T, g the central
    finite-difference gradient with respect to theta (step rel_step x each coefficient's sigma)."""
    value = float(prediction(fit.params))
    sig = fit.sigma
    g = np.zeros(len(fit.theta))
    for i, si in enumerate(sig):
        if si == 0.0:
            continue
        h = rel_step * si
        up, dn = fit.theta.copy(), fit.theta.copy()
        up[i] += h
        dn[i] -= h
        g[i] = (float(prediction(fit.params_at(up))) - float(prediction(fit.params_at(dn)))) / (2 * h)
    return value, float(math.sqrt(max(g @ fit.covariance @ g, 0.0)))
