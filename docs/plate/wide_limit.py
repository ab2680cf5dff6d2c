"""The infinitely wide sheet's limit of Fig. 13: the plate uniform across its width, a 1D problem along the pull.

As a ribbon widens, its lateral motion stops being in-plane bending (Et b^3 / 12 per ribbon, soft for narrow
ones, which then follow the unconstrained path of Eqs 34-41) and becomes in-plane shear (G per width).  In the
limit b -> infinity nothing varies across the width: fields u_x(x), u_y(x), u_z(x) on [0, L], P1 elements of
size h, energy per width (eV/nm)

    int [ 1/2 C11 (u_x' + u_z'^2 / 2)^2 + 1/2 G u_y'^2 + D/2 u_z''^2 + U(u) - U(0) ] dx

with C11 = Et / (1 - nu^2) (uniaxial strain, e_yy = 0), G = Et / (2 (1 + nu)), the plate's von Karman membrane
term, and the interface U of continuum.potential at the plate's angle (2 Gauss points per element, as the
plate).  Grip: the node x = L pulled by +d with u_y, u_z free (the plate's rigid edge, uniform in y); x = 0
free.  Quasi-static Newton with a banded Cholesky and a line search; a saddle (the armchair's straight path
loses stability to a lateral mode) is left along the lowest eigenvector.  The peak of an instability is
located by bisection (to 1e-6 nm) after the quasi-static steps find the first drop.

    python docs/plate/wide_limit.py            # armchair and zigzag, the paper's parameters, h = 0.25 nm (~15 s)
    python docs/plate/wide_limit.py --checks   # also the limits G -> infinity and G -> 0 against the closed forms

Measured (h = 0.25 nm; h / 2 changes the peaks by < 0.003 %, L = 200 nm by nothing): armchair 5.352 N/m at
0.0760 nm, zigzag 2.999 N/m at 0.0656 nm, against the plate's 5.27 and 2.96 at b = L = 100 nm (rigid edge) and
the rod's 3.82 and 2.72 at b = 1 nm.  Checks (u_z locked, C11 = Et): lateral locked 8.3646 N/m (Eq 32:
8.3647), zigzag locked 5.5765 (F_x_max 5.5765); lateral free (G x 1e-10) converges linearly in h to 2.7883
(Eq 41: 2.7882; a cusp on a branch the mesh delays by O(h)).
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402
from scipy.linalg import cho_solve_banded, cholesky_banded, eig_banded  # noqa: E402

from continuum import closed_form as cf  # noqa: E402
from continuum.parameters import InterfaceParams, MaterialParams  # noqa: E402
from continuum.plate.element import gauss  # noqa: E402
from continuum.potential import InterfacePotential  # noqa: E402
from continuum.units import N_per_m_from_eV_per_nm2 as to_N_per_m  # noqa: E402

BW = 6  # lower bandwidth (node-major dofs, bending reaches 2 nodes = 6 dofs)


class WideSheet:
    """The 1D model above (dofs node-major: u_x, u_y, u_z per node; the grip node's u_x prescribed)."""

    def __init__(self, L, h, angle_deg, Gfac=1.0, C11=None, normal=True, lateral=True, ngauss=2,
                 ip=InterfaceParams(), mp=MaterialParams()):
        self.N = N = int(round(L / h)); self.h = h = L / N
        Et, nu = mp.youngs_2d_eV_per_nm2, mp.poisson
        self.C11 = Et / (1 - nu * nu) if C11 is None else C11
        self.G = Gfac * 0.5 * Et / (1 + nu)
        self.D = mp.bending_eV
        self.pot = InterfacePotential(ip, angle_deg)
        self.xi, self.wq = gauss(ngauss)
        self.n = 3 * (N + 1)
        self.p = 3 * N  # prescribed dof: u_x at x = L
        fixed = [self.p]
        if not normal: fixed += list(range(2, self.n, 3))
        if not lateral: fixed += list(range(1, self.n, 3))
        self.fixed = np.array(sorted(set(fixed)))
        self.free = np.setdiff1d(np.arange(self.n), self.fixed)
        # element local dof -> global
        self.edofs = 3 * np.arange(N)[:, None] + np.arange(6)[None, :]
        self.use_bend = normal
        # bending: constant banded matrix on w
        Kb = np.zeros((BW + 1, self.n))
        if normal:
            s = np.array([1.0, -2.0, 1.0]); k = self.D / h**3
            for i in range(1, N):
                idx = [3 * (i - 1) + 2, 3 * i + 2, 3 * (i + 1) + 2]
                for a in range(3):
                    for b in range(a + 1):
                        Kb[idx[a] - idx[b], idx[b]] += k * s[a] * s[b]
        self.Kb = Kb
        # scatter tables for element 6x6 into lower band
        ii, jj = np.meshgrid(np.arange(6), np.arange(6), indexing="ij")
        low = ii >= jj
        gi = self.edofs[:, ii[low]]; gj = self.edofs[:, jj[low]]
        self.sc = (gi - gj, gj, low)
        self.E0 = 0.0
        self.E0 = self.energy(np.zeros(self.n), grad=False)[0]

    def bend_apply(self, x):
        # y = Kb x (symmetric banded lower)
        y = np.zeros_like(x)
        for k in range(BW + 1):
            d = self.Kb[k, : self.n - k]
            if not d.any(): continue
            y[k:] += d * x[: self.n - k]
            if k: y[: self.n - k] += d * x[k:]
        return y

    def energy(self, x, grad=True, hess=False):
        h, N = self.h, self.N
        X = x.reshape(N + 1, 3)
        A, B = X[:-1], X[1:]
        uxp = (B[:, 0] - A[:, 0]) / h; vp = (B[:, 1] - A[:, 1]) / h; wp = (B[:, 2] - A[:, 2]) / h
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
        ge[:, 0] -= c; ge[:, 3] += c
        ge[:, 2] -= c * wp; ge[:, 5] += c * wp
        ge[:, 1] -= self.G * vp; ge[:, 4] += self.G * vp
        gw = h * g * wq[None, :, None]  # (N,q,3)
        ge[:, 0:3] += np.sum((1 - xi)[None, :, None] * gw, axis=1)
        ge[:, 3:6] += np.sum(xi[None, :, None] * gw, axis=1)
        gfull = np.bincount(self.edofs.ravel(), weights=ge.ravel(), minlength=self.n)
        if self.use_bend:
            gfull += self.bend_apply(x)
        if not hess:
            return E, gfull, None
        He = np.zeros((N, 6, 6))
        dep = np.zeros((N, 6)); dep[:, 0] = -1 / h; dep[:, 3] = 1 / h; dep[:, 2] = -wp / h; dep[:, 5] = wp / h
        He += h * self.C11 * dep[:, :, None] * dep[:, None, :]
        cw = h * self.C11 * eps / h**2
        He[:, 2, 2] += cw; He[:, 5, 5] += cw; He[:, 2, 5] -= cw; He[:, 5, 2] -= cw
        kg = h * self.G / h**2
        He[:, 1, 1] += kg; He[:, 4, 4] += kg; He[:, 1, 4] -= kg; He[:, 4, 1] -= kg
        Hw = h * H * wq[None, :, None, None]
        a, b_ = (1 - xi)[None, :, None, None], xi[None, :, None, None]
        He[:, :3, :3] += np.sum(a * a * Hw, 1); He[:, 3:, 3:] += np.sum(b_ * b_ * Hw, 1)
        off = np.sum(a * b_ * Hw, 1); He[:, :3, 3:] += off; He[:, 3:, :3] += np.transpose(off, (0, 2, 1))
        r, cc, low = self.sc
        ab = self.Kb.copy()
        np.add.at(ab, (r.ravel(), cc.ravel()), He[:, low].ravel())
        return E, gfull, ab

    def constrain(self, g, ab):
        g = g.copy(); g[self.fixed] = 0.0
        ab = ab.copy()
        for p in self.fixed:
            ab[:, p] = 0.0
            for k in range(1, BW + 1):
                if p - k >= 0: ab[k, p - k] = 0.0
            ab[0, p] = 1.0
        return g, ab

    def lowest(self, ab):
        w, v = eig_banded(ab, lower=True, select="i", select_range=(0, 0))
        return w[0], v[:, 0]

    def solve(self, x, d, tol=1e-10, maxit=20000):
        x = x.copy(); x[self.p] = d
        fixmask = np.zeros(self.n, bool); fixmask[self.fixed] = True
        nsaddle = 0
        for it in range(maxit):
            E, g, ab = self.energy(x, hess=True)
            g, ab = self.constrain(g, ab)
            try:
                cf = cholesky_banded(ab, lower=True); pd = True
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
                ab2 = ab.copy(); ab2[0] += 2 * abs(lam) + 1e-8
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
        raise RuntimeError(f"no convergence at d={d}")

    def reaction(self, x):
        return self.energy(x)[1][self.p]  # eV/nm^2 = dE/dd per width



ET = MaterialParams().youngs_2d_eV_per_nm2
#: name -> (angle_deg, WideSheet options); "check_*": the closed forms' assumptions (u_z locked, C11 = Et)
CASES = {
    "armchair": (90.0, {}),
    "zigzag": (0.0, {}),
    "armchair, lateral locked": (90.0, dict(Gfac=1e4)),
    "check_armchair_locked": (90.0, dict(Gfac=1e4, C11=ET, normal=False)),
    "check_zigzag_locked": (0.0, dict(Gfac=1e4, C11=ET, normal=False, lateral=False)),
    "check_armchair_free": (90.0, dict(Gfac=1e-10, C11=ET, normal=False)),
}


def _trial(m, x, d, cap=300):
    try:
        return m.solve(x, d, maxit=cap)[0]
    except RuntimeError:
        return None  # still sliding after cap Newton steps: past the peak


def first_peak(angle_deg, h=0.25, L=100.0, dd=0.0025, tol=1e-6, **kw):
    """(peak force per width N/m, end displacement nm, wall s): quasi-static steps of dd to the first drop of
    the force, then bisection on that step, each trial from the last state on the rising branch."""
    t0 = time.perf_counter()
    m = WideSheet(L, h, angle_deg, **kw)
    x, d, F = np.zeros(m.n), 0.0, 0.0
    while True:
        xn = _trial(m, x, d + dd)
        Fn = -1.0 if xn is None else to_N_per_m(m.reaction(xn))
        if Fn < F:
            break
        x, d, F = xn, d + dd, Fn
        if d > 0.35:
            raise RuntimeError("no drop up to 0.35 nm")
    lo, hi, xlo, Flo = d, d + dd, x, F
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        xm = _trial(m, xlo, mid)
        Fm = -1.0 if xm is None else to_N_per_m(m.reaction(xm))
        if xm is not None and Fm >= Flo and abs(xm[m.p + 1] - xlo[m.p + 1]) < 0.01:
            lo, xlo, Flo = mid, xm, Fm
        else:
            hi = mid
    return Flo, lo, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--h", type=float, default=0.25, help="element length (nm)")
    ap.add_argument("--L", type=float, default=100.0, help="sheet length (nm)")
    ap.add_argument("--checks", action="store_true", help="also the closed-form limits")
    a = ap.parse_args(argv)
    refs = {"check_armchair_locked": cf.F_y_max(1.0), "check_zigzag_locked": cf.F_x_max(1.0),
            "check_armchair_free": float(np.max(cf.F_y_unconstrained(np.linspace(0, 0.2, 200001), 1.0)))}
    for name, (angle, kw) in CASES.items():
        if name.startswith("check") and not a.checks:
            continue
        F, d, wall = first_peak(angle, a.h, a.L, **kw)
        ref = f"  (closed form {to_N_per_m(refs[name]):.4f})" if name in refs else ""
        print(f"{name:26s} first peak {F:.4f} N/m at {d:.5f} nm, h {a.h:g} nm, {wall:.1f} s{ref}", flush=True)


if __name__ == "__main__":
    main()
