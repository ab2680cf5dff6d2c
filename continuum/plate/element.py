"""Element energies of the sheet, vectorised over cells: membrane (von Karman), bending, interface.

Every cell is the same hx x hy rectangle, so the shape functions and their derivatives at the
quadrature points are computed once.  Local dofs of a cell are node-major over its 4 nodes:
``(u0, v0, w0, u1, v1, w1, ...)`` (axial, lateral, normal displacement), 12 in all.

Membrane (Sec. 4: Et, nu, plane stress), von Karman strains (moderate rotations)::

    e_xx = u_x + w_x^2 / 2,   e_yy = v_y + w_y^2 / 2,   g_xy = u_y + v_x + w_x w_y
    W = Et / (2 (1 - nu^2)) (e_xx^2 + e_yy^2 + 2 nu e_xx e_yy) + G g_xy^2 / 2,  G = Et / (2 (1 + nu))

The normal-strain part is integrated with 2 x 2 Gauss points, the shear part with the cell centre
(selective reduced integration): a bilinear cell bent in its plane (the snake-like sliding of a narrow
ribbon, Sec. 5.2.2) otherwise carries a spurious shear strain and is too stiff by ~(1 - nu)/2 (hx/b)^2
relative -- at b = 1 nm, hx ~ 1 nm that is tens of per cent.  The 2 x 2 normal strains keep the cell
free of zero-energy (hourglass) modes.

Bending (moderate rotations: the curvatures are w's second derivatives), ``D/2 (k_xx^2 + k_yy^2 + 2 nu
k_xx k_yy + 2 (1 - nu) k_xy^2)`` by finite differences on the nodes: k_xx at nodes interior in x, k_yy at
nodes interior in y, the nu term where both exist, k_xy at cell centres, each with its node's (cell's)
area.  The free edges then carry the natural boundary conditions (no curvature term across an edge, as
the rod's turning angles sit only at interior nodes).  Quadratic in w: a constant matrix.

Interface: ``int U(u, v, w) dA`` with U of Eqs (1)-(4) at ng x ng Gauss points of each cell (bilinear
interpolation of the three displacements).
"""

from __future__ import annotations

import numpy as np


def gauss(n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w  # points in [0, 1], weights summing to 1


def q1_tables(hx: float, hy: float, pts_x: np.ndarray, pts_y: np.ndarray):
    """Shape functions and derivatives at the tensor points (len(pts_x) * len(pts_y), 4) each.

    Nodes ordered (0,0), (1,0), (1,1), (0,1) in the unit square (xi, eta)."""
    xi, eta = np.meshgrid(pts_x, pts_y, indexing="ij")
    xi, eta = xi.ravel(), eta.ravel()
    N = np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), xi * eta, (1 - xi) * eta], axis=1)
    Nx = np.stack([-(1 - eta), (1 - eta), eta, -eta], axis=1) / hx
    Ny = np.stack([-(1 - xi), -xi, xi, (1 - xi)], axis=1) / hy
    return N, Nx, Ny


