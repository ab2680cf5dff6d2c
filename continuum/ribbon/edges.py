"""The free edges of a narrow ribbon: an interface energy per unit length of each long edge, with exact derivatives.

The paper's continuum (Sec. 2: "the edge effects ... are ignored") integrates the bulk interface energy U of
Eqs (1)-(4) over the ribbon's area b x L.  An MD ribbon is that area plus two long edges whose rows of carbons relax
before any load (the H-passivated edge rows move in plane and in height relative to the ribbon's mean), so every
rigid translation samples the edge rows at a registry and height offset from the interior's.  This module adds, per
unit length of each free edge, the energy of such offset strips (docs/edges/README.md has the measurements that chose
the form)::

    gamma_e(u, v, w) = sum over the edge's strips m of  l_m [U(u + d_m) - U(u)],      u = (u - eta_e phi, v, w)

with U the bulk potential (:class:`continuum.potential.InterfacePotential`, the same harmonics and z-forms, ribbon
frame), l_m a strip width (nm; the carbons per nm of a row times A0 for a measured row), d_m = (axial, lateral,
normal) the strip's registry offset (nm), and eta_e = -b/2 or +b/2 the edge's lateral position: an in-plane rotation
phi = v' moves the registry of the two edges in opposite directions, as it does the interface's width points.  A
rigid translation then carries the energy 2 L gamma-bar(u): the correction to the ribbon's interface stiffness is
L sum l_m [k(u + d_m) - k(u)] against the bulk b L k(u), so its relative size falls as 1/b.

:class:`EdgeTerm` evaluates it per element (Gauss points along the element at each edge), energy, local gradient
(e, 6) and Hessian (e, 6, 6) over the element's dofs (u_i, v_i, w_i, u_j, v_j, w_j), the layout of the interface term
of :mod:`continuum.ribbon.model`, so the model scatters it with the same tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..potential import InterfacePotential


@dataclass(frozen=True)
class EdgeStrip:
    """One strip of a free edge: ``l [U(u + d) - U(u)]`` per unit length of the edge.

    side : -1 for the edge at eta = -b/2 (lateral e_t = e_z x e_s), +1 for eta = +b/2
    width_nm : l, the strip's width (nm)
    offset_nm : d = (axial, lateral, normal) offset of the strip's registry and height from the ribbon's (nm)
    """

    side: int
    width_nm: float
    offset_nm: tuple[float, float, float]

    def __post_init__(self):
        if self.side not in (-1, 1):
            raise ParameterError(f"[edges] side = {self.side!r}: allowed -1, +1")
        if not np.isfinite(self.width_nm):
            raise ParameterError(f"[edges] width_nm = {self.width_nm!r}: must be finite")
        off = tuple(float(v) for v in self.offset_nm)
        if len(off) != 3 or not all(np.isfinite(off)):
            raise ParameterError(f"[edges] offset_nm = {self.offset_nm!r}: must be three finite numbers")
        object.__setattr__(self, "offset_nm", off)


@dataclass(frozen=True)
class EdgeParams:
    """The edge strips of a ribbon (both edges); ``source`` says where the numbers come from."""

    strips: tuple[EdgeStrip, ...]
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "strips", tuple(self.strips))
        if not self.strips:
            raise ParameterError("[edges] strips: at least one strip (leave edges unset for no edge term)")


class EdgeTerm:
    """Per-element energy, gradient and Hessian of the edge strips of :class:`EdgeParams` on a rod mesh.

    h : (e,) element lengths (nm); width_nm : b; N1, N2, wg : the interface's Gauss points along an element (shape
    functions and weights summing to 1); pot : the bulk potential in the ribbon frame.
    """

    def __init__(self, params: EdgeParams, h: np.ndarray, width_nm: float, N1, N2, wg, pot: InterfacePotential):
        self.params = params
        self.pot = pot
        self.h = np.asarray(h, float)
        self.N1, self.N2 = np.asarray(N1, float), np.asarray(N2, float)
        self.W = self.h[:, None] * np.asarray(wg, float)[None, :]       # (e, g) nm of edge per point
        self.eta = np.array([0.5 * width_nm * s.side for s in params.strips])
        self.l = np.array([s.width_nm for s in params.strips])
        self.d = np.array([s.offset_nm for s in params.strips])         # (m, 3)
        # dP/dq (e, g, m, 3, 6): P = N1 Q_i + N2 Q_j, axial - eta (v_j - v_i) / h
        e, g, m = self.h.size, self.N1.size, self.l.size
        J = np.zeros((e, g, m, 3, 6))
        for c in range(3):
            J[:, :, :, c, c] = self.N1[None, :, None]
            J[:, :, :, c, 3 + c] = self.N2[None, :, None]
        c = self.eta[None, None, :] / self.h[:, None, None]             # (e, 1, m)
        J[:, :, :, 0, 1] += c
        J[:, :, :, 0, 4] -= c
        self.J = J

    def points(self, Q: np.ndarray) -> np.ndarray:
        """The ribbon's displacement at each edge point (e, g, m, 3), before the strips' offsets."""
        Qi, Qj = Q[:-1], Q[1:]
        P = self.N1[None, :, None, None] * Qi[:, None, None, :] + self.N2[None, :, None, None] * Qj[:, None, None, :]
        P = np.broadcast_to(P, (Qi.shape[0], self.N1.size, self.l.size, 3)).copy()
        phi = (Qj[:, 1] - Qi[:, 1]) / self.h
        P[..., 0] -= self.eta[None, None, :] * phi[:, None, None]
        return P

    def evaluate(self, Q: np.ndarray, order: int):
        """(E, g (e, 6), H (e, 6, 6)) of the edge strips at the nodal displacements Q (n, 3)."""
        P = self.points(Q)
        U1, g1, H1 = self.pot.evaluate(P + self.d[None, None], order)
        U0, g0, H0 = self.pot.evaluate(P, order)
        w = self.W[:, :, None] * self.l[None, None, :]                   # (e, g, m) nm^2
        E = float(np.sum(w * (U1 - U0)))
        if order == 0:
            return E, None, None
        gF = w[..., None] * (g1 - g0)                                   # (e, g, m, 3)
        g = np.einsum("egmc,egmca->ea", gF, self.J)
        if order == 1:
            return E, g, None
        HF = w[..., None, None] * (H1 - H0)
        H = np.einsum("egmca,egmcd,egmdb->eab", self.J, HF, self.J)
        return E, g, H
