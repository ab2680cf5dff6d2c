"""The infinitely wide sheet: the plate uniform across its width, a 1D problem along the pull (Fig. 13's limit).

As a ribbon widens its lateral motion stops being in-plane bending (Et b^3 / 12 per ribbon, soft for narrow
ones, which then follow the unconstrained path of Eqs 34-41) and becomes in-plane shear (G per unit width).
For b -> infinity nothing varies across the width: fields u_x(x), u_y(x), u_z(x) on [0, L], P1 elements of
size h, energy per unit width (eV/nm)

    int [ 1/2 C11 (u_x' + u_z'^2 / 2)^2 + 1/2 G u_y'^2 + D/2 u_z''^2 + U(u) - U(0) ] dx

C11 = Et / (1 - nu^2) (uniaxial strain, e_yy = 0), G = Et / (2 (1 + nu)), the plate's von Karman membrane
term, U the interface of :mod:`continuum.potential` at the plate's angle (2 Gauss points per element, as the
plate).  Grip: the node x = L pulled by +d with u_y, u_z free (the plate's rigid edge, uniform in y); x = 0
free.  Quasi-static Newton with a banded Cholesky and a backtracking line search; at a saddle (the armchair's
straight path losing stability to a lateral mode) the step leaves along the lowest eigenvector.

    from gnrvdw.continuum.plate import wide_sheet_peak
    wide_sheet_peak(90.0)   # WidePeak(peak_per_width_N_per_m=5.3526, end_displacement_nm=0.0760, ...)

Measured (h = 0.25 nm; h / 2 moves the peaks < 0.003 %, L = 200 nm not at all): armchair 5.352 N/m at 0.0760
nm, zigzag 2.999 N/m at 0.0656 nm (the plate at b = L = 100 nm: 5.27 and 2.96; the rod at b = 1 nm: 3.82 and
2.72).  With the lateral motion locked (shear_factor -> infinity), u_z locked and C11 = Et it is Eq 32 (8.3646
against 8.3647 N/m) and Eq 22 (5.5765) exactly; with G -> 0 it converges linearly in h to Eq 41's 2.7883.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded, eig_banded

from ..errors import ParameterError, SolverError
from ..parameters import InterfaceParams, MaterialParams
from ..potential import InterfacePotential
from gnrvdw.units import N_per_m_from_eV_per_nm2
from .element import gauss

BW = 6  # lower bandwidth (node-major dofs, bending reaches 2 nodes = 6 dofs)


class WideSheet:
    """The 1D model above.  Unknowns x: (3 (N + 1),) node-major (u_x, u_y, u_z per node, nm), N = L / h
    elements; the grip node's u_x (index ``p``) is prescribed; energies per unit width (eV/nm)."""

    def __init__(self, length_nm, h_nm, angle_deg, shear_factor=1.0, c11_eV_per_nm2=None, normal=True,
                 lateral=True, ngauss=2, interface=InterfaceParams(), material=MaterialParams()):
        self.N = N = int(round(length_nm / h_nm))
        self.h = h = length_nm / N
        Et, nu = material.youngs_2d_eV_per_nm2, material.poisson
        self.C11 = Et / (1 - nu * nu) if c11_eV_per_nm2 is None else c11_eV_per_nm2
        self.G = shear_factor * 0.5 * Et / (1 + nu)
        self.D = material.bending_eV
        self.pot = InterfacePotential(interface, angle_deg)
        self.xi, self.wq = gauss(ngauss)
        self.n = 3 * (N + 1)
        self.p = 3 * N  # prescribed dof: u_x at x = L
        fixed = [self.p]
        if not normal:
            fixed += list(range(2, self.n, 3))
        if not lateral:
            fixed += list(range(1, self.n, 3))
        self.fixed = np.array(sorted(set(fixed)))
        self.free = np.setdiff1d(np.arange(self.n), self.fixed)
        # element local dof -> global
        self.edofs = 3 * np.arange(N)[:, None] + np.arange(6)[None, :]
        self.use_bend = normal
        # bending: constant banded matrix on w
        Kb = np.zeros((BW + 1, self.n))
        if normal:
            s = np.array([1.0, -2.0, 1.0])
            k = self.D / h**3
            for i in range(1, N):
                idx = [3 * (i - 1) + 2, 3 * i + 2, 3 * (i + 1) + 2]
                for a in range(3):
                    for b in range(a + 1):
                        Kb[idx[a] - idx[b], idx[b]] += k * s[a] * s[b]
        self.Kb = Kb
        # scatter tables for element 6x6 into lower band
        ii, jj = np.meshgrid(np.arange(6), np.arange(6), indexing="ij")
        low = ii >= jj
        gi = self.edofs[:, ii[low]]
        gj = self.edofs[:, jj[low]]
        self.sc = (gi - gj, gj, low)
        self.E0 = 0.0  # the flat start's energy, subtracted from every energy (set by the call below)
        self.E0 = self.energy(np.zeros(self.n), grad=False)[0]

    def bend_apply(self, x):
        """Kb x: the constant bending matrix (symmetric, lower band) applied to x."""
        y = np.zeros_like(x)
        for k in range(BW + 1):
            d = self.Kb[k, : self.n - k]
            if not d.any():
                continue
            y[k:] += d * x[: self.n - k]
            if k:
                y[: self.n - k] += d * x[k:]
        return y

    def energy(self, x, grad=True, hess=False):
        """(E, gradient (n,), lower-banded Hessian (BW + 1, n)) per unit width at x, relative to the flat start
        (eV/nm, eV/nm^2, eV/nm^3); gradient / Hessian None unless asked (grad, hess)."""
        h, N = self.h, self.N
        X = x.reshape(N + 1, 3)
        A, B = X[:-1], X[1:]
        uxp = (B[:, 0] - A[:, 0]) / h
        vp = (B[:, 1] - A[:, 1]) / h
        wp = (B[:, 2] - A[:, 2]) / h
        eps = uxp + 0.5 * wp * wp
        E = h * np.sum(0.5 * self.C11 * eps**2 + 0.5 * self.G * vp**2)
        xi, wq = self.xi, self.wq
        Uq = (1 - xi)[None, :, None] * A[:, None, :] + xi[None, :, None] * B[:, None, :]  # (N, q, 3)
        order = 2 if hess else (1 if grad else 0)
        e, g, H = self.pot.evaluate(Uq, order)
        E += h * np.sum(e * wq)
        if self.use_bend:
            w = X[:, 2]
            kap = (w[:-2] - 2 * w[1:-1] + w[2:]) / h**2
            E += 0.5 * self.D * h * np.sum(kap**2)
        E -= self.E0
        if not grad:
            return E, None, None
        ge = np.zeros((N, 6))
        c = self.C11 * eps  # h * C11 eps * deps
        ge[:, 0] -= c
        ge[:, 3] += c
        ge[:, 2] -= c * wp
        ge[:, 5] += c * wp
        ge[:, 1] -= self.G * vp
        ge[:, 4] += self.G * vp
        gw = h * g * wq[None, :, None]  # (N,q,3)
        ge[:, 0:3] += np.sum((1 - xi)[None, :, None] * gw, axis=1)
        ge[:, 3:6] += np.sum(xi[None, :, None] * gw, axis=1)
        gfull = np.bincount(self.edofs.ravel(), weights=ge.ravel(), minlength=self.n)
        if self.use_bend:
            gfull += self.bend_apply(x)
        if not hess:
            return E, gfull, None
        He = np.zeros((N, 6, 6))
        dep = np.zeros((N, 6))
        dep[:, 0] = -1 / h
        dep[:, 3] = 1 / h
        dep[:, 2] = -wp / h
        dep[:, 5] = wp / h
        He += h * self.C11 * dep[:, :, None] * dep[:, None, :]
        cw = h * self.C11 * eps / h**2
        He[:, 2, 2] += cw
        He[:, 5, 5] += cw
        He[:, 2, 5] -= cw
        He[:, 5, 2] -= cw
        kg = h * self.G / h**2
        He[:, 1, 1] += kg
        He[:, 4, 4] += kg
        He[:, 1, 4] -= kg
        He[:, 4, 1] -= kg
        Hw = h * H * wq[None, :, None, None]
        a, b_ = (1 - xi)[None, :, None, None], xi[None, :, None, None]
        He[:, :3, :3] += np.sum(a * a * Hw, 1)
        He[:, 3:, 3:] += np.sum(b_ * b_ * Hw, 1)
        off = np.sum(a * b_ * Hw, 1)
        He[:, :3, 3:] += off
        He[:, 3:, :3] += np.transpose(off, (0, 2, 1))
        r, cc, low = self.sc
        ab = self.Kb.copy()
        np.add.at(ab, (r.ravel(), cc.ravel()), He[:, low].ravel())
        return E, gfull, ab

    def constrain(self, g, ab):
        """Gradient and banded Hessian with the fixed dofs' rows and columns replaced by the identity."""
        g = g.copy()
        g[self.fixed] = 0.0
        ab = ab.copy()
        for p in self.fixed:
            ab[:, p] = 0.0
            for k in range(1, BW + 1):
                if p - k >= 0:
                    ab[k, p - k] = 0.0
            ab[0, p] = 1.0
        return g, ab

    def lowest(self, ab):
        """Lowest eigenpair of a lower-banded symmetric matrix."""
        w, v = eig_banded(ab, lower=True, select="i", select_range=(0, 0))
        return w[0], v[:, 0]

    def solve(self, x, d, tol=1e-10, maxit=20000):
        """Equilibrium at grip displacement d (nm) from the state x: Newton with a backtracking line search; a
        Hessian that is not positive definite is shifted and the step leaves along its lowest mode (toward the
        lower energy, or the positive lateral side when the gradient has no component along it).
        Returns (x, Newton iterations, saddle steps); SolverError after maxit iterations."""
        x = x.copy()
        x[self.p] = d
        fixmask = np.zeros(self.n, bool)
        fixmask[self.fixed] = True
        nsaddle = 0
        for it in range(maxit):
            E, g, ab = self.energy(x, hess=True)
            g, ab = self.constrain(g, ab)
            try:
                cf = cholesky_banded(ab, lower=True)
                pd = True
            except np.linalg.LinAlgError:
                pd = False
            if pd:
                if np.abs(g).max() < tol:
                    return x, it, nsaddle
                step = -cho_solve_banded((cf, True), g)
                if np.abs(step).max() < 1e-11:
                    return x + step, it, nsaddle
                if np.abs(step).max() < 1e-6:  # quadratic region: the energy test is below round-off here
                    x = x + step
                    continue
            else:
                nsaddle += 1
                lam, v = self.lowest(ab)
                v[fixmask] = 0
                ab2 = ab.copy()
                ab2[0] += 2 * abs(lam) + 1e-8
                step = -cho_solve_banded((cholesky_banded(ab2, lower=True), True), g)
                s = np.sign(g @ v)
                if abs(g @ v) < 1e-12 * (np.abs(g).max() + 1e-30) or s == 0:
                    s = -np.sign(v[1::3].sum()) or -1.0
                step = step - s * v * (0.02 / np.abs(v).max())
            t = 1.0
            while True:
                xn = x + t * step
                En = self.energy(xn, grad=False)[0]
                if En <= E + 1e-4 * t * (g @ step) or t < 1e-10:
                    break
                t *= 0.5
            if t < 1e-10 and pd:
                return x, it, nsaddle  # round-off floor
            x = xn
        raise SolverError(f"wide sheet: no convergence at d = {d:g} nm")

    def reaction(self, x):
        """The grip force per unit width dE/dd (eV/nm^2)."""
        return self.energy(x)[1][self.p]  # eV/nm^2 = dE/dd per width




