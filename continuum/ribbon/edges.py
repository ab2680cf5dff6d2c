"""The free edges of a narrow ribbon: an interface energy per unit length of each long edge, with exact derivatives.

The paper's continuum (Sec. 2: "the edge effects ... are ignored") integrates the bulk interface energy U of
Eqs (1)-(4) over the ribbon's area b x L.  An MD ribbon is that area plus two long edges whose rows of carbons relax
before any load: the H-passivated edge rows move in plane and in height relative to the interior, and tilt (their KC
normals with them), so every rigid translation samples the edge at a registry, height and normal unlike the
interior's.  This module adds, per unit length of each free edge e at lateral position eta_e = -b/2 or +b/2, an
energy gamma_e evaluated at the edge's registry ``u_e = (u - eta_e phi, v, w)`` (an in-plane rotation phi = v' moves
the two edges' registries in opposite directions, as it does the interface's width points).  Two forms, which add
(docs/edges/README.md has the measurements that chose them):

* **Harmonic edge energy** (:class:`EdgeHarmonics`, the fitted form), on the lattice harmonics of the bulk potential,
  substrate frame, u_AA = (0, a)::

      gamma(u, w) = c4 s^4 + c10 s^10 + sum_m [alpha_m cos G_m.(u - u_AA) + beta_m sin G_m.(u - u_AA)] U1(w) / U1(0)

  s = z0 / (z0 + w) (the powers of Eq 2, so that gamma -> 0 as the edge lifts off), G_m one of each +-G pair of the
  first shells, U1 the bulk's first-shell radial function (Eq 4) for every shell: the edge's corrugation decays with
  height as the bulk's does, and the higher shells' own radial functions cannot serve as a shape (the second one
  changes sign near z0, continuum.potential, so W_2(w) / W_2(0) is ill-posed).  The sine terms are what the
  bulk's C3v symmetry about AB forbids and an edge allows: a phase shift of the well, which moves the ribbon's rest
  registry off AB.  Each edge gets half of the fitted function (rigid translations measure only the sum).
* **Offset strips** (:class:`EdgeStrip`): ``l [e(u + d) - e(u)]``, ``e = U + sigma Ũ``, a row of carbons (l its
  carbons per nm times A0) displaced by d from the interior, of one sublattice (sigma = +1 over hexagon centres at the
  start stacking, -1 over substrate atoms, 0 both; Ũ :func:`continuum.potential.sublattice_asymmetry`).  For flat
  rigid layers this is exact: it gives the energy of a measured relaxed shape without any fitted number.

Rigid translation: the energy is L sum_e gamma_e(u), a correction to the interface stiffness L gamma'' against the
bulk's b L k, so its relative size falls as 1/b.  :class:`EdgeTerm` evaluates it per element (Gauss points along the
element at each edge): energy, local gradient (e, 6) and Hessian (e, 6, 6) over the element's dofs (u_i, v_i, w_i,
u_j, v_j, w_j), the layout of the interface term of :mod:`continuum.ribbon.model`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..errors import ParameterError
from ..potential import InterfacePotential, shell_radials, star_vectors


@dataclass(frozen=True)
class EdgeStrip:
    """One strip of a free edge: ``l [e(u + d) - e(u)]``, ``e = U + sublattice Ũ``, per unit length of the edge.

    side : -1 for the edge at eta = -b/2 (lateral e_t = e_z x e_s), +1 for eta = +b/2
    width_nm : l, the strip's width (nm)
    offset_nm : d = (axial, lateral, normal) offset of the strip's registry and height from the ribbon's (nm)
    sublattice : +1 (the carbons over hexagon centres at the start stacking), -1 (over substrate atoms), 0 (both, equally)
    """

    side: int
    width_nm: float
    offset_nm: tuple[float, float, float]
    sublattice: float = 0.0

    def __post_init__(self):
        if self.side not in (-1, 1):
            raise ParameterError(f"[edges] side = {self.side!r}: allowed -1, +1")
        if not np.isfinite(self.width_nm):
            raise ParameterError(f"[edges] width_nm = {self.width_nm!r}: must be finite")
        off = tuple(float(v) for v in self.offset_nm)
        if len(off) != 3 or not all(np.isfinite(off)):
            raise ParameterError(f"[edges] offset_nm = {self.offset_nm!r}: must be three finite numbers")
        object.__setattr__(self, "offset_nm", off)
        if not (np.isfinite(self.sublattice) and -1.0 <= self.sublattice <= 1.0):
            raise ParameterError(f"[edges] sublattice = {self.sublattice!r}: must be in [-1, 1]")


@dataclass(frozen=True)
class EdgeHarmonics:
    """The harmonic edge energy of both edges together, per unit length (eV/nm; see the module docstring).

    shells : how many reciprocal-lattice shells; cos_eV_per_nm, sin_eV_per_nm : alpha_m, beta_m, one per vector of
    :func:`continuum.potential.star_vectors` (shells) in its order; s4_eV_per_nm, s10_eV_per_nm : c4, c10.
    """

    shells: int
    cos_eV_per_nm: tuple[float, ...]
    sin_eV_per_nm: tuple[float, ...]
    s4_eV_per_nm: float = 0.0
    s10_eV_per_nm: float = 0.0

    def __post_init__(self):
        if not (isinstance(self.shells, int) and self.shells >= 1):
            raise ParameterError(f"[edges] shells = {self.shells!r}: must be an integer >= 1")
        m = len(star_vectors(self.shells)[0])
        for name in ("cos_eV_per_nm", "sin_eV_per_nm"):
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != m or not all(np.isfinite(v)):
                raise ParameterError(f"[edges] {name}: must be {m} finite numbers for {self.shells} shells")
            object.__setattr__(self, name, v)

    def evaluate(self, u_sub: np.ndarray, p, order: int = 2):
        """(gamma, grad, hess) at substrate-frame points u_sub (..., 3), eV/nm (shapes as the potential's)."""
        Gs, shell = star_vectors(self.shells, p.bond_nm)
        u = np.asarray(u_sub, float)
        uz = u[..., 2]
        z0 = p.z0_nm
        s = z0 / (z0 + uz)
        W, dW, d2W = shell_radials(uz, p, order)
        W0 = shell_radials(np.zeros(1), p, 0)[0][0, 0]
        r = np.repeat((W[..., 0] / W0)[..., None], shell.size, axis=-1)       # U1(w) / U1(0) for every vector
        dr = None if dW is None else np.repeat((dW[..., 0] / W0)[..., None], shell.size, axis=-1)
        ph = u[..., 0:1] * Gs[:, 0] + (u[..., 1:2] - p.bond_nm) * Gs[:, 1]
        al, be = np.asarray(self.cos_eV_per_nm), np.asarray(self.sin_eV_per_nm)
        c, sn = np.cos(ph), np.sin(ph)
        A = al * c + be * sn                        # (..., M)
        c4, c10 = self.s4_eV_per_nm, self.s10_eV_per_nm
        E = c4 * s**4 + c10 * s**10 + np.einsum("...m,...m->...", A, r)
        if order < 1:
            return E, None, None
        B = -al * sn + be * c                       # dA/dphi
        g = np.empty(u.shape)
        g[..., 0] = (B * r) @ Gs[:, 0]
        g[..., 1] = (B * r) @ Gs[:, 1]
        g[..., 2] = -(4.0 * c4 * s**5 + 10.0 * c10 * s**11) / z0 + np.einsum("...m,...m->...", A, dr)
        if order < 2:
            return E, g, None
        d2r = np.repeat((d2W[..., 0] / W0)[..., None], shell.size, axis=-1)
        gx, gy = Gs[:, 0], Gs[:, 1]
        Ar = A * r
        H = np.empty(u.shape + (3,))
        H[..., 0, 0] = -Ar @ (gx * gx)
        H[..., 1, 1] = -Ar @ (gy * gy)
        H[..., 0, 1] = H[..., 1, 0] = -Ar @ (gx * gy)
        H[..., 0, 2] = H[..., 2, 0] = (B * dr) @ gx
        H[..., 1, 2] = H[..., 2, 1] = (B * dr) @ gy
        H[..., 2, 2] = (20.0 * c4 * s**6 + 110.0 * c10 * s**12) / z0**2 + np.einsum("...m,...m->...", A, d2r)
        return E, g, H


@dataclass(frozen=True)
class EdgeParams:
    """The edge terms of a ribbon (both edges); ``source`` says where the numbers come from."""

    strips: tuple[EdgeStrip, ...] = ()
    harmonics: EdgeHarmonics | None = None
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "strips", tuple(self.strips))
        if not self.strips and self.harmonics is None:
            raise ParameterError("[edges] neither strips nor harmonics (leave edges unset for no edge term)")


