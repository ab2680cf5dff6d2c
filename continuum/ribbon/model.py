"""The discrete energy of a narrow ribbon on the periodic interface (Secs. 2, 4), its gradient and banded Hessian.

The ribbon (length L, width b << L) is a 1D structure along its axis s in [0, L]
(s = 0 the tail, s = L the pulled end) with up to three nodal displacement
fields in the ribbon frame: axial u, lateral v, normal w.

Energy, all in eV (lengths nm), ``E(q) = E_stretch + E_bend + E_inplane + E_interface``:

* **Axial-normal plane, exact for large rotations** (a discrete elastica): node i
  sits at ``X_i = (s_i + u_i, w_i)``; segment e (nodes i, i+1) has length ``r_e``
  and stretch ``r_e / h_e - 1``; ``E_stretch = sum 1/2 Et b h_e (r_e/h_e - 1)^2``.
  The turning angle between consecutive segments ``theta_i = atan2(d1 x d2, d1 . d2)``
  is the discrete curvature times the dual length ``hbar_i``:
  ``E_bend = sum 1/2 D b theta_i^2 / hbar_i``.  A 90-degree peel (detached part
  vertical) is just a chain whose segments turned by 90 degrees.
* **In-plane bending** of the lateral deflection (Sec. 5.2.2, snake-like sliding),
  small rotations: ``phi_e = (v_{i+1} - v_i) / h_e``,
  ``E_inplane = sum 1/2 (Et b^3 / 12) (phi_e - phi_{e-1})^2 / hbar_i``.  The lateral
  deflection does not enter the stretch (``v'^2 / 2 ~ 1e-4`` is far below the
  soliton strains of ~1e-2, an approximation the paper's shells do not make).
* **Interface**: ``b * int U(u - eta phi, v, w) ds d(eta)`` with U of Eqs (1)-(4)
  (``InterfacePotential``, ribbon frame) at Gauss points along each element
  (linear interpolation of u, v, w) and across the width: a point at lateral
  offset eta of a ribbon rotated in plane by phi = v' has the extra axial
  displacement -eta phi, so the registry changes across the width.  One point
  across the width when there is no lateral field (phi = 0).  U is evaluated
  at the material point's displacement relative to the substrate; in the
  detached part U -> 0, so how U is sampled there is immaterial.
* **Edges** (only when ``RibbonSpec.edges`` is given): per unit length of each long edge, the strips of
  :mod:`continuum.ribbon.edges` at the edge's registry (u -+ b/2 phi, v, w); without them the ribbon is the
  paper's, edge-free (Sec. 2), and every number is as before.

Unknowns.  Full nodal vector ``Q`` of shape (n, 3); a field that is not in
``fields`` is zero (a ``fixed`` constraint), and the pulled end's ``prescribed``
components take the grip's values.  The reduced vector ``q`` holds the rest,
node-major (node 0 fields, node 1 fields, ...) so that the Hessian is banded with
half-bandwidth <= 3 * n_fields - 1.

Energies are relative to the flat AB start (Q = 0).  The reaction (force the grip
applies to the ribbon, eV/nm) is dE/dQ at the prescribed end components.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..parameters import InterfaceParams, MaterialParams
from ..potential import InterfacePotential
from .edges import EdgeParams, EdgeTerm

FIELDS = ("axial", "lateral", "normal")
_COMP = {"axial": 0, "lateral": 1, "normal": 2}


@dataclass(frozen=True)
class RibbonSpec:
    """What a ribbon model is: geometry, materials, fields, mesh, which end components the grip holds.

    nodes_nm   : (n,) increasing node positions from 0 to length_nm
    fields     : subset of ("axial", "lateral", "normal") that are unknowns (others fixed at 0)
    prescribed : end components held by the grip (their values are given per evaluation)
    grip_clamps_rotation : the grip holds the in-plane rotation of the pulled end (v' = 0 over the last
                 element: the lateral displacements of the last two nodes are one unknown, or both take the
                 grip's value when the grip holds the lateral motion).  This is the boundary condition of the
                 paper's shells, whose end edge is displaced as a whole (every edge node gets the same axial
                 displacement, so the edge cannot rotate in plane), and of the MD grip, a rigid group of atoms.
                 A free end rotation lets the armchair ribbon leave the straight path earlier: its
                 unconstrained peak drops from 0.457 to 0.411 F_y^max (paper: 0.458).  See
                 ``plan.grip_clamps_rotation_for`` for which loading modes use it.
    grip_nm    : length of a rigid, flat grip segment at the pulled end (0: the grip holds the end node only).
                 Every node within ``grip_nm`` of the end translates with the end node (no stretch, no bending,
                 no rotation inside it), as the MD grip does: a rigid patch of the atoms within ``grip_nm`` of the
                 end.  For a peel this clamps the end's slope, which changes the physics: a semi-infinite
                 elastica on the linearised foundation (Eq 12) with a guided end and a rigid flat segment of length
                 g has K_z = k_z b (g + lambda_z), against Eq 14's 1/2 k_z lambda_z b for the free end.
    """

    length_nm: float
    width_nm: float
    nodes_nm: np.ndarray
    angle_deg: float = 0.0
    fields: tuple[str, ...] = FIELDS
    prescribed: tuple[str, ...] = ("axial",)
    material: MaterialParams = field(default_factory=MaterialParams)
    interface: InterfaceParams = field(default_factory=InterfaceParams)
    gauss_axis: int = 2
    gauss_width: int | None = None  # None: 3 with a lateral field, else 1
    grip_clamps_rotation: bool = True
    grip_nm: float = 0.0
    edges: EdgeParams | None = None  # None: the paper's edge-free ribbon; else the edge strips of continuum.ribbon.edges
    #: the substrate registry (axial, lateral, normal; nm) of the undisplaced ribbon (Q = 0): the interface and edge
    #: terms see Q + registry_nm.  (0, 0, 0): the flat AB start.  An edged ribbon rests off AB
    #: (continuum.ribbon.edges.rest_registry); starting it there is how a fixed field holds its rest value
    registry_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        nodes = np.asarray(self.nodes_nm, dtype=float)
        object.__setattr__(self, "nodes_nm", nodes)
        if not (self.length_nm > 0):
            raise ParameterError(f"length_nm = {self.length_nm!r}: must be > 0")
        if not (self.width_nm > 0):
            raise ParameterError(f"width_nm = {self.width_nm!r}: must be > 0")
        if not (self.grip_nm >= 0 and np.isfinite(self.grip_nm)):
            raise ParameterError(f"[continuum] grip_nm = {self.grip_nm!r}: must be >= 0")
        if nodes.ndim != 1 or nodes.size < 3 or np.any(np.diff(nodes) <= 0):
            raise ParameterError("nodes_nm: must be an increasing array of >= 3 positions")
        if abs(nodes[0]) > 1e-12 or abs(nodes[-1] - self.length_nm) > 1e-9 * self.length_nm:
            raise ParameterError("nodes_nm: must run from 0 to length_nm")
        for name, group in (("fields", self.fields), ("prescribed", self.prescribed)):
            bad = [f for f in group if f not in FIELDS]
            if bad:
                raise ParameterError(f"{name} = {group!r}: allowed {', '.join(FIELDS)}")
        if not self.fields:
            raise ParameterError("fields: at least one field is needed")
        if self.gauss_axis not in (1, 2, 3, 4):
            raise ParameterError(f"gauss_axis = {self.gauss_axis!r}: allowed 1..4")
        gw = self.gauss_width if self.gauss_width is not None else (3 if "lateral" in self.fields else 1)
        if gw not in (1, 2, 3, 4):
            raise ParameterError(f"gauss_width = {gw!r}: allowed 1..4")
        object.__setattr__(self, "gauss_width", gw)
        reg = tuple(float(x) for x in self.registry_nm)
        if len(reg) != 3 or not all(np.isfinite(reg)):
            raise ParameterError(f"registry_nm = {self.registry_nm!r}: must be three finite numbers")
        object.__setattr__(self, "registry_nm", reg)

    @property
    def n_nodes(self) -> int:
        return self.nodes_nm.size


def _band_pairs(r: np.ndarray, bw: int, nred: int):
    """Flat indices into the (bw+1, nred) upper band storage for local pairs (a, b) with r_a <= r_b.

    r : (m, k) reduced indices (-1 = not an unknown).  Returns (mask (m,k,k), flat)."""
    ri, rj = r[:, :, None], r[:, None, :]
    ok = (ri >= 0) & (rj >= 0) & (ri <= rj)
    flat = ((bw + ri - rj) * nred + rj)[ok]
    return ok, flat


def scatter_gradient(pieces: dict, terms, gsel: dict, gidx: np.ndarray, n_dofs: int, n_full: int):
    """The reduced gradient (n_dofs,) and the full one (n_full,) from each term's local gradients.

    pieces[name] = (E, g_local (m, k), H_local); terms = [(name, full indices (m, k))]; gsel[name] (m, k) marks the
    local entries that are unknowns, gidx their reduced indices in the order of ``terms``.  The full gradient is what
    the grip's reaction sums over the dofs it holds.
    """
    names = [nm for nm, _ in terms]
    g = np.bincount(gidx, weights=np.concatenate([pieces[nm][1][gsel[nm]] for nm in names]), minlength=n_dofs)
    gfull = np.bincount(np.concatenate([idx.ravel() for _, idx in terms]),
                        weights=np.concatenate([pieces[nm][1].ravel() for nm in names]), minlength=n_full)
    return g, gfull


class RibbonModel:
    """The discrete energy ``E(q; end)`` with analytic gradient and banded Hessian.

    ``end`` is a length-3 array (axial, lateral, normal) of the grip's values for
    the prescribed end components (the other entries are ignored).
    """

    def __init__(self, spec: RibbonSpec):
        self.spec = spec
        s = spec.nodes_nm
        n = s.size
        self.n_nodes = n
        self.h = np.diff(s)  # (n-1,)
        self.hbar = 0.5 * (self.h[:-1] + self.h[1:])  # (n-2,) dual lengths at interior nodes
        mp, ip, b = spec.material, spec.interface, spec.width_nm
        self.EA = mp.youngs_2d_eV_per_nm2 * b
        self.EI_in = mp.youngs_2d_eV_per_nm2 * b**3 / 12.0
        self.DB = mp.bending_eV * b
        self.pot = InterfacePotential(ip, spec.angle_deg)
        self.has = {f: (f in spec.fields) for f in FIELDS}

        # full -> reduced index map.  ``owner`` maps every full dof to the dof whose value it takes: itself,
        # except the dofs the grip carries along with the end node: the lateral of node n-2 when the grip clamps
        # the end rotation, and every component of the nodes inside a rigid grip segment (``grip_nm``).
        free = np.zeros((n, 3), dtype=bool)
        for f in spec.fields:
            free[:, _COMP[f]] = True
        self.pres_comp = np.array(sorted(_COMP[f] for f in spec.prescribed), dtype=int)
        free[n - 1, self.pres_comp] = False
        owner = np.arange(3 * n)
        self.grip_nodes = np.flatnonzero(s[:-1] >= spec.length_nm - spec.grip_nm - 1e-9 * spec.length_nm) \
            if spec.grip_nm > 0 else np.zeros(0, dtype=int)
        if self.grip_nodes.size >= n - 1:
            raise ParameterError(f"[continuum] grip_nm = {spec.grip_nm!r}: the grip would hold the whole ribbon; "
                                 f"must be < length_nm")
        for i in self.grip_nodes:  # a rigid, flat segment: translates with the end node, cannot stretch or turn
            owner[3 * i:3 * i + 3] = 3 * (n - 1) + np.arange(3)
            free[i, :] = False
        if self.grip_nodes.size:
            # The curvature jumps at the junction with the rigid segment (the grip carries the moment there).  The
            # junction node's dual cell is only its half element on the flexible side: with the usual average of
            # both sides the turning energy is spread into the rigid part and the stiffness errs by O(h)
            # (k_z h / 2 in the guided-end peel stiffness) instead of O(h^2).
            j = int(self.grip_nodes[0])
            self.hbar = self.hbar.copy()
            self.hbar[j - 1] = 0.5 * self.h[j - 1]
        self._tied = bool(spec.grip_clamps_rotation and self.has["lateral"] and self.grip_nodes.size == 0)
        if self._tied:
            owner[3 * (n - 2) + 1] = 3 * (n - 1) + 1
            free[n - 2, 1] = False
        self._owner = owner
        # full dofs that move with the end node, per end component (the grip's reaction sums their gradients)
        self._grip_full = [np.flatnonzero(owner == 3 * (n - 1) + c) for c in range(3)]
        self.free_full = free  # the independent unknowns
        indep = -np.ones(3 * n, dtype=int)
        indep[free.ravel()] = np.arange(int(free.sum()))
        red = indep[owner]
        self.red = red
        self.n_dofs = int(free.sum())
        if self.n_dofs == 0:
            raise ParameterError("the ribbon has no unknowns (every field fixed)")

        # --- local dof index tables (full indices 3*node + comp) ---
        i = np.arange(n - 1)
        self._seg_idx = np.stack([3 * i, 3 * i + 2, 3 * i + 3, 3 * i + 5], axis=1)  # (u_i, w_i, u_j, w_j)
        c = np.arange(1, n - 1)
        self._turn_idx = np.stack([3 * (c - 1), 3 * (c - 1) + 2, 3 * c, 3 * c + 2, 3 * (c + 1), 3 * (c + 1) + 2], axis=1)
        self._inpl_idx = np.stack([3 * (c - 1) + 1, 3 * c + 1, 3 * (c + 1) + 1], axis=1)
        self._el_idx = np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * i + 3, 3 * i + 4, 3 * i + 5], axis=1)

        self.use_elastica = True  # axial stretch always; bending only matters with a normal field
        self.use_bend = self.has["normal"] or "normal" in spec.prescribed
        self.use_inplane = self.has["lateral"]

        # Gauss points: along each element (xg in [0,1], weights wg sum 1) and across the width (eta, we sum 1)
        xg, wg = np.polynomial.legendre.leggauss(spec.gauss_axis)
        self.N2 = 0.5 * (xg + 1.0)  # (g,)
        self.N1 = 1.0 - self.N2
        self.wg = 0.5 * wg
        xk, wk = np.polynomial.legendre.leggauss(spec.gauss_width) if spec.gauss_width > 1 else (np.zeros(1), np.full(1, 2.0))
        self.eta = 0.5 * b * xk  # (k,)
        self.wk = 0.5 * wk
        # quadrature weights (e, g, k) in nm^2 (integrate over ds * d eta)
        self.W = self.h[:, None, None] * self.wg[None, :, None] * self.wk[None, None, :] * b

        # --- scatter tables into the reduced gradient and band ---
        terms = [("seg", self._seg_idx)]
        if self.use_bend:
            terms.append(("turn", self._turn_idx))
        if self.use_inplane:
            terms.append(("inpl", self._inpl_idx))
        terms.append(("el", self._el_idx))
        self.edge_term = None
        if spec.edges is not None:
            self.edge_term = EdgeTerm(spec.edges, self.h, b, self.N1, self.N2, self.wg, self.pot)
            terms.append(("edge", self._el_idx))
        self._terms = terms
        bw = 0
        for _, idx in terms:
            r = red[idx]
            r = r[(r >= 0).any(axis=1)]      # rows whose dofs are all tied (a fixed field) couple nothing
            if r.size:
                hi = np.where(r >= 0, r, -1).max(axis=1)
                lo = np.where(r >= 0, r, np.iinfo(r.dtype).max).min(axis=1)
                bw = max(bw, int((hi - lo).max()))
        self.bw = bw
        gsel, gidx, hsel, hflat = {}, [], {}, []
        for name, idx in terms:
            r = red[idx]
            gsel[name] = r >= 0
            gidx.append(r[r >= 0])
            ok, flat = _band_pairs(r, bw, self.n_dofs)
            hsel[name] = ok
            hflat.append(flat)
        self._gsel, self._hsel = gsel, hsel
        self._gidx = np.concatenate(gidx)
        self._hflat = np.concatenate(hflat)

        # constant in-plane bending matrices (m, 3, 3)
        if self.use_inplane:
            h1, h2 = self.h[:-1], self.h[1:]
            J = np.stack([1.0 / h1, -1.0 / h1 - 1.0 / h2, 1.0 / h2], axis=1)
            self._inpl_K = (self.EI_in / self.hbar)[:, None, None] * J[:, :, None] * J[:, None, :]

        self._registry = np.array(spec.registry_nm) if any(spec.registry_nm) else None
        self.E_ref = 0.0
        self.E_ref = self._energy_full(np.zeros((n, 3)))

    # ------------------------------------------------------------------ vectors
    def full(self, q: np.ndarray, end) -> np.ndarray:
        """Q (n, 3) from the reduced q (n_dofs,) and the grip values ``end`` (3,)."""
        Q = np.zeros(3 * self.n_nodes)
        known = self.red >= 0
        Q[known] = np.asarray(q, dtype=float)[self.red[known]]
        Q[3 * (self.n_nodes - 1) + self.pres_comp] = np.asarray(end, dtype=float)[self.pres_comp]
        # the dofs the grip carries (the clamped end rotation, a rigid grip segment) take their owner's value
        return Q[self._owner].reshape(self.n_nodes, 3)

    def reduce(self, Q: np.ndarray) -> np.ndarray:
        return np.asarray(Q, dtype=float).reshape(-1)[self.free_full.ravel()]

    # ------------------------------------------------------------------ pieces
    def _seg(self, Q, order):
        d = np.stack([self.h + Q[1:, 0] - Q[:-1, 0], Q[1:, 2] - Q[:-1, 2]], axis=1)  # (e, 2)
        r = np.sqrt(np.einsum("ei,ei->e", d, d))
        strain = r / self.h - 1.0
        E = 0.5 * self.EA * np.sum(self.h * strain**2)
        if order == 0:
            return E, None, None
        t = self.EA * strain  # axial force
        gd = (t / r)[:, None] * d  # dE/dd (e, 2)
        g = np.concatenate([-gd, gd], axis=1)  # (u_i, w_i, u_j, w_j)
        if order == 1:
            return E, g, None
        nn = d[:, :, None] * d[:, None, :] / (r**2)[:, None, None]
        I2 = np.eye(2)[None]
        Hd = (self.EA / self.h)[:, None, None] * nn + (t / r)[:, None, None] * (I2 - nn)
        H = np.empty((d.shape[0], 4, 4))
        H[:, :2, :2] = Hd; H[:, 2:, 2:] = Hd; H[:, :2, 2:] = -Hd; H[:, 2:, :2] = -Hd
        return E, g, H

    @staticmethod
    def _angle_derivs(d):
        """Gradient (m,2) and Hessian (m,2,2) of alpha = atan2(dz, dx) w.r.t. d = (dx, dz)."""
        dx, dz = d[:, 0], d[:, 1]
        r2 = dx * dx + dz * dz
        ga = np.stack([-dz / r2, dx / r2], axis=1)
        r4 = r2 * r2
        Ha = np.empty((d.shape[0], 2, 2))
        Ha[:, 0, 0] = 2 * dx * dz / r4
        Ha[:, 1, 1] = -2 * dx * dz / r4
        Ha[:, 0, 1] = Ha[:, 1, 0] = (dz * dz - dx * dx) / r4
        return ga, Ha

    def _turn(self, Q, order):
        X = np.stack([self.spec.nodes_nm + Q[:, 0], Q[:, 2]], axis=1)  # (n, 2)
        d = np.diff(X, axis=0)  # (e, 2)
        d1, d2 = d[:-1], d[1:]
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        dot = np.einsum("mi,mi->m", d1, d2)
        theta = np.arctan2(cross, dot)
        c = self.DB / self.hbar
        E = 0.5 * np.sum(c * theta**2)
        if order == 0:
            return E, None, None
        g1, H1 = self._angle_derivs(d1)
        g2, H2 = self._angle_derivs(d2)
        J = np.concatenate([g1, -g1 - g2, g2], axis=1)  # dtheta / d(u,w of 3 nodes), (m, 6)
        g = (c * theta)[:, None] * J
        if order == 1:
            return E, g, None
        H = c[:, None, None] * J[:, :, None] * J[:, None, :]
        # d2theta: -H1 on d1 = X_i - X_{i-1}, +H2 on d2 = X_{i+1} - X_i
        ct = (c * theta)[:, None, None]
        A = -H1 * ct
        Bm = H2 * ct
        # P1 = [-I, I, 0], P2 = [0, -I, I]
        H[:, 0:2, 0:2] += A; H[:, 0:2, 2:4] -= A; H[:, 2:4, 0:2] -= A; H[:, 2:4, 2:4] += A
        H[:, 2:4, 2:4] += Bm; H[:, 2:4, 4:6] -= Bm; H[:, 4:6, 2:4] -= Bm; H[:, 4:6, 4:6] += Bm
        return E, g, H

    def _inpl(self, Q, order):
        vloc = Q[self._inpl_idx // 3, 1]  # (m, 3)
        gv = np.einsum("mab,mb->ma", self._inpl_K, vloc)
        E = 0.5 * np.sum(gv * vloc)
        return E, (gv if order >= 1 else None), (self._inpl_K if order >= 2 else None)

    def interface_points(self, Q):
        """Displacements at the interface quadrature points, (e, g, k, 3)."""
        Qi, Qj = Q[:-1], Q[1:]
        P = self.N1[None, :, None, None] * Qi[:, None, None, :] + self.N2[None, :, None, None] * Qj[:, None, None, :]
        P = np.broadcast_to(P, (Q.shape[0] - 1, self.N1.size, self.eta.size, 3)).copy()
        if self.eta.size > 1:
            phi = (Qj[:, 1] - Qi[:, 1]) / self.h  # in-plane rotation v'
            P[..., 0] -= self.eta[None, None, :] * phi[:, None, None]
        return P

    def _potential(self, P, order):
        """U, gradient, Hessian in the ribbon frame at points P (..., 3): :meth:`InterfacePotential.evaluate`."""
        return self.pot.evaluate(P, order)

    def _iface(self, Q, order):
        P = self.interface_points(Q)
        U, gU, HU = self._potential(P, order)
        W = self.W
        E = float(np.sum(W * U))
        if order == 0:
            return E, None, None
        N1, N2 = self.N1, self.N2
        wide = self.eta.size > 1
        Wg = (W[..., None] * gU).sum(axis=2)  # (e, g, 3)
        g = np.empty((W.shape[0], 6))
        g[:, :3] = np.tensordot(N1, Wg, axes=([0], [1]))
        g[:, 3:] = np.tensordot(N2, Wg, axes=([0], [1]))
        if wide:
            c = self.eta[None, None, :] / self.h[:, None, None]  # (e, 1, k)
            t = (W * c * gU[..., 0]).sum(axis=(1, 2))
            g[:, 1] += t
            g[:, 4] -= t
        if order == 1:
            return E, g, None
        WH = (W[..., None, None] * HU).sum(axis=2)  # (e, g, 3, 3)
        Sii = np.tensordot(N1 * N1, WH, axes=([0], [1]))
        Sij = np.tensordot(N1 * N2, WH, axes=([0], [1]))
        Sjj = np.tensordot(N2 * N2, WH, axes=([0], [1]))
        H = np.empty((W.shape[0], 6, 6))
        H[:, :3, :3] = Sii
        H[:, :3, 3:] = Sij
        H[:, 3:, :3] = np.swapaxes(Sij, 1, 2)
        H[:, 3:, 3:] = Sjj
        if wide:
            c = self.eta[None, None, :] / self.h[:, None, None]
            WcH0 = (W * c)[..., None] * HU[..., :, 0]  # (e, g, k, 3)
            WcH0 = WcH0.sum(axis=2)
            S1 = [np.tensordot(N1, WcH0, axes=([0], [1])), np.tensordot(N2, WcH0, axes=([0], [1]))]  # node i, j
            S2 = (W * c * c * HU[..., 0, 0]).sum(axis=(1, 2))
            sgn = (1.0, -1.0)
            for a in range(2):
                for bb in range(2):
                    blk = H[:, 3 * a:3 * a + 3, 3 * bb:3 * bb + 3]
                    blk[:, :, 1] += sgn[bb] * S1[a]
                    blk[:, 1, :] += sgn[a] * S1[bb]
                    blk[:, 1, 1] += sgn[a] * sgn[bb] * S2
        return E, g, H

    def _pieces(self, Q, order):
        # the substrate sees the displacement from the registry of Q = 0 (added only when it is off AB, so that the
        # AB start's numbers are those of a model without the offset, bit for bit)
        Qs = Q + self._registry if self._registry is not None else Q
        out = {"seg": self._seg(Q, order), "el": self._iface(Qs, order)}
        if self.use_bend:
            out["turn"] = self._turn(Q, order)
        if self.use_inplane:
            out["inpl"] = self._inpl(Q, order)
        if self.edge_term is not None:
            out["edge"] = self.edge_term.evaluate(Qs, order)
        return out

    def _energy_full(self, Q):
        return sum(p[0] for p in self._pieces(Q, 0).values()) - self.E_ref

    # ------------------------------------------------------------------ public
    def energy(self, q, end) -> float:
        """E (eV) relative to the flat AB start."""
        return self._energy_full(self.full(q, end))

    def evaluate(self, q, end, order: int = 2):
        """(E, g, H_band, reaction) at q.

        E : float (eV); g : (n_dofs,) dE/dq (eV/nm);
        H_band : (bw+1, n_dofs) upper band storage of d2E/dq2 (scipy ``solveh_banded`` form, lower=False)
        reaction : (3,) dE/dQ at the pulled end (axial, lateral, normal), eV/nm; the force the grip applies
        on its prescribed components (and ~0 on free ones at equilibrium).
        """
        Q = self.full(q, end)
        P = self._pieces(Q, order)
        E = sum(p[0] for p in P.values()) - self.E_ref
        if order == 0:
            return E, None, None, None
        names = [nm for nm, _ in self._terms]
        g, gfull = scatter_gradient(P, self._terms, self._gsel, self._gidx, self.n_dofs, 3 * self.n_nodes)
        # reaction: the full gradient summed over the dofs that move with the end node's three components
        reaction = np.array([gfull[j].sum() for j in self._grip_full])
        if order == 1:
            return E, g, None, reaction
        hw = np.concatenate([P[nm][2][self._hsel[nm]] for nm in names])
        H = np.bincount(self._hflat, weights=hw, minlength=(self.bw + 1) * self.n_dofs)
        return E, g, H.reshape(self.bw + 1, self.n_dofs), reaction

    def hessian_dense(self, q, end) -> np.ndarray:
        """Full symmetric Hessian (n_dofs, n_dofs), for tests."""
        Hb = self.evaluate(q, end)[2]
        n, bw = self.n_dofs, self.bw
        H = np.zeros((n, n))
        for k in range(bw + 1):
            off = bw - k  # row k holds diagonal offset off (j - i = off)
            j = np.arange(off, n)
            H[j - off, j] = Hb[k, off:]
            H[j, j - off] = Hb[k, off:]
        return H

    def axial_strain(self, q, end) -> np.ndarray:
        """Nodal axial (engineering) strain (n,), averaged from the adjacent segments' stretch r_e/h_e - 1."""
        Q = self.full(q, end)
        d = np.stack([self.h + np.diff(Q[:, 0]), np.diff(Q[:, 2])], axis=1)
        e = np.sqrt(np.einsum("ei,ei->e", d, d)) / self.h - 1.0
        out = np.empty(self.n_nodes)
        out[0], out[-1] = e[0], e[-1]
        out[1:-1] = (e[:-1] * self.h[:-1] + e[1:] * self.h[1:]) / (self.h[:-1] + self.h[1:])
        return out

    def segment_angles_deg(self, q, end) -> np.ndarray:
        """Angle of each segment from the substrate in the axial-normal plane (e,), degrees."""
        Q = self.full(q, end)
        return np.degrees(np.arctan2(np.diff(Q[:, 2]), self.h + np.diff(Q[:, 0])))