#: how far (in bond lengths) the grip may travel before a first peak must have come: the longest sliding period,
#: the constrained armchair's 3a, twice over
MAX_TRAVEL_BONDS = 6.0


@dataclass(frozen=True)
class WidePeak:
    """The first peak of the wide sheet's pulling force: per unit width (N/m) and where (grip displacement, nm)."""

    peak_per_width_N_per_m: float
    end_displacement_nm: float
    newton_iterations: int


def _trial(m, x, d, cap=300):
    try:
        x, it, _ = m.solve(x, d, maxit=cap)
        return x, it
    except SolverError:
        return None, cap  # still sliding after cap Newton steps: past the peak


def wide_sheet_peak(angle_deg: float, *, h_nm: float = 0.25, length_nm: float = 100.0, step_nm: float = 0.0025,
               tol_nm: float = 1e-6, material: MaterialParams = MaterialParams(),
               interface: InterfaceParams = InterfaceParams(), shear_factor: float = 1.0,
               c11_eV_per_nm2: float | None = None, normal: bool = True, lateral: bool = True) -> WidePeak:
    """The first peak of the force per width: quasi-static steps of ``step_nm`` to the force's first drop, then
    bisection of that step to ``tol_nm`` (the peak of an instability falls between load steps), each trial
    from the last state on the rising branch.  shear_factor scales G (1e4: lateral motion locked; 1e-10: free),
    c11_eV_per_nm2 replaces Et / (1 - nu^2), normal / lateral = False lock u_z / u_y (the closed forms' checks).
    """
    for name, v in (("h_nm", h_nm), ("length_nm", length_nm), ("step_nm", step_nm), ("tol_nm", tol_nm),
                    ("shear_factor", shear_factor)):
        if not (v > 0 and np.isfinite(v)):
            raise ParameterError(f"{name} = {v!r}: must be a positive number")
    if h_nm > length_nm / 4:
        raise ParameterError(f"h_nm = {h_nm!r}: must be <= length_nm / 4 ({length_nm / 4:g})")
    m = WideSheet(length_nm, h_nm, angle_deg, shear_factor, c11_eV_per_nm2, normal, lateral,
                  interface=interface, material=material)
    x, d, F, its = np.zeros(m.n), 0.0, 0.0, 0
    while True:
        xn, it = _trial(m, x, d + step_nm)
        its += it
        Fn = -1.0 if xn is None else m.reaction(xn)
        if Fn < F:
            break
        x, d, F = xn, d + step_nm, Fn
        if d > MAX_TRAVEL_BONDS * interface.bond_nm:
            raise SolverError(f"wide sheet: the force did not drop up to {d:g} nm")
    lo, hi, xlo, Flo = d, d + step_nm, x, F
    while hi - lo > tol_nm:
        mid = 0.5 * (lo + hi)
        xm, it = _trial(m, xlo, mid)
        its += it
        Fm = -1.0 if xm is None else m.reaction(xm)
        if xm is not None and Fm >= Flo and abs(xm[m.p + 1] - xlo[m.p + 1]) < 0.01:
            lo, xlo, Flo = mid, xm, Fm
        else:
            hi = mid
    return WidePeak(float(N_per_m_from_eV_per_nm2(Flo)), float(lo), int(its))
