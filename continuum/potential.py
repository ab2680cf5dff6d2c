"""The periodic interlayer potential of the paper, Eqs (1)-(9), vectorised.

Energy first: ``U(u)`` is the interface energy per unit area (eV/nm^2) as a
function of the ribbon's displacement ``u = (ux, uy, uz)`` (nm) relative to the
substrate, measured from AB stacking at the equilibrium separation.  The
tractions (Eqs 5-7) are its gradient and the 3x3 stiffness its Hessian; both are
exact derivatives, checked against finite differences in the tests.

Frames.  The *substrate frame* is the paper's: x along a zigzag direction, y
along an armchair direction, z normal.  A ribbon whose axis makes the angle
``theta`` with x is described in its own *ribbon frame* (axial, lateral, normal);
:class:`InterfacePotential` converts between the two so that a solver can work
in the ribbon frame for any orientation (theta = 0 zigzag, 90 deg armchair).

Shapes: ``u`` is ``(..., 3)``; energies are ``(...)``, gradients ``(..., 3)``,
Hessians ``(..., 3, 3)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .parameters import InterfaceParams
from .units import MEV_IN_EV

_DEFAULT = InterfaceParams()


def _s(uz, p: InterfaceParams):
    """s = z0 / (z0 + uz); interpenetration (uz <= -z0) is outside the model."""
    gap = p.z0_nm + np.asarray(uz, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gap > 0, p.z0_nm / np.where(gap > 0, gap, 1.0), np.nan)


# --- normal parts, Eqs (2), (4), (8), (9) and their second derivatives --------

def U0(uz, p: InterfaceParams = _DEFAULT):
    """Eq (2): AB-stacking energy per area vs normal separation (eV/nm^2)."""
    s = _s(uz, p)
    return p.gamma0_eV_per_nm2 * (-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10)


def U1(uz, p: InterfaceParams = _DEFAULT):
    """Eq (4): corrugation amplitude vs normal separation (eV/nm^2)."""
    s = _s(uz, p)
    c1 = p.epsilon1_meV * MEV_IN_EV / p.cell_area_nm2
    return c1 * (-(s**4) + p.beta * s**10)


def sigma0(uz, p: InterfaceParams = _DEFAULT):
    """Eq (8): dU0/duz (eV/nm^3)."""
    s = _s(uz, p)
    return 20.0 * p.gamma0_eV_per_nm2 / (3.0 * p.z0_nm) * (s**5 - s**11)


def sigma1(uz, p: InterfaceParams = _DEFAULT):
    """Eq (9): dU1/duz (eV/nm^3)."""
    s = _s(uz, p)
    c1 = p.epsilon1_meV * MEV_IN_EV / p.cell_area_nm2
    return c1 / p.z0_nm * (4.0 * s**5 - 10.0 * p.beta * s**11)


def _d2U0(uz, p):
    s = _s(uz, p)
    return -20.0 * p.gamma0_eV_per_nm2 / (3.0 * p.z0_nm**2) * (5.0 * s**6 - 11.0 * s**12)


def _d2U1(uz, p):
    s = _s(uz, p)
    c1 = p.epsilon1_meV * MEV_IN_EV / p.cell_area_nm2
    return -c1 / p.z0_nm**2 * (20.0 * s**6 - 110.0 * p.beta * s**12)


# --- in-plane registry function, Eq (3) ---------------------------------------

def registry(ux, uy, p: InterfaceParams = _DEFAULT):
    """Eq (3): f(ux, uy), zero at AB (u = 0), 4.5 at AA (uy = a), 0.5 at SP."""
    G = p.G1_per_nm
    ph = 0.5 * G * (np.asarray(uy, dtype=float) - p.bond_nm)
    q = 0.5 * math.sqrt(3.0) * G * np.asarray(ux, dtype=float)
    return 1.5 + np.cos(2.0 * ph) + 2.0 * np.cos(ph) * np.cos(q)


def _registry_derivatives(ux, uy, p):
    """f and its first and second derivatives in (ux, uy)."""
    G = p.G1_per_nm
    ph = 0.5 * G * (uy - p.bond_nm)
    q = 0.5 * math.sqrt(3.0) * G * ux
    cp, sp_, cq, sq = np.cos(ph), np.sin(ph), np.cos(q), np.sin(q)
    c2p, s2p = np.cos(2 * ph), np.sin(2 * ph)
    f = 1.5 + c2p + 2.0 * cp * cq
    fx = -math.sqrt(3.0) * G * cp * sq
    fy = -G * (s2p + sp_ * cq)
    fxx = -1.5 * G**2 * cp * cq
    fxy = 0.5 * math.sqrt(3.0) * G**2 * sp_ * sq
    fyy = -0.5 * G**2 * (2.0 * c2p + cp * cq)
    return f, fx, fy, fxx, fxy, fyy


# --- the full potential in the substrate frame ---------------------------------

def evaluate(u, p: InterfaceParams = _DEFAULT, order: int = 2):
    """U, its gradient (sigma, tau_x, tau_y order: x, y, z) and Hessian at ``u``.

    u : (..., 3) displacements (ux, uy, uz) in nm, substrate frame.
    Returns ``(U, grad, hess)`` with shapes (...), (..., 3), (..., 3, 3); the
    entries beyond ``order`` are None.  Points with uz <= -z0 give NaN.
    """
    u = np.asarray(u, dtype=float)
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    f, fx, fy, fxx, fxy, fyy = _registry_derivatives(ux, uy, p)
    u1 = U1(uz, p)
    energy = U0(uz, p) + u1 * f
    if order < 1:
        return energy, None, None
    s1 = sigma1(uz, p)
    grad = np.stack([u1 * fx, u1 * fy, sigma0(uz, p) + s1 * f], axis=-1)
    if order < 2:
        return energy, grad, None
    hess = np.empty(u.shape[:-1] + (3, 3))
    hess[..., 0, 0] = u1 * fxx
    hess[..., 1, 1] = u1 * fyy
    hess[..., 0, 1] = hess[..., 1, 0] = u1 * fxy
    hess[..., 0, 2] = hess[..., 2, 0] = s1 * fx
    hess[..., 1, 2] = hess[..., 2, 1] = s1 * fy
    hess[..., 2, 2] = _d2U0(uz, p) + _d2U1(uz, p) * f
    return energy, grad, hess


def energy_density(u, p: InterfaceParams = _DEFAULT):
    """Eq (1): U(ux, uy, uz) in eV/nm^2; u is (..., 3) in nm (substrate frame)."""
    return evaluate(u, p, order=0)[0]


def tractions(u, p: InterfaceParams = _DEFAULT):
    """Eqs (5)-(7): (sigma, tau_x, tau_y) in eV/nm^3 as three arrays of shape (...)."""
    grad = evaluate(u, p, order=1)[1]
    return grad[..., 2], grad[..., 0], grad[..., 1]


def hessian(u, p: InterfaceParams = _DEFAULT):
    """d^2U/du du, (..., 3, 3) in eV/nm^4, order (ux, uy, uz)."""
    return evaluate(u, p, order=2)[2]


def rotation(theta_deg: float) -> np.ndarray:
    """R with u_substrate = R @ u_ribbon, for a ribbon axis at theta from zigzag x."""
    t = math.radians(theta_deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class InterfacePotential:
    """The interlayer potential seen from a ribbon whose axis is at ``angle_deg`` from zigzag.

    Displacements, gradients and Hessians are in the ribbon frame
    (axial, lateral, normal).  ``angle_deg = 0`` is a zigzag ribbon (axis along x),
    ``90`` an armchair ribbon (axis along y).
    """

    params: InterfaceParams = field(default_factory=InterfaceParams)
    angle_deg: float = 0.0

    @property
    def R(self) -> np.ndarray:
        return rotation(self.angle_deg)

    def to_substrate(self, u_ribbon):
        return np.asarray(u_ribbon, dtype=float) @ self.R.T

    def evaluate(self, u_ribbon, order: int = 2):
        """(U, grad, hess) in the ribbon frame; shapes (...), (..., 3), (..., 3, 3)."""
        R = self.R
        energy, grad, hess = evaluate(self.to_substrate(u_ribbon), self.params, order)
        if grad is not None:
            grad = grad @ R  # R^T g, row-vector form
        if hess is not None:
            hess = np.einsum("ia,...ij,jb->...ab", R, hess, R)
        return energy, grad, hess

    def energy(self, u_ribbon):
        return self.evaluate(u_ribbon, order=0)[0]

    def gradient(self, u_ribbon):
        return self.evaluate(u_ribbon, order=1)[1]

    def hessian(self, u_ribbon):
        return self.evaluate(u_ribbon, order=2)[2]
