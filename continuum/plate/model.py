"""Assembly: the sheet's discrete energy E(q; grip) with exact gradient and sparse (CSR) Hessian.

``E = E_membrane + E_bending + E_interface`` (eV, relative to the flat AB start), the pieces of
:mod:`.element` summed over the cells of a :class:`~.mesh.Grid`.

Unknowns.  Full nodal array Q (n_nodes, 3) = (axial u, lateral v, normal w) in the ribbon frame.  A
field that is not in ``fields`` is zero everywhere (a ``fixed`` constraint).  The grip is the pulled
edge x = L displaced as a whole (the paper's displaced edge, the MD grip's rigid group): every edge
node takes the grip's value on the prescribed components, and each other component of the edge is ONE
unknown shared by all edge nodes (the edge translates but neither rotates nor deforms; this is the
rod's clamped end rotation, ``RibbonSpec.grip_clamps_rotation``); with ``edge = "axial"`` only the axial
component is shared, the edge nodes' lateral and normal displacements are unknowns of their own (traction-free
there).  The reduced vector q holds the
independent unknowns; the Hessian is ``P^T H_full P`` with the incidence P (summed duplicates).

The reaction (force the grip applies, eV/nm) is dE/d(grip component): the full gradient summed over
the edge nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..case import PLATE_EDGES
from ..errors import ParameterError
from ..parameters import InterfaceParams, MaterialParams
from ..potential import InterfacePotential
from ..ribbon.model import scatter_gradient
from .element import Interface, Membrane, bending_stencils
from .linalg import SparseAlgebra
from .mesh import Grid

FIELDS = ("axial", "lateral", "normal")
_COMP = {"axial": 0, "lateral": 1, "normal": 2}


@dataclass(frozen=True)
class PlateSpec:
    grid: Grid
    angle_deg: float = 0.0
    fields: tuple[str, ...] = FIELDS
    prescribed: tuple[str, ...] = ("axial",)
    material: MaterialParams = field(default_factory=MaterialParams)
    interface: InterfaceParams = field(default_factory=InterfaceParams)
    gauss: int = 2
    #: "rigid": the pulled edge is displaced as a whole (one shared lateral and normal unknown: the grip of the
    #: house's rod and of the MD grip); "axial": only the axial displacement is prescribed on the edge, its
    #: nodes' lateral and normal displacements are free each (an edge that cannot rotate in plane but can shear
    #: and contract: free corners).  The paper says only that the edge is displaced (Sec. 5.2); it is silent on
    #: the edge's lateral motion.  See docs/plate/README.md for what each gives (Figs 13-14).
    edge: str = "rigid"
    #: length of the grip strip (nm): the nodes within grip_nm of the pulled edge move with it as one group (the
    #: rod's rigid grip segment ``RibbonSpec.grip_nm``, the MD grip's rigid patch); the strip holds the whole
    #: cross-sections x >= L - grip_nm of the mesh, i.e. grip_nm rounded to the nearest whole number of cells (0:
    #: the edge only; ``plan.grid_of`` sizes the cells so that the strip is whole cells)
    grip_nm: float = 0.0

    def __post_init__(self):
        for name, group in (("fields", self.fields), ("prescribed", self.prescribed)):
            bad = [f for f in group if f not in FIELDS]
            if bad:
                raise ParameterError(f"{name} = {group!r}: allowed {', '.join(FIELDS)}")
        if "axial" not in self.fields:
            raise ParameterError("fields: the plate needs the axial field")
        if self.edge not in PLATE_EDGES:
            raise ParameterError(f"edge = {self.edge!r}: allowed {', '.join(map(repr, PLATE_EDGES))}")
        if not (isinstance(self.grip_nm, (int, float)) and 0.0 <= self.grip_nm < self.grid.length_nm):
            raise ParameterError(f"grip_nm = {self.grip_nm!r}: must be >= 0 and < the sheet's length "
                                 f"({self.grid.length_nm:g} nm)")
        if self.gauss not in (1, 2, 3, 4):
            raise ParameterError(f"gauss = {self.gauss!r}: allowed 1..4")


class PlateModel:
    def __init__(self, spec: PlateSpec, algebra=SparseAlgebra):
        self.spec = spec
        g = spec.grid
        self.grid = g
        self.n_nodes = n = g.n_nodes
        mp = spec.material
        Et = mp.youngs_2d_eV_per_nm2
        self.has = {f: (f in spec.fields) for f in FIELDS}
        self.cells = g.cells()
        self.membrane = Membrane(g.hx, g.hy, Et, mp.poisson)
        self.iface = Interface(g.hx, g.hy, InterfacePotential(spec.interface, spec.angle_deg), spec.gauss)
        self.use_bend = self.has["normal"]
        if self.use_bend:
            self.bnodes, self.bK = bending_stencils(g.nx, g.ny, g.hx, g.hy, mp.bending_eV, mp.poisson)

        # full dof -> reduced index (-1: zero or prescribed)
        # the grip group: the pulled edge, and the cross-sections of the grip strip
        strip = min(int(round(spec.grip_nm / g.hx)), g.nx - 1)
        edge = np.concatenate([g.edge(i) for i in range(g.nx - strip, g.nx + 1)])
        self.edge = edge
        self.grip_cells_along = strip
        self.pres_comp = np.array(sorted(_COMP[f] for f in spec.prescribed), dtype=int)
        red = -np.ones((n, 3), dtype=int)
        k = 0
        shared = {}
        is_edge = np.zeros(n, bool); is_edge[edge] = True
        for c, f in enumerate(FIELDS):
            if not self.has[f] or c in self.pres_comp:
                continue
            shared[c] = None
        for node in range(n):
            for c in range(3):
                if not self.has[FIELDS[c]]:
                    continue
                if is_edge[node] and (spec.edge == "rigid" or c in self.pres_comp):
                    if c in self.pres_comp:
                        continue
                    if shared[c] is None:
                        shared[c] = k; k += 1
                    red[node, c] = shared[c]
                else:
                    red[node, c] = k; k += 1
        self.red = red
        self.n_dofs = k
        self.edge_dof = shared  # component -> reduced index of the edge's shared unknown
        self._fullmask = red.ravel() >= 0

        # local -> reduced tables
        cell_full = (3 * self.cells[:, :, None] + np.arange(3)[None, None, :]).reshape(-1, 12)
        self._cell_full = cell_full
        terms = [("cell", cell_full)]
        if self.use_bend:
            terms.append(("bend", 3 * self.bnodes + 2))
        self._terms = terms
        rr = red.ravel()
        rows, cols, self._hsel = [], [], {}
        gidx, self._gsel = [], {}
        for name, idx in terms:
            r = rr[idx]
            self._gsel[name] = r >= 0
            gidx.append(r[r >= 0])
            ok = (r[:, :, None] >= 0) & (r[:, None, :] >= 0)
            self._hsel[name] = ok
            rows.append(np.broadcast_to(r[:, :, None], ok.shape)[ok])
            cols.append(np.broadcast_to(r[:, None, :], ok.shape)[ok])
        self._gidx = np.concatenate(gidx)
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        key = rows.astype(np.int64) * k + cols
        ukey, inv = np.unique(key, return_inverse=True)
        self._hinv = inv
        self._nnz = ukey.size
        ur, uc = ukey // k, ukey % k
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(ur, minlength=k))]).astype(np.int64)
        self._indices = uc.astype(np.int32 if k < 2**31 else np.int64)
        # constant bending contribution to the CSR data
        self._Hb_const = None
        if self.use_bend:
            nb = int(self._hsel["cell"].sum())
            hb = self.bK[self._hsel["bend"]]
            self._Hb_const = np.bincount(inv[nb:], weights=hb, minlength=self._nnz)
            self._n_cell_entries = nb
        self.algebra = algebra  # the linear algebra the rod's solver uses on this model's sparse Hessian
        self.E_ref = 0.0
        self.E_ref = self._energy_full(np.zeros((n, 3)))

    # ------------------------------------------------------------------ vectors
    def full(self, q, end) -> np.ndarray:
        Q = np.zeros(3 * self.n_nodes)
        Q[self._fullmask] = np.asarray(q, float)[self.red.ravel()[self._fullmask]]
        Qn = Q.reshape(self.n_nodes, 3)
        end = np.asarray(end, float)
        for c in self.pres_comp:
            Qn[self.edge, c] = end[c]
        return Qn

    # ------------------------------------------------------------------ energy
    def _pieces(self, Q, order):
        X = Q[self.cells]  # (nc, 4, 3)
        Em, gm, Hm = self.membrane(X, order)
        Ei, gi, Hi = self.iface(X, order)
        E = Em + Ei
        out = {"cell": (E, None if gm is None else gm + gi, None if Hm is None else Hm + Hi)}
        if self.use_bend:
            w = Q[self.bnodes, 2]
            gw = np.einsum("mab,mb->ma", self.bK, w)
            out["bend"] = (0.5 * float(np.sum(gw * w)), gw if order >= 1 else None, None)
        return out

    def _energy_full(self, Q):
        return sum(p[0] for p in self._pieces(Q, 0).values()) - self.E_ref

    def energy(self, q, end) -> float:
        return self._energy_full(self.full(q, end))

    def evaluate(self, q, end, order: int = 2):
        """(E, g, H (CSR, reduced), reaction (3,)) as :meth:`RibbonModel.evaluate`."""
        Q = self.full(q, end)
        P = self._pieces(Q, order)
        E = sum(p[0] for p in P.values()) - self.E_ref
        if order == 0:
            return E, None, None, None
        g, gfull = scatter_gradient(P, self._terms, self._gsel, self._gidx, self.n_dofs, 3 * self.n_nodes)
        # reaction: the full gradient summed over the edge nodes, per component
        reaction = gfull.reshape(-1, 3)[self.edge].sum(axis=0)
        if order == 1:
            return E, g, None, reaction
        hc = P["cell"][2][self._hsel["cell"]]
        if self.use_bend:
            data = np.bincount(self._hinv[: self._n_cell_entries], weights=hc, minlength=self._nnz) + self._Hb_const
        else:
            data = np.bincount(self._hinv, weights=hc, minlength=self._nnz)
        H = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n_dofs, self.n_dofs))
        return E, g, H, reaction

    # ------------------------------------------------------------------ solver hooks
    def side_sign(self, d) -> float:
        """Deterministic side of a symmetric saddle (as the rod's ``_side_sign``): the grip edge's lateral motion
        positive; else the sum of the lateral components; else the first non-zero component."""
        scale = np.abs(d).max()
        cands = []
        if self.has["lateral"]:
            if self.edge_dof.get(1) is not None:
                cands.append(d[self.edge_dof[1]])
            lat = self.red[:, 1][self.red[:, 1] >= 0]
            cands.append(d[lat].sum())
        for c in cands:
            if abs(c) > 1e-6 * scale:
                return 1.0 if c > 0 else -1.0
        nz = np.flatnonzero(np.abs(d) > 1e-6 * scale)
        return 1.0 if d[nz[0]] > 0 else -1.0

    # ------------------------------------------------------------------ fields
    def strains(self, q, end) -> dict:
        """Cell-centre small strains (nc,) each: axial e_xx, lateral e_yy, engineering shear g_xy (von Karman)."""
        return self.strains_full(self.full(q, end))

    def strains_full(self, Q) -> dict:
        X = np.asarray(Q)[self.cells]
        Sx, Sy = self.membrane.Sx[0], self.membrane.Sy[0]
        U, V, W = X[..., 0], X[..., 1], X[..., 2]
        wx, wy = W @ Sx, W @ Sy
        return {"axial": U @ Sx + 0.5 * wx * wx, "lateral": V @ Sy + 0.5 * wy * wy,
                "shear": U @ Sy + V @ Sx + wx * wy}