class EdgeTerm:
    """Per-element energy, gradient and Hessian of :class:`EdgeParams` on a rod mesh.

    h : (e,) element lengths (nm); width_nm : b; N1, N2, wg : the interface's Gauss points along an element (shape
    functions and weights summing to 1); pot : the bulk potential in the ribbon frame.  Each *line* is one function
    evaluated along one edge: a strip, or half the harmonic energy at each edge.
    """

    def __init__(self, params: EdgeParams, h: np.ndarray, width_nm: float, N1, N2, wg, pot: InterfacePotential):
        self.params = params
        self.pot = pot
        self.h = np.asarray(h, float)
        self.N1, self.N2 = np.asarray(N1, float), np.asarray(N2, float)
        self.W = self.h[:, None] * np.asarray(wg, float)[None, :]       # (e, g) nm of edge per point
        sides = [s.side for s in params.strips] + ([-1, 1] if params.harmonics is not None else [])
        self.eta = 0.5 * width_nm * np.array(sides, float)
        self.n_strips = len(params.strips)
        self.l = np.array([s.width_nm for s in params.strips])
        self.d = np.array([s.offset_nm for s in params.strips]).reshape(-1, 3)
        self.sig = np.array([float(s.sublattice) for s in params.strips])
        self.has_sublattice = bool(np.any(self.sig != 0.0))
        # dP/dq (e, g, m, 3, 6): P = N1 Q_i + N2 Q_j, axial - eta (v_j - v_i) / h
        e, g, m = self.h.size, self.N1.size, self.eta.size
        J = np.zeros((e, g, m, 3, 6))
        for c in range(3):
            J[:, :, :, c, c] = self.N1[None, :, None]
            J[:, :, :, c, 3 + c] = self.N2[None, :, None]
        c = self.eta[None, None, :] / self.h[:, None, None]             # (e, 1, m)
        J[:, :, :, 0, 1] += c
        J[:, :, :, 0, 4] -= c
        self.J = J

    def points(self, Q: np.ndarray) -> np.ndarray:
        """The ribbon's displacement at each line's points (e, g, m, 3), before the strips' offsets."""
        Qi, Qj = Q[:-1], Q[1:]
        P = self.N1[None, :, None, None] * Qi[:, None, None, :] + self.N2[None, :, None, None] * Qj[:, None, None, :]
        P = np.broadcast_to(P, (Qi.shape[0], self.N1.size, self.eta.size, 3)).copy()
        phi = (Qj[:, 1] - Qi[:, 1]) / self.h
        P[..., 0] -= self.eta[None, None, :] * phi[:, None, None]
        return P

    def _site(self, P, order):
        """e_m = U + sigma_m Ũ at points P (e, g, m, 3), with its gradient and Hessian."""
        U, g, H = self.pot.evaluate(P, order)
        if not self.has_sublattice:
            return U, g, H
        V, gv, Hv = self.pot.evaluate_asymmetry(P, order)
        s = self.sig
        return (U + s * V, None if g is None else g + s[:, None] * gv,
                None if H is None else H + s[:, None, None] * Hv)

    def _strips(self, P, order):
        """l [e(P + d) - e(P)] per strip line: (F, gF, HF) per unit edge length."""
        U1, g1, H1 = self._site(P + self.d[None, None], order)
        U0, g0, H0 = self._site(P, order)
        lg = self.l[:, None]
        return (self.l * (U1 - U0), None if order < 1 else lg * (g1 - g0),
                None if order < 2 else lg[..., None] * (H1 - H0))

    def _harmonic(self, P, order):
        """Half the harmonic edge energy at each edge line, ribbon frame."""
        R = self.pot.R
        F, g, H = self.params.harmonics.evaluate(P @ R.T, self.pot.params, order)
        return (0.5 * F, None if g is None else 0.5 * (g @ R),
                None if H is None else 0.5 * np.matmul(np.matmul(R.T, H), R))

    def evaluate(self, Q: np.ndarray, order: int):
        """(E, g (e, 6), H (e, 6, 6)) of the edge terms at the nodal displacements Q (n, 3)."""
        P = self.points(Q)
        k = self.n_strips
        parts = []
        if k:
            parts.append(self._strips(P[:, :, :k], order))
        if self.params.harmonics is not None:
            parts.append(self._harmonic(P[:, :, k:], order))
        F = np.concatenate([p[0] for p in parts], axis=2)                # (e, g, m)
        E = float(np.sum(self.W[:, :, None] * F))
        if order == 0:
            return E, None, None
        gF = self.W[:, :, None, None] * np.concatenate([p[1] for p in parts], axis=2)
        g = np.einsum("egmc,egmca->ea", gF, self.J)
        if order == 1:
            return E, g, None
        HF = self.W[:, :, None, None, None] * np.concatenate([p[2] for p in parts], axis=2)
        H = np.einsum("egmca,egmcd,egmdb->eab", self.J, HF, self.J)
        return E, g, H