class Membrane:
    """Von Karman membrane energy of all cells: E, gradient (nc, 12), Hessian (nc, 12, 12)."""

    def __init__(self, hx, hy, Et, nu):
        p2, w2 = gauss(2)
        _, self.Nx, self.Ny = q1_tables(hx, hy, p2, p2)
        self.wq = (w2[:, None] * w2[None, :]).ravel() * hx * hy  # (4,)
        _, self.Sx, self.Sy = q1_tables(hx, hy, np.array([0.5]), np.array([0.5]))
        self.ws = hx * hy
        # products of shape-function derivatives for the geometric stiffness: (points, 16) and (4, 4)
        self.NxNx = (self.Nx[:, :, None] * self.Nx[:, None, :]).reshape(-1, 16)
        self.NyNy = (self.Ny[:, :, None] * self.Ny[:, None, :]).reshape(-1, 16)
        gs = np.outer(self.Sx[0], self.Sy[0])
        self.SxSy = gs + gs.T
        self.C11 = Et / (1.0 - nu * nu)
        self.C12 = nu * self.C11
        self.G = 0.5 * Et / (1.0 + nu)

    def __call__(self, X, order):
        """X: (nc, 4, 3) nodal displacements of each cell."""
        U, V, W = X[..., 0], X[..., 1], X[..., 2]
        nc = X.shape[0]
        # --- normal strains at 2x2 points
        Nx, Ny = self.Nx, self.Ny
        ux, vy = U @ Nx.T, V @ Ny.T  # (nc, 4 points)
        wx, wy = W @ Nx.T, W @ Ny.T
        exx = ux + 0.5 * wx * wx
        eyy = vy + 0.5 * wy * wy
        C11, C12, wq = self.C11, self.C12, self.wq
        E = float(np.sum(wq * (0.5 * C11 * (exx * exx + eyy * eyy) + C12 * exx * eyy)))
        # --- shear at the centre
        Sx, Sy = self.Sx[0], self.Sy[0]
        swx, swy = W @ Sx, W @ Sy
        gxy = U @ Sy + V @ Sx + swx * swy
        E += float(self.ws * 0.5 * self.G * np.sum(gxy * gxy))
        if order == 0:
            return E, None, None
        Nxx = wq * (C11 * exx + C12 * eyy)  # weighted stress resultants (nc, 4)
        Nyy = wq * (C12 * exx + C11 * eyy)
        Nxy = self.ws * self.G * gxy        # (nc,)
        g = np.zeros((nc, 4, 3))
        g[..., 0] = Nxx @ Nx + Nxy[:, None] * Sy[None]
        g[..., 1] = Nyy @ Ny + Nxy[:, None] * Sx[None]
        g[..., 2] = (Nxx * wx) @ Nx + (Nyy * wy) @ Ny + Nxy[:, None] * (swy[:, None] * Sx[None] + swx[:, None] * Sy[None])
        if order == 1:
            return E, g.reshape(nc, 12), None
        # --- Hessian: sum_q w_q B_q^T C B_q + the shear's B_s^T G B_s + N : d2e.  B_q holds the rows of e_xx
        # (u: Nx, w: w_x Nx) and e_yy (v: Ny, w: w_y Ny) at point q; one batched product B^T (w C B) over the points
        # (a dozen strided per-block updates cost ~25x the gradient)
        nq = wq.size
        B = np.zeros((nc, nq, 2, 4, 3))
        B[:, :, 0, :, 0] = Nx
        B[:, :, 0, :, 2] = wx[..., None] * Nx
        B[:, :, 1, :, 1] = Ny
        B[:, :, 1, :, 2] = wy[..., None] * Ny
        B = B.reshape(nc, nq, 2, 12)
        CB = np.empty_like(B)
        CB[:, :, 0] = wq[:, None] * (C11 * B[:, :, 0] + C12 * B[:, :, 1])
        CB[:, :, 1] = wq[:, None] * (C12 * B[:, :, 0] + C11 * B[:, :, 1])
        Hm = np.matmul(B.reshape(nc, 2 * nq, 12).transpose(0, 2, 1), CB.reshape(nc, 2 * nq, 12))
        # shear: B_s = (u: Sy, v: Sx, w: swy Sx + swx Sy)
        Bs = np.zeros((nc, 4, 3))
        Bs[..., 0] = Sy
        Bs[..., 1] = Sx
        Bs[..., 2] = swy[:, None] * Sx + swx[:, None] * Sy
        Bs = Bs.reshape(nc, 12)
        Hm += (self.ws * self.G) * Bs[:, :, None] * Bs[:, None, :]
        # geometric (stress) part, on w-w only: Nxx Nx Nx^T + Nyy Ny Ny^T at the points, Nxy (Sx Sy^T + Sy Sx^T)
        Hww = (Nxx @ self.NxNx + Nyy @ self.NyNy).reshape(nc, 4, 4)
        Hww += Nxy[:, None, None] * self.SxSy[None]
        Hm.reshape(nc, 4, 3, 4, 3)[:, :, 2, :, 2] += Hww
        return E, g.reshape(nc, 12), Hm


