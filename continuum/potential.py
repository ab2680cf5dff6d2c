"""The periodic interlayer potential of the paper, Eqs (1)-(9), with as many Fourier shells as a landscape needs.

Energy first: ``U(u)`` is the interface energy per unit area (eV/nm^2) as a
function of the ribbon's displacement ``u = (ux, uy, uz)`` (nm) relative to the
substrate, measured from AB stacking at the equilibrium separation.  The
tractions (Eqs 5-7) are its gradient and the 3x3 stiffness its Hessian; both are
exact derivatives, checked against finite differences in the tests.

The form, with ``s = z0 / (z0 + uz)`` and n = ``params.harmonics`` shells::

    U = U0(uz) + U1(uz) f(ux, uy) + sum_{k=2..n} U_k(uz) f_k(ux, uy)

* ``U0``, ``U1`` and ``f`` are Eqs (2)-(4) (plus the optional third power of
  :class:`~continuum.parameters.InterfaceParams`: ``curvature0_meV``, ``anharmonicity0_meV``,
  ``epsilon1_s16_meV``).
* ``f_k`` is the k-th star of the substrate's reciprocal lattice (|G| = G1, sqrt3 G1,
  2 G1, sqrt7 G1, 3 G1, ...), ``f_k(u) = sum_{G in half-star k} [cos G.(u - u_AA) - cos G.(u_AB - u_AA)]``
  with u_AA = (0, a), u_AB = 0: zero at AB, periodic, and C3v-symmetric about AB (the
  rigid-bilayer energy is even and 6-fold symmetric about AA, so every star enters
  with one real coefficient).  For k = 1 this is exactly Eq (3): 1.5 + sum of the
  three first-star cosines.  Shell 1 keeps Eq (3)'s closed form (three trigonometric
  calls), so ``harmonics = 1`` costs what the paper's model costs.
* ``U_k = (c4 s^4 + c10 s^10 + c16 s^16) / A0``.  Why this z-form: Eq (4)'s s^4, s^10 pair
  over z0 +- 0.3 A misses the KC shell amplitudes by up to 2 % at z0 (2.3 % for the
  |G| = sqrt21 G1 shell of CC.KC-full) and the second shell, which changes sign at
  3.3 A, by far more; a third power s^16 brings every shell within 0.3 % (0.5 % for
  the small second shell), is linear in the coefficients (one least-squares solve per
  shell), and a single exponential cannot follow the sign change.  Likewise U0 gets
  ``curvature0 s^4 (1 - s^6)^2``: Eq (2) ties the normal stiffness to 40 Gamma0 / z0^2,
  KC's is 47 Gamma0 / z0^2 (CC.KC-full, 16 A taper), 42 (no taper), 36 (CH_taper.KC); and
  ``anharmonicity0 s^4 (1 - s^6)^3`` (zero value, slope and curvature at z0) shapes it over the window:
  KC-full's AB curve is then met within 0.14 meV per atom over z0 +- 0.3 A (1.5 meV without it).

Frames.  The *substrate frame* is the paper's: x along a zigzag direction, y
along an armchair direction, z normal.  A ribbon whose axis makes the angle
``theta`` with x is described in its own *ribbon frame* (axial, lateral, normal);
:class:`InterfacePotential` converts between the two so that a solver can work
in the ribbon frame for any orientation (theta = 0 zigzag, 90 deg armchair), and
applies the stacking convention (``gnrvdw.stacking.start_stacking``).

Shapes: ``u`` is ``(..., 3)``; energies are ``(...)``, gradients ``(..., 3)``,
Hessians ``(..., 3, 3)``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .parameters import InterfaceParams
from gnrvdw.stacking import start_stacking
from gnrvdw.units import MEV_IN_EV

_DEFAULT = InterfaceParams()
SQRT3 = math.sqrt(3.0)


def _s(uz, p: InterfaceParams):
    """s = z0 / (z0 + uz); interpenetration (uz <= -z0) is outside the model (NaN)."""
    gap = p.z0_nm + np.asarray(uz, dtype=float)
    if np.all(gap > 0):
        return p.z0_nm / gap
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gap > 0, p.z0_nm / np.where(gap > 0, gap, 1.0), np.nan)


# --- the radial functions as coefficients of s^4, s^10, s^16 (eV/nm^2) ----------

@functools.lru_cache(maxsize=64)
def _radial_coefficients(p: InterfaceParams):
    """(ck, uses): coefficients of (s^4, s^10, s^16) of U_2..U_n (n-1, 3) in eV/nm^2, and which powers
    beyond Eqs (2)-(4) are in use, (s^16, s^22).  U0 and U1 have their own forms (:func:`_U0_parts`,
    :func:`_U1_parts`)."""
    k = MEV_IN_EV / p.cell_area_nm2
    ck = np.stack([np.asarray(p.shell_s4_meV), np.asarray(p.shell_s10_meV),
                   np.asarray(p.shell_s16_meV)], axis=1) * k if p.harmonics > 1 else np.zeros((0, 3))
    uses22 = p.anharmonicity0_meV != 0.0
    uses16 = bool(p.curvature0_meV != 0.0 or p.epsilon1_s16_meV != 0.0 or np.any(ck[:, 2] != 0.0) or uses22)
    return ck, (uses16, uses22)


def _radial(c, S, order, z0):
    """Value, d/duz, d2/duz2 of sum c_p s^p from the power table S (see :func:`evaluate`)."""
    v = c[0] * S[4] + c[1] * S[10]
    if 16 in S:
        v = v + c[2] * S[16]
    if order < 1:
        return v, None, None
    d = -(4.0 * c[0] * S[5] + 10.0 * c[1] * S[11]) / z0
    if 16 in S:
        d = d - 16.0 * c[2] * S[17] / z0
    if order < 2:
        return v, d, None
    d2 = (20.0 * c[0] * S[6] + 110.0 * c[1] * S[12]) / z0**2
    if 16 in S:
        d2 = d2 + 272.0 * c[2] * S[18] / z0**2
    return v, d, d2


def _powers(s, order, uses):
    """{p: s^p} for the powers U and its z-derivatives need; uses = (s^16 terms, s^22 terms)."""
    uses16, uses22 = uses
    s2 = s * s
    s4 = s2 * s2
    s5 = s4 * s
    s10 = s5 * s5
    S = {4: s4, 10: s10}
    if order >= 1:
        S[5], S[11] = s5, s10 * s
    if order >= 2:
        S[6], S[12] = s5 * s, S[11] * s
    if uses16:
        s6 = s4 * s2
        S[16] = s10 * s6
        if order >= 1:
            S[17] = S[16] * s
        if order >= 2:
            S[18] = S[17] * s
    if uses22:
        S[22] = S[16] * s6
        if order >= 1:
            S[23] = S[22] * s
        if order >= 2:
            S[24] = S[23] * s
    return S


def _U0_parts(p: InterfaceParams, S, order):
    """U0 and its z-derivatives in Eq (2)'s factored form (plus curvature0 s^4 (1 - s^6)^2 and
    anharmonicity0 s^4 (1 - s^6)^3).

    Factored so that the slope at s = 1 is exactly zero in floating point (s^5 - s^11), as Eq (8) writes it.
    """
    g0, z0 = p.gamma0_eV_per_nm2, p.z0_nm
    cu = p.curvature0_meV * MEV_IN_EV / p.cell_area_nm2
    ca = p.anharmonicity0_meV * MEV_IN_EV / p.cell_area_nm2
    v = g0 * (2.0 / 3.0 * S[10] - 5.0 / 3.0 * S[4])
    if cu:
        v = v + cu * (S[4] - 2.0 * S[10] + S[16])
    if ca:
        v = v + ca * (S[4] - 3.0 * S[10] + 3.0 * S[16] - S[22])
    if order < 1:
        return v, None, None
    d = (20.0 * g0 / (3.0 * z0)) * (S[5] - S[11])
    if cu:
        d = d - (cu / z0) * (4.0 * S[5] - 20.0 * S[11] + 16.0 * S[17])
    if ca:
        d = d - (ca / z0) * (4.0 * S[5] - 30.0 * S[11] + 48.0 * S[17] - 22.0 * S[23])
    if order < 2:
        return v, d, None
    d2 = (-20.0 * g0 / (3.0 * z0 * z0)) * (5.0 * S[6] - 11.0 * S[12])
    if cu:
        d2 = d2 + (cu / z0**2) * (20.0 * S[6] - 220.0 * S[12] + 272.0 * S[18])
    if ca:
        d2 = d2 + (ca / z0**2) * (20.0 * S[6] - 330.0 * S[12] + 816.0 * S[18] - 506.0 * S[24])
    return v, d, d2


def _U1_parts(p: InterfaceParams, S, order):
    """U1 and its z-derivatives, Eqs (4) and (9) written as the paper writes them (plus epsilon1_s16 s^16).

    The same floating-point operations as the fused model code this replaces, so the paper's model gives
    today's numbers to the last bit (the adaptive load stepping notices round-off).
    """
    c1, z0, beta = p.epsilon1_meV * 1e-3 / p.cell_area_nm2, p.z0_nm, p.beta
    c16 = p.epsilon1_s16_meV * MEV_IN_EV / p.cell_area_nm2
    v = c1 * (beta * S[10] - S[4])
    if c16:
        v = v + c16 * S[16]
    if order < 1:
        return v, None, None
    d = (c1 / z0) * (4.0 * S[5] - 10.0 * beta * S[11])
    if c16:
        d = d - (16.0 * c16 / z0) * S[17]
    if order < 2:
        return v, d, None
    d2 = -(c1 / (z0 * z0)) * (20.0 * S[6] - 110.0 * beta * S[12])
    if c16:
        d2 = d2 + (272.0 * c16 / z0**2) * S[18]
    return v, d, d2


# --- normal parts, Eqs (2), (4), (8), (9) ---------------------------------------

def U0(uz, p: InterfaceParams = _DEFAULT):
    """Eq (2): AB-stacking energy per area vs normal separation (eV/nm^2)."""
    return _U0_parts(p, _powers(_s(uz, p), 0, _radial_coefficients(p)[1]), 0)[0]


def U1(uz, p: InterfaceParams = _DEFAULT):
    """Eq (4): first-shell corrugation amplitude vs normal separation (eV/nm^2)."""
    return _U1_parts(p, _powers(_s(uz, p), 0, _radial_coefficients(p)[1]), 0)[0]


def sigma0(uz, p: InterfaceParams = _DEFAULT):
    """Eq (8): dU0/duz (eV/nm^3)."""
    return _U0_parts(p, _powers(_s(uz, p), 1, _radial_coefficients(p)[1]), 1)[1]


def sigma1(uz, p: InterfaceParams = _DEFAULT):
    """Eq (9): dU1/duz (eV/nm^3)."""
    return _U1_parts(p, _powers(_s(uz, p), 1, _radial_coefficients(p)[1]), 1)[1]


def shell_amplitudes(uz, p: InterfaceParams = _DEFAULT):
    """(..., n): U_1 .. U_n at uz (eV/nm^2)."""
    ck, uses = _radial_coefficients(p)
    S = _powers(_s(uz, p), 0, uses)
    out = [_U1_parts(p, S, 0)[0]] + [_radial(c, S, 0, p.z0_nm)[0] for c in ck]
    return np.stack(out, axis=-1)


# --- in-plane registry: Eq (3) and the higher stars -----------------------------

@functools.lru_cache(maxsize=16)
def _stars(n: int, bond_nm: float):
    """Half-stars of the first n reciprocal-lattice shells of the substrate.

    Returns (G (M, 2) per nm, shell index (M,) in 0..n-1, |G|^2 / G1^2 per shell (n,)).
    Real-space lattice (Sec. 2): a1 = (sqrt3 a, 0), a2 = (sqrt3 a / 2, 3 a / 2).
    """
    a = bond_nm
    A = np.array([[SQRT3 * a, 0.0], [0.5 * SQRT3 * a, 1.5 * a]])
    B = 2.0 * math.pi * np.linalg.inv(A).T  # rows b1, b2 with a_i . b_j = 2 pi delta_ij
    r = 12
    m, k = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
    G = m.reshape(-1, 1) * B[0] + k.reshape(-1, 1) * B[1]
    G1 = 4.0 * math.pi / (3.0 * a)
    g2 = np.round((G**2).sum(axis=1) / G1**2, 6)
    half = (G[:, 1] > 1e-9 * G1) | ((np.abs(G[:, 1]) <= 1e-9 * G1) & (G[:, 0] > 0))
    levels = np.unique(g2[half & (g2 > 0)])[:n]
    if levels.size < n:
        raise ValueError(f"harmonics = {n}: only {levels.size} shells within the generated lattice")
    sel = half & np.isin(g2, levels)
    Gs, shell = G[sel], np.searchsorted(levels, g2[sel])
    order = np.argsort(shell, kind="stable")
    Gs, shell = Gs[order], shell[order]
    Gs.setflags(write=False)
    shell.setflags(write=False)
    return Gs, shell, levels


def shell_norms(n: int, bond_nm: float = _DEFAULT.bond_nm) -> np.ndarray:
    """|G_k| / G1 for the first n shells: 1, sqrt3, 2, sqrt7, 3, sqrt12, sqrt13, 4, ..."""
    return np.sqrt(_stars(n, bond_nm)[2])


def registry(ux, uy, p: InterfaceParams = _DEFAULT):
    """Eq (3): f(ux, uy), zero at AB (u = 0), 4.5 at AA (uy = a), 0.5 at SP."""
    G = p.G1_per_nm
    ph = 0.5 * G * (np.asarray(uy, dtype=float) - p.bond_nm)
    q = 0.5 * SQRT3 * G * np.asarray(ux, dtype=float)
    return 1.5 + np.cos(2.0 * ph) + 2.0 * np.cos(ph) * np.cos(q)


def shell_registry(ux, uy, n: int, p: InterfaceParams = _DEFAULT):
    """(..., n): f_1 .. f_n, each sum over a half-star of cos G.(u - u_AA) - cos G.(u_AB - u_AA)."""
    Gs, shell, _ = _stars(n, p.bond_nm)
    ux, uy = np.broadcast_arrays(np.asarray(ux, float), np.asarray(uy, float))
    ph = ux[..., None] * Gs[:, 0] + (uy[..., None] - p.bond_nm) * Gs[:, 1]
    c = np.cos(ph) - np.cos(-p.bond_nm * Gs[:, 1])
    out = np.zeros(ux.shape + (n,))
    for k in range(n):
        out[..., k] = c[..., shell == k].sum(axis=-1)
    return out


# --- the full potential in the substrate frame ---------------------------------

def evaluate(u, p: InterfaceParams = _DEFAULT, order: int = 2):
    """U, its gradient (tau_x, tau_y, sigma: order x, y, z) and Hessian at ``u``.

    u : (..., 3) displacements (ux, uy, uz) in nm, substrate frame.
    Returns ``(U, grad, hess)`` with shapes (...), (..., 3), (..., 3, 3); the
    entries beyond ``order`` are None.  Points with uz <= -z0 give NaN.
    """
    u = np.asarray(u, dtype=float)
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    ck, uses = _radial_coefficients(p)
    z0 = p.z0_nm
    S = _powers(_s(uz, p), order, uses)
    V0, dV0, d2V0 = _U0_parts(p, S, order)
    V1, dV1, d2V1 = _U1_parts(p, S, order)
    # Eq (3) in closed form, and its derivatives
    G = p.G1_per_nm
    ph = (0.5 * G) * (uy - p.bond_nm)
    q = (0.5 * SQRT3 * G) * ux
    cp, cq = np.cos(ph), np.cos(q)
    c2p = 2.0 * cp * cp - 1.0
    f = 1.5 + c2p + 2.0 * cp * cq
    energy = V0 + V1 * f
    n = p.harmonics
    if n > 1:
        # higher shells: per half-star vector, the amplitude of its shell at this uz
        Gs, shell, _ = _stars(n, p.bond_nm)
        Gs, shell = Gs[3:], shell[3:] - 1  # the first three vectors are shell 1, done above
        Vk = [_radial(c, S, order, z0) for c in ck]
        W = np.stack([v[0] for v in Vk], axis=-1)[..., shell]  # (..., M)
        phk = ux[..., None] * Gs[:, 0] + (uy[..., None] - p.bond_nm) * Gs[:, 1]
        ck_, sk_ = np.cos(phk), (np.sin(phk) if order >= 1 else None)
        dk = ck_ - np.cos(-p.bond_nm * Gs[:, 1])
        energy = energy + np.einsum("...m,...m->...", W, dk)
    if order < 1:
        return energy, None, None
    sp, sq = np.sin(ph), np.sin(q)
    s2p = 2.0 * sp * cp
    fx = (-SQRT3 * G) * cp * sq
    fy = -G * (s2p + sp * cq)
    grad = np.empty(u.shape)
    grad[..., 0] = V1 * fx
    grad[..., 1] = V1 * fy
    grad[..., 2] = dV0 + dV1 * f
    if n > 1:
        Ws = W * sk_
        grad[..., 0] -= Ws @ Gs[:, 0]
        grad[..., 1] -= Ws @ Gs[:, 1]
        dW = np.stack([v[1] for v in Vk], axis=-1)[..., shell]
        grad[..., 2] += np.einsum("...m,...m->...", dW, dk)
    if order < 2:
        return energy, grad, None
    hess = np.empty(u.shape + (3,))
    hess[..., 0, 0] = V1 * (-1.5 * G * G) * cp * cq
    hess[..., 1, 1] = V1 * (-0.5 * G * G) * (2.0 * c2p + cp * cq)
    hess[..., 0, 1] = V1 * (0.5 * SQRT3 * G * G) * sp * sq
    hess[..., 0, 2] = dV1 * fx
    hess[..., 1, 2] = dV1 * fy
    hess[..., 2, 2] = d2V0 + d2V1 * f
    if n > 1:
        Wc = W * ck_
        gx, gy = Gs[:, 0], Gs[:, 1]
        hess[..., 0, 0] -= Wc @ (gx * gx)
        hess[..., 1, 1] -= Wc @ (gy * gy)
        hess[..., 0, 1] -= Wc @ (gx * gy)
        dWs = dW * sk_
        hess[..., 0, 2] -= dWs @ gx
        hess[..., 1, 2] -= dWs @ gy
        d2W = np.stack([v[2] for v in Vk], axis=-1)[..., shell]
        hess[..., 2, 2] += np.einsum("...m,...m->...", d2W, dk)
    hess[..., 1, 0] = hess[..., 0, 1]
    hess[..., 2, 0] = hess[..., 0, 2]
    hess[..., 2, 1] = hess[..., 1, 2]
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


def shell_radials(uz, p: InterfaceParams = _DEFAULT, order: int = 2):
    """(W, dW/duz, d2W/duz2), each (..., n): the radial functions of the n shells (W_1 = U1 of Eq 4), eV/nm^2."""
    ck, uses = _radial_coefficients(p)
    S = _powers(_s(uz, p), order, uses)
    V = [_U1_parts(p, S, order)] + [_radial(c, S, order, p.z0_nm) for c in ck]
    return tuple(None if V[0][j] is None else np.stack([v[j] for v in V], axis=-1) for j in range(3))


def star_vectors(n: int, bond_nm: float = _DEFAULT.bond_nm):
    """(G (M, 2) per nm, shell index (M,)): one of each +-G pair of the first n reciprocal-lattice shells."""
    Gs, shell, _ = _stars(n, bond_nm)
    return Gs, shell


def sublattice_asymmetry(u, p: InterfaceParams = _DEFAULT, order: int = 2):
    """Ũ (eV/nm^2), half the difference of the two sublattices' site energies per area, with its gradient and Hessian.

    With flat rigid layers each KC-full pair sees the normals +-z, so a ribbon carbon's energy depends only on its
    own position r over the substrate, e(r); the bilayer potential is the sublattice average, U(u) A0 = [e(r_A + u) +
    e(r_B + u)] / 2 with r_B - r_A = delta, the bond (sqrt3 a / 2, -a / 2) between the AB ribbon's atom over a
    hexagon centre (A) and its atom over a substrate atom (B).  Each Fourier term of e(r) enters U times the basis
    factor (1 + exp(i G.delta)) / 2, which never vanishes on the honeycomb (G.delta is a multiple of 2 pi / 3), so
    e is U's own series divided by it:

        e_A(u) / A0 = U(u) + Ũ(u),   e_B(u) / A0 = U(u) - Ũ(u),
        Ũ(u) = sum over half-stars of W_k(uz) tan(G.delta / 2) sin G.(u - u_AA)

    with the same shells and radial functions W_k as U (W_1 = U1 of Eq 4).  A ribbon with as many carbons on each
    sublattice (a periodic zigzag or armchair ribbon) never sees Ũ when rigid; a row of one sublattice that moves
    relative to the rest does (continuum.ribbon.edges).  Substrate frame; shapes as :func:`evaluate`.
    """
    u = np.asarray(u, dtype=float)
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    ck, uses = _radial_coefficients(p)
    S = _powers(_s(uz, p), order, uses)
    Gs, shell, _ = _stars(p.harmonics, p.bond_nm)
    a = p.bond_nm
    t = np.tan(0.5 * (Gs[:, 0] * (0.5 * SQRT3 * a) - Gs[:, 1] * (0.5 * a)))
    V1 = _U1_parts(p, S, order)
    Vk = [V1] + [_radial(c, S, order, p.z0_nm) for c in ck]
    ph = ux[..., None] * Gs[:, 0] + (uy[..., None] - a) * Gs[:, 1]
    sn = np.sin(ph)

    def amp(j):
        return np.stack([v[j] for v in Vk], axis=-1)[..., shell] * t

    W = amp(0)
    energy = np.einsum("...m,...m->...", W, sn)
    if order < 1:
        return energy, None, None
    cs = np.cos(ph)
    dW = amp(1)
    grad = np.empty(u.shape)
    grad[..., 0] = (W * cs) @ Gs[:, 0]
    grad[..., 1] = (W * cs) @ Gs[:, 1]
    grad[..., 2] = np.einsum("...m,...m->...", dW, sn)
    if order < 2:
        return energy, grad, None
    gx, gy = Gs[:, 0], Gs[:, 1]
    hess = np.empty(u.shape + (3,))
    Wsn = W * sn
    hess[..., 0, 0] = -Wsn @ (gx * gx)
    hess[..., 1, 1] = -Wsn @ (gy * gy)
    hess[..., 0, 1] = hess[..., 1, 0] = -Wsn @ (gx * gy)
    hess[..., 0, 2] = hess[..., 2, 0] = (dW * cs) @ gx
    hess[..., 1, 2] = hess[..., 2, 1] = (dW * cs) @ gy
    hess[..., 2, 2] = np.einsum("...m,...m->...", amp(2), sn)
    return energy, grad, hess


def rotation(theta_deg: float) -> np.ndarray:
    """R with u_substrate = R @ u_ribbon, for a ribbon axis at theta from zigzag x."""
    t = math.radians(theta_deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def landscape_angle_deg(angle_deg: float) -> float:
    """The rotation the landscape is evaluated with: theta, or theta + 180 for a ribbon that starts in BA.

    f(u + (0, -a)) = f(-u) (BA is AB seen with the in-plane displacement inverted),
    so starting in BA is the same as turning the ribbon frame by 180 degrees.
    """
    return float(angle_deg) + (180.0 if start_stacking(angle_deg) == "BA" else 0.0)


@dataclass(frozen=True)
class InterfacePotential:
    """The interlayer potential seen from a ribbon whose axis is at ``angle_deg`` from zigzag.

    Displacements, gradients and Hessians are in the ribbon frame
    (axial, lateral, normal), measured from the ribbon's start stacking
    (:func:`start_stacking`: AB, or BA where sin 3 theta > 0).  ``angle_deg = 0``
    is a zigzag ribbon (axis along x), ``90`` an armchair ribbon (axis along y),
    ``30`` the same armchair direction of the lattice and the same landscape as 90.
    """

    params: InterfaceParams = field(default_factory=InterfaceParams)
    angle_deg: float = 0.0

    @property
    def stacking(self) -> str:
        return start_stacking(self.angle_deg)

    @property
    def R(self) -> np.ndarray:
        return rotation(landscape_angle_deg(self.angle_deg))

    @functools.cached_property
    def _R_or_none(self):
        R = self.R
        return None if np.allclose(R, np.eye(3), rtol=0.0, atol=1e-15) else R

    def evaluate(self, u_ribbon, order: int = 2):
        """(U, grad, hess) in the ribbon frame; shapes (...), (..., 3), (..., 3, 3)."""
        R = self._R_or_none
        u = np.asarray(u_ribbon, dtype=float)
        energy, grad, hess = evaluate(u if R is None else u @ R.T, self.params, order)
        if R is not None:
            if grad is not None:
                grad = grad @ R  # R^T g, row-vector form
            if hess is not None:
                hess = np.matmul(np.matmul(R.T, hess), R)
        return energy, grad, hess

    def evaluate_asymmetry(self, u_ribbon, order: int = 2):
        """(Ũ, grad, hess) of :func:`sublattice_asymmetry` in the ribbon frame, measured from the start stacking.

        A ribbon that starts in BA sees the landscape through the 180-degree turn (:func:`landscape_angle_deg`),
        which also exchanges its two sublattices' sites, so its A (hollow at the start) is still ``U + Ũ``."""
        R = self._R_or_none
        u = np.asarray(u_ribbon, dtype=float)
        energy, grad, hess = sublattice_asymmetry(u if R is None else u @ R.T, self.params, order)
        if R is not None:
            if grad is not None:
                grad = grad @ R
            if hess is not None:
                hess = np.matmul(np.matmul(R.T, hess), R)
        return energy, grad, hess

    def energy(self, u_ribbon):
        return self.evaluate(u_ribbon, order=0)[0]

    def gradient(self, u_ribbon):
        return self.evaluate(u_ribbon, order=1)[1]

    def hessian(self, u_ribbon):
        return self.evaluate(u_ribbon, order=2)[2]