def energy_per_length(params: EdgeParams, pot: InterfacePotential, u: np.ndarray) -> np.ndarray:
    """Both edges' energy per unit length (eV/nm) of a rigid ribbon at registries u (..., 3), ribbon frame."""
    u = np.asarray(u, float)
    out = np.zeros(u.shape[:-1])
    for s in params.strips:
        def e(x, sig=s.sublattice):
            return pot.energy(x) + (sig * pot.evaluate_asymmetry(x, 0)[0] if sig else 0.0)
        out = out + s.width_nm * (e(u + np.asarray(s.offset_nm)) - e(u))
    if params.harmonics is not None:
        out = out + params.harmonics.evaluate(u @ pot.R.T, pot.params, 0)[0]
    return out


def rest_registry(params: EdgeParams, pot: InterfacePotential, width_nm: float) -> np.ndarray:
    """Where the edges move a rigid ribbon's rest (3,) nm, ribbon frame: the minimum near AB of b U(u) + gamma(u)
    per unit length less that of b U(u) alone (the edge-free rest, AB in plane).  The MD ribbon relaxes to its edges'
    rest before it is loaded (validation's LAMMPS start), so an edged rod starts there (``RibbonSpec.registry_nm``);
    for the bundled zigzag fit at b = 1.065 nm it is (0, +7.5, -0.4) pm (docs/edges/README.md: MD 7.8 pm)."""
    def rest(with_edges):
        def f(q_pm):
            u = 1e-3 * np.asarray(q_pm)
            e = width_nm * float(pot.energy(u))
            return 1e3 * (e + (float(energy_per_length(params, pot, u)) if with_edges else 0.0))
        return minimize(f, np.zeros(3), method="BFGS", options={"gtol": 1e-9}).x * 1e-3
    return rest(True) - rest(False)