def bending_stencils(nx: int, ny: int, hx: float, hy: float, D: float, nu: float):
    """Constant bending energy as local quadratic forms: (nodes (m, 5), K (m, 5, 5)) with E = 1/2 sum w_s^T K w_s.

    Node (i, j) has index i (ny + 1) + j.  See the module docstring for the discretisation."""
    node = lambda i, j: i * (ny + 1) + j  # noqa: E731
    cx = np.array([1.0, -2.0, 1.0]) / hx**2
    cy = np.array([1.0, -2.0, 1.0]) / hy**2
    tx = np.full(nx + 1, hx); tx[[0, -1]] *= 0.5  # trapezoid weights
    ty = np.full(ny + 1, hy); ty[[0, -1]] *= 0.5
    nodes, mats = [], []
    I, J = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    I, J = I.ravel(), J.ravel()
    inx = (I > 0) & (I < nx)
    iny = (J > 0) & (J < ny)
    # stencil: (center, x-1, x+1, y-1, y+1); missing neighbours point at the centre with zero coefficient
    c = node(I, J)
    xm = np.where(inx, node(I - 1, J), c); xp = np.where(inx, node(I + 1, J), c)
    ym = np.where(iny, node(I, J - 1), c); yp = np.where(iny, node(I, J + 1), c)
    kx = np.zeros((I.size, 5)); ky = np.zeros((I.size, 5))
    kx[inx] = [cx[1], cx[0], cx[2], 0, 0]
    ky[iny] = [cy[1], 0, 0, cy[0], cy[2]]
    ax = np.where(inx, hx * ty[J], 0.0)   # area weight of k_xx
    ay = np.where(iny, hy * tx[I], 0.0)
    ac = np.where(inx & iny, hx * hy, 0.0)
    K = D * (ax[:, None, None] * kx[:, :, None] * kx[:, None, :] + ay[:, None, None] * ky[:, :, None] * ky[:, None, :]
             + nu * ac[:, None, None] * (kx[:, :, None] * ky[:, None, :] + ky[:, :, None] * kx[:, None, :]))
    keep = (ax > 0) | (ay > 0)
    nodes.append(np.stack([c, xm, xp, ym, yp], axis=1)[keep]); mats.append(K[keep])
    # twist at cell centres: k_xy = (w_{i+1,j+1} - w_{i+1,j} - w_{i,j+1} + w_{i,j}) / (hx hy), energy D (1-nu) k_xy^2 A
    if ny >= 1:
        Ic, Jc = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        Ic, Jc = Ic.ravel(), Jc.ravel()
        n4 = np.stack([node(Ic, Jc), node(Ic + 1, Jc), node(Ic + 1, Jc + 1), node(Ic, Jc + 1), node(Ic, Jc)], axis=1)
        k = np.array([1.0, -1.0, 1.0, -1.0, 0.0]) / (hx * hy)
        Kt = (2.0 * D * (1.0 - nu) * hx * hy) * np.outer(k, k)
        nodes.append(n4); mats.append(np.broadcast_to(Kt, (n4.shape[0], 5, 5)))
    return np.concatenate(nodes), np.concatenate(mats)


class Interface:
    """int U dA over all cells with ng x ng Gauss points: E, gradient (nc, 12), Hessian (nc, 12, 12)."""

    def __init__(self, hx, hy, potential, ng: int = 2):
        p, w = gauss(ng)
        self.N, _, _ = q1_tables(hx, hy, p, p)  # (q, 4)
        self.wq = (w[:, None] * w[None, :]).ravel() * hx * hy
        self.pot = potential
        # w_q N_qa N_qb, flattened over (a, b): the Hessian's product over the points (points, 16)
        self.NN = (self.N[:, :, None] * self.N[:, None, :] * self.wq[:, None, None]).reshape(-1, 16)

    def points(self, X):
        return np.einsum("qa,cai->cqi", self.N, X)  # (nc, q, 3)

    def __call__(self, X, order):
        P = self.points(X)
        U, gU, HU = self.pot.evaluate(P, order)
        E = float(np.sum(U * self.wq))
        if order == 0:
            return E, None, None
        nc = X.shape[0]
        Wg = gU * self.wq[None, :, None]
        g = np.einsum("qa,cqi->cai", self.N, Wg).reshape(nc, 12)
        if order == 1:
            return E, g, None
        # H[c, (a, i), (b, j)] = sum_q w_q N_qa N_qb HU[c, q, i, j]: one product over the points, then the order
        # node-major (a, i) (an einsum over the five indices is 3x slower)
        H = np.matmul(self.NN.T, HU.reshape(nc, -1, 9)).reshape(nc, 4, 4, 3, 3)
        return E, g, H.transpose(0, 1, 3, 2, 4).reshape(nc, 12, 12)
