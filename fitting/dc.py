"""Discrete-continuum (DC) atom-monolayer energy W_DC(x, y, z) (Eqs A3-A4) and the rigid-bilayer energy.

A carbon atom at (x, y, z) above a rigid, flat, infinite graphene sheet (z = 0)
interacts with every sheet atom through the KC pair energy (Eq A1) with both
normals along z (flat layers).  Two variants of the same sum:

``paper``  (the Appendix): the discrete sum over sheet atoms with in-plane
           distance rho <= r_cut = 20 A, multiplied by the smoothing function
           phi of Eq A4 (d = 2 A), plus the continuum tail of Eq A3,
           -5 gamma/3 (z0^2 / (z^2 + r_cut^2))^2 with gamma = 3/10 pi A rho_s z0^2,
           which is exactly the integral of -A (z0/r)^6 over rho > r_cut.
``lammps`` pair kolmogorov/crespi/full as LAMMPS computes it: every pair with
           3D distance r < r_cut (the pair_style cutoff), with the taper
           Tap(r/r_cut) = 20 x^7 - 70 x^6 + 84 x^5 - 35 x^4 + 1 (interlayer_taper.h)
           on both the repulsive and the -A (z0/r)^6 part when its taper flag is 1;
           with the flag 0 LAMMPS adds ``-offset`` = A (z0/r_cut)^6 to the repulsive
           energy of each *ordered* pair (calc_FRep loops over the full list),
           i.e. +2 A (z0/r_cut)^6 per pair, and leaves the vdW part unshifted
           (calc_FvdW).  We reproduce that bookkeeping so the energies agree to
           round-off; it is LAMMPS's convention, not physics.

Where the paper is silent: Eq A4 writes phi(r) without saying which r.  The
region P of Eq A3 and the continuum tail are both defined by the in-plane
distance rho = sqrt(r_ij^2 - z_i^2), so we apply phi to rho (the only choice for
which the tail starts where the discrete sum stops).  Using the 3D r instead
changes W0(3.34 A) by ~0.01 meV (0.03 %) and W1 not at all.  rho_s in gamma is
the lattice's own density 4 / (3 sqrt3 a^2) = 0.3818 A^-2 (the paper rounds to
0.382).

Geometry (the paper's Fig A1a): x along zigzag, y along armchair, the origin at
the centre of a hexagon of the sheet; carbon atoms at (0, +-a), (+-sqrt3 a/2,
+-a/2); lattice vectors (sqrt3 a, 0) and (sqrt3 a/2, 3a/2).

Units: Angstrom and meV (the KC files' and the Appendix's units), named.
Shapes: points broadcast; ``energy_meV(x, y, z)`` returns the broadcast shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gnrvdw.atomistic import lattice
from gnrvdw.constants import BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM, MEV_IN_EV

from .errors import FitError
from .kc import KCParams, kc_repulsive_meV

BOND_A = BOND_NM * ANGSTROM_PER_NM   # the C-C bond in the Appendix's Angstrom
VARIANTS = ("paper", "lammps")


@dataclass(frozen=True)
class DCVariant:
    """How the infinite sum is cut off.

    name        : 'paper' or 'lammps'
    rcut_A      : r_cut (paper: in-plane, 20 A; lammps: 3D pair cutoff, 16 A by default)
    smoothing_A : d of Eq A4 (paper only)
    taper       : LAMMPS taper flag (lammps only; default 0 as in our MD runs)
    """

    name: str = "paper"
    rcut_A: float = 20.0
    smoothing_A: float = 2.0
    taper: bool = True

    def __post_init__(self):
        if self.name not in VARIANTS:
            raise FitError(f"variant = {self.name!r}: allowed: {', '.join(VARIANTS)}")
        if not (math.isfinite(self.rcut_A) and self.rcut_A > 4.0):
            raise FitError(f"rcut_A = {self.rcut_A!r}: must be > 4 Angstrom")
        if self.name == "paper" and not (0.0 < self.smoothing_A < self.rcut_A):
            raise FitError(f"smoothing_A = {self.smoothing_A!r}: must be in (0, rcut_A)")


def make_variant(name: str, rcut_A: float | None = None, taper: bool | None = None) -> DCVariant:
    """The paper's (r_cut 20 A, d 2 A, tail) or the LAMMPS-equivalent variant.

    The LAMMPS defaults (16 A, taper flag 0) are those of our MD reference
    (:mod:`atomistic.quasistatic.interactions`'s ``cutoff_nm = 1.6``, ``taper = False``).
    """
    if name == "paper":
        return DCVariant("paper", 20.0 if rcut_A is None else float(rcut_A), 2.0, False)
    if name == "lammps":
        return DCVariant("lammps", 16.0 if rcut_A is None else float(rcut_A), 0.0,
                         False if taper is None else bool(taper))
    raise FitError(f"variant = {name!r}: allowed: {', '.join(VARIANTS)}")


def lammps_taper(x):
    """Tap(x) of LAMMPS's interlayer_taper.h, x = r / r_cut; 0 for x >= 1."""
    x = np.asarray(x, dtype=float)
    t = ((((((20.0 * x - 70.0) * x + 84.0) * x - 35.0) * x + 0.0) * x + 0.0) * x + 0.0) * x + 1.0
    return np.where(x < 1.0, t, 0.0)


def smoothing_phi(rho_A, rcut_A: float, d_A: float):
    """Eq A4: 1 below r_cut - d, 1/2 [1 - cos(pi (rho - r_cut)/d)] up to r_cut, 0 beyond."""
    rho = np.asarray(rho_A, dtype=float)
    mid = 0.5 * (1.0 - np.cos(np.pi * (rho - rcut_A) / d_A))
    return np.where(rho <= rcut_A - d_A, 1.0, np.where(rho < rcut_A, mid, 0.0))


# --- graphene geometry ----------------------------------------------------------

def lattice_vectors_A(bond_A: float = BOND_A) -> np.ndarray:
    """(2, 2): rows a1 = (sqrt3 a, 0), a2 = (sqrt3 a/2, 3a/2)."""
    return lattice.lattice_vectors_A(bond_A)


def basis_A(bond_A: float = BOND_A) -> np.ndarray:
    """(2, 2): the two atoms of the cell, (0, a) and (sqrt3 a/2, a/2); the origin is a hexagon centre."""
    return lattice.basis_A(bond_A)


def areal_density_per_A2(bond_A: float = BOND_A) -> float:
    """rho_s = 1/A0 = 4 / (3 sqrt3 a^2) atoms per A^2."""
    return lattice.areal_density_per_A2(bond_A)


def stacking_shift_A(name: str, bond_A: float = BOND_A) -> tuple[float, float]:
    """In-plane shift of the upper layer from AA (the (x, y) of Eq A8): AA (0,0), AB (0,-a), SP (sqrt3 a/2, 0)."""
    try:
        return lattice.stacking_shift_A(name, bond_A, allowed=("AA", "AB", "SP"))
    except ValueError as e:
        raise FitError(str(e)) from None


def sheet_atoms_A(radius_A: float, bond_A: float = BOND_A) -> np.ndarray:
    """(M, 2) sheet-atom positions within ``radius_A`` of the origin."""
    return lattice.disc_points_A(radius_A, bond_A)


def fold_in_plane_A(x, y, bond_A: float = BOND_A):
    """Translate (x, y) by sheet lattice vectors into the cell centred on the origin (W is periodic)."""
    return lattice.fold_in_plane_A(x, y, bond_A)


# --- the atom-monolayer energy -------------------------------------------------

class AtomMonolayer:
    """W_DC(x, y, z): energy (meV) of one carbon atom at (x, y, z) over the rigid flat sheet.

    Vectorised: the point is folded into the central cell (|x|,|y| <~ 1.3 a) and
    summed against a fixed list of sheet atoms covering r_cut plus that cell, in
    chunks of ``chunk`` points.  Beyond r_cut the weight is exactly 0, so the
    fixed list gives the exact sum.
    """

    def __init__(self, kc: KCParams, variant: DCVariant | str = "paper", bond_A: float = BOND_A,
                 chunk: int = 512):
        self.kc = kc
        self.variant = make_variant(variant) if isinstance(variant, str) else variant
        self.bond_A = float(bond_A)
        self.rho_s = areal_density_per_A2(self.bond_A)
        self.atoms = sheet_atoms_A(self.variant.rcut_A + 2.0 * self.bond_A, self.bond_A)
        self.chunk = int(chunk)
        v, p = self.variant, kc
        # The exponential (repulsive) part is below 1e-15 of its contact value once
        # lambda (r - z0) > 36, so it is summed only over the atoms nearer than that
        # (plus the folded cell's reach): round-off-level, ~2x faster.
        r_rep = min(v.rcut_A, p.z0_A + 36.0 / p.lambda_per_A) + 2.0 * self.bond_A
        d2 = np.einsum("ij,ij->i", self.atoms, self.atoms)
        order = np.argsort(d2, kind="stable")
        self.atoms = self.atoms[order]
        self._n_near = int(np.searchsorted(d2[order], r_rep**2, side="right"))
        # atoms that are inside r_cut - d for every folded point: weight exactly 1
        r_in = max(v.rcut_A - v.smoothing_A - 2.0 * self.bond_A, 0.0) if v.name == "paper" else 0.0
        self._n_inner = int(np.searchsorted(d2[order], r_in**2, side="left"))
        # gamma = 3/10 pi A rho_s z0^2 (Eq A3's text): continuum -A (z0/r)^6 beyond rho = r_cut
        self.gamma_meV = 0.3 * math.pi * p.A_meV * self.rho_s * p.z0_A**2
        self._shift_meV = 2.0 * p.A_meV * (p.z0_A / v.rcut_A) ** 6 if (v.name == "lammps" and not v.taper) else 0.0

    def tail_meV(self, z_A):
        """Continuum part of Eq A3 (paper variant; 0 for lammps)."""
        if self.variant.name != "paper":
            return np.zeros_like(np.asarray(z_A, dtype=float))
        z = np.asarray(z_A, dtype=float)
        return -5.0 * self.gamma_meV / 3.0 * (self.kc.z0_A**2 / (z**2 + self.variant.rcut_A**2)) ** 2

    def _pairs_meV(self, dx, dy, z):
        """Sum over the sheet atoms (last axis) of the weighted KC pair energy, meV."""
        p, v = self.kc, self.variant
        n = self._n_near
        rho2 = dx * dx + dy * dy
        r2 = rho2 + z * z
        att = -p.A_meV * (p.z0_A**2 / r2) ** 3
        r_near = np.sqrt(r2[:, :n])
        rep = kc_repulsive_meV(r_near, rho2[:, :n], rho2[:, :n], p)
        if v.name == "paper":
            k = self._n_inner
            w = np.ones_like(rho2)
            w[:, k:] = smoothing_phi(np.sqrt(rho2[:, k:]), v.rcut_A, v.smoothing_A)
            return (att * w).sum(axis=-1) + (rep * w[:, :n]).sum(axis=-1)
        if v.taper:
            w = lammps_taper(np.sqrt(r2) / v.rcut_A)
            return (att * w).sum(axis=-1) + (rep * w[:, :n]).sum(axis=-1)
        inside = r2 < v.rcut_A**2
        return (np.where(inside, att + self._shift_meV, 0.0).sum(axis=-1)
                + np.where(inside[:, :n], rep, 0.0).sum(axis=-1))

    def energy_meV(self, x_A, y_A, z_A):
        """W_DC at the broadcast points (meV); z must be > 0."""
        x, y, z = np.broadcast_arrays(np.asarray(x_A, float), np.asarray(y_A, float), np.asarray(z_A, float))
        shape = x.shape
        x, y, z = x.ravel(), y.ravel(), z.ravel()
        if z.size and not np.all(z > 0):
            raise FitError("z_A must be > 0 (the atom above the sheet)")
        xf, yf = fold_in_plane_A(x, y, self.bond_A)
        out = np.empty(x.size)
        ax, ay = self.atoms[:, 0], self.atoms[:, 1]
        for s in range(0, x.size, self.chunk):
            sl = slice(s, s + self.chunk)
            dx = xf[sl, None] - ax[None, :]
            dy = yf[sl, None] - ay[None, :]
            out[sl] = self._pairs_meV(dx, dy, z[sl, None])
        out += self.tail_meV(z)
        return out.reshape(shape)

    __call__ = energy_meV

    def tilt_gradient_meV(self, x_A, y_A, z_A):
        """dW/dt at t = 0 (meV per unit tilt), shape (..., 2): the derivative of the atom's energy with respect
        to the in-plane tilt t of *its own* normal n = (t, 1)/|(t, 1)| (the sheet's normals stay along z).

        KC's repulsion has f(rho_ij) with rho_ij^2 = r^2 - (r . n_i)^2; at t = 0, d(rho_ij^2)/dt = -2 z rho_vec
        (rho_vec the in-plane vector from the sheet atom to this one), so dW/dt = sum_j w exp(-lambda (r - z0))
        f'(rho^2) (-2 z rho_vec), w the variant's weight (the taper, the cutoff or phi).  Zero at the
        high-symmetry sites; the energy of a tilted atom is W + t . dW/dt + O(t^2)."""
        x, y, z = np.broadcast_arrays(np.asarray(x_A, float), np.asarray(y_A, float), np.asarray(z_A, float))
        shape = x.shape
        x, y, z = x.ravel(), y.ravel(), z.ravel()
        xf, yf = fold_in_plane_A(x, y, self.bond_A)
        p, v, n = self.kc, self.variant, self._n_near
        ax, ay = self.atoms[:n, 0], self.atoms[:n, 1]
        out = np.empty((x.size, 2))
        for s in range(0, x.size, self.chunk):
            sl = slice(s, s + self.chunk)
            dx = xf[sl, None] - ax[None, :]
            dy = yf[sl, None] - ay[None, :]
            zz = z[sl, None]
            rho2 = dx * dx + dy * dy
            r = np.sqrt(rho2 + zz * zz)
            t = rho2 / p.delta_A**2
            dfdrho2 = np.exp(-t) * (p.C2_meV + 2.0 * p.C4_meV * t - p.C0_meV - t * (p.C2_meV + t * p.C4_meV)) \
                / p.delta_A**2
            if v.name == "paper":
                w = smoothing_phi(np.sqrt(rho2), v.rcut_A, v.smoothing_A)
            elif v.taper:
                w = lammps_taper(r / v.rcut_A)
            else:
                w = (r < v.rcut_A).astype(float)
            g = w * np.exp(-p.lambda_per_A * (r - p.z0_A)) * dfdrho2 * (-2.0 * zz)
            out[sl, 0] = (g * dx).sum(axis=-1)
            out[sl, 1] = (g * dy).sum(axis=-1)
        return out.reshape(shape + (2,))

    # --- Eq A5 two-point fit ---
    def two_point_W0_W1_meV(self, z_A):
        """(W0, W1) at each z from Eq A5 at (0, 0) [= W0 + 6 W1] and (a/sqrt3, 0) [= W0]."""
        z = np.asarray(z_A, dtype=float)
        w_centre = self.energy_meV(0.0, 0.0, z)
        w0 = self.energy_meV(self.bond_A / math.sqrt(3.0), 0.0, z)
        return w0, (w_centre - w0) / 6.0

    # --- rigid bilayer ---
    def bilayer_meV_per_atom(self, shift_x_A, shift_y_A, z_A):
        """Interlayer energy per atom of one layer of a rigid periodic bilayer (meV).

        The upper layer is the lower one translated by (shift_x, shift_y, z)
        (shift from AA, as x, y of Eq A8).  Each interlayer pair is counted once
        by summing W_DC over the upper layer's atoms; per atom = mean over its
        two-atom basis.
        """
        sx, sy, z = np.broadcast_arrays(np.asarray(shift_x_A, float), np.asarray(shift_y_A, float),
                                        np.asarray(z_A, float))
        b = basis_A(self.bond_A)
        tot = 0.0
        for bx, by in b:
            tot = tot + self.energy_meV(sx + bx, sy + by, z)
        return tot / len(b)

    def stacking_meV_per_atom(self, stacking: str, z_A):
        sx, sy = stacking_shift_A(stacking, self.bond_A)
        return self.bilayer_meV_per_atom(sx, sy, z_A)


# --- the Fourier shells of the rigid-bilayer landscape -------------------------------

def bilayer_shells_meV(W: AtomMonolayer, z_A, n_shells: int, grid: int = 36):
    """The rigid-bilayer energy per atom split into reciprocal-lattice shells, at each spacing z.

    The DC bilayer energy E(d, z) (d the shift from AA) is even and 6-fold symmetric about AA, so
    E = E_AB(z) + sum_k U_k(z) f_k(u) with f_k of :mod:`continuum.potential` (half-star sums of
    cos G.d - cos G.d_AB, u = d + (0, a) from AB).  The amplitudes come from a discrete Fourier
    transform on a ``grid`` x ``grid`` sampling of the cell: U_k = 2 c_G (c_G equal over a star,
    the sum over a full star being twice that over a half-star).  A 36 x 36 grid resolves shells up to
    |G| = 18 |b|; the shells beyond |G|^2 = 28 G1^2 are < 1e-6 meV for KC, so aliasing is negligible.

    Returns (E_AB (nz,), U (nz, n_shells), |G|^2 / G1^2 (n_shells,)), energies in meV per atom.
    """
    z = np.atleast_1d(np.asarray(z_A, dtype=float))
    a = W.bond_A
    L = lattice_vectors_A(a)
    i, j = np.meshgrid(np.arange(grid), np.arange(grid), indexing="ij")
    d = (i[..., None] * L[0] + j[..., None] * L[1]) / grid
    B = 2.0 * math.pi * np.linalg.inv(L).T
    m = np.fft.fftfreq(grid, 1.0 / grid).round().astype(int)
    M, N = np.meshgrid(m, m, indexing="ij")
    G = M[..., None] * B[0] + N[..., None] * B[1]
    G1 = 4.0 * math.pi / (3.0 * a)
    g2 = np.round((G**2).sum(-1) / G1**2, 6)
    levels = np.unique(g2[g2 > 0])[:n_shells]
    if levels.size < n_shells:
        raise FitError(f"harmonics = {n_shells}: a {grid} x {grid} grid resolves only {levels.size} shells")
    e_ab = np.empty(z.size)
    U = np.empty((z.size, n_shells))
    for iz, zz in enumerate(z):
        E = W.bilayer_meV_per_atom(d[..., 0], d[..., 1], zz)
        C = np.fft.fft2(E).real / grid**2
        for k, lev in enumerate(levels):
            U[iz, k] = 2.0 * C[g2 == lev].mean()
        e_ab[iz] = float(W.stacking_meV_per_atom("AB", zz))
    return e_ab, U, levels


# --- the per-atom field as a Fourier series (atomistic.substrate_field) ---------------------------------------

#: heights of the z-samples (Angstrom): dense where the ribbon sits (the repulsive wall and the minimum), coarser
#: where W and its corrugation are smooth; the last one is the cutoff (W = 0 beyond)
FIELD_Z_STEPS_A = ((2.2, 0.02), (6.0, 0.05), (10.0, 0.1))


def field_heights_A(rcut_A: float) -> np.ndarray:
    """(nz,) the sample heights of :func:`substrate_field_mapping` up to rcut_A (see FIELD_Z_STEPS_A)."""
    edges = [z for z, _ in FIELD_Z_STEPS_A] + [rcut_A]
    parts = []
    for (lo, h), hi in zip(FIELD_Z_STEPS_A, edges[1:]):
        if hi > lo:
            n = max(int(math.ceil((hi - lo) / h - 1e-9)), 1)
            parts.append(np.linspace(lo, hi, n + 1)[:-1])
    return np.append(np.concatenate(parts), rcut_A)


def _orbit_images(g) -> set:
    """g's orbit under the sheet's point group about a hexagon centre (6-fold rotations, mirrors), rounded."""
    out = set()
    for k in range(6):
        c, s = math.cos(k * math.pi / 3), math.sin(k * math.pi / 3)
        for mx in (1.0, -1.0):
            out.add((round(c * mx * g[0] - s * g[1], 6), round(s * mx * g[0] + c * g[1], 6)))
    return out


def substrate_field_mapping(W: AtomMonolayer, grid: int = 24, tol_meV: float = 1e-6, z_check_A: float = 2.8,
                            z_A=None) -> dict:
    """The numbers of :class:`atomistic.substrate_field.SubstrateField` for the atom-monolayer energy W_DC.

    At each height a ``grid`` x ``grid`` sampling of the primitive cell gives the Fourier coefficients c_G(z)
    of W_DC (real: W is even about the hexagon centre at the origin); W = c_0 + sum over one of each +-G of
    2 c_G cos(G . r).  The vectors are grouped into orbits of the point group (the shells |G|^2 = const, but
    |G|^2 = 49 G1^2 holds two orbits); an orbit is kept when its largest contribution above z_check_A,
    max |2 c_G| times its number of half-star vectors, exceeds tol_meV, and only orbits lying wholly inside
    the grid's frequencies are used (24 x 24: |G|^2 <~ 90 G1^2; KC's are < 1e-6 meV beyond ~40 G1^2 at 2.8 A).
    Returns plain lists (eV, Angstrom), the sheet's frame (x zigzag, hexagon centre at the origin).
    """
    if not isinstance(grid, int) or grid < 8 or grid % 2:
        raise FitError(f"grid = {grid!r}: must be an even integer >= 8")
    z = field_heights_A(W.variant.rcut_A) if z_A is None else np.asarray(z_A, float)
    L = lattice_vectors_A(W.bond_A)
    i, j = np.meshgrid(np.arange(grid), np.arange(grid), indexing="ij")
    d = (i[..., None] * L[0] + j[..., None] * L[1]) / grid
    E = W.energy_meV(d[..., 0][None], d[..., 1][None], z[:, None, None])      # (nz, grid, grid)
    C = np.fft.fft2(E, axes=(1, 2)) / grid**2
    imag = float(np.abs(C.imag).max())
    if imag > 1e-8 * max(float(np.abs(C.real).max()), 1.0):
        raise FitError(f"the field is not even about the hexagon centre (imaginary Fourier part {imag:.2e} meV)")
    C = C.real
    B = 2.0 * math.pi * np.linalg.inv(L).T            # rows b1, b2: b_k . a_l = 2 pi delta_kl
    m = np.fft.fftfreq(grid, 1.0 / grid).round().astype(int)
    orbits: dict = {}
    for a in range(grid):
        for b in range(grid):
            if m[a] == 0 and m[b] == 0:
                continue
            g = m[a] * B[0] + m[b] * B[1]
            orbits.setdefault(min(_orbit_images(g)), []).append((a, b, g))
    half = grid // 2
    G1 = 4.0 * math.pi / (3.0 * W.bond_A)
    keep = z >= z_check_A
    shells = []
    for key, members in orbits.items():
        # the orbit's 6 or 12 images must all be frequencies of the grid (else the star is cut by aliasing)
        if (len(members) != len(_orbit_images(members[0][2]))
                or any(abs(m[a]) >= half or abs(m[b]) >= half for a, b, _ in members)):
            continue
        cs = np.array([C[:, a, b] for a, b, _ in members])
        if np.ptp(cs, axis=0).max() > 1e-9 * max(float(np.abs(C).max()), 1.0):
            raise FitError("the field's Fourier coefficients differ over an orbit: not six-fold symmetric")
        c = cs.mean(axis=0)
        hs = [g for _, _, g in members if g[0] > 1e-9 or (abs(g[0]) <= 1e-9 and g[1] > 0)]
        amp = 2.0 * c
        if float(np.abs(amp[keep]).max()) * len(hs) <= tol_meV:
            continue
        shells.append((float(np.dot(hs[0], hs[0])) / G1**2, amp, hs))
    shells.sort(key=lambda t: t[0])
    g_list, g_shell = [], []
    for k, (_, _, hs) in enumerate(shells):
        g_list += [list(map(float, g)) for g in hs]
        g_shell += [k] * len(hs)
    # the tilt derivative dW/dt (odd about the hexagon centre): sum over one of each +-G of s_G(z) sin(G . r),
    # s_G = -2 Im(its Fourier coefficient), a vector per G (the same vectors as W's)
    T = W.tilt_gradient_meV(d[..., 0][None], d[..., 1][None], z[:, None, None])     # (nz, grid, grid, 2)
    CT = np.fft.fft2(T, axes=(1, 2)) / grid**2
    index = {(round(float(g[0]), 6), round(float(g[1]), 6)): (a, b) for ms in orbits.values() for a, b, g in ms}
    tilt = np.zeros((len(z), len(g_list), 2))
    for k, g in enumerate(g_list):
        a, b = index[(round(g[0], 6), round(g[1], 6))]
        tilt[:, k, :] = -2.0 * CT[:, a, b, :].imag
    amp = np.column_stack([s[1] for s in shells]) if shells else np.zeros((len(z), 0))
    v = W.variant
    return {"format": "gnrvdw substrate field 1", "z_A": z.tolist(), "w0_eV": (MEV_IN_EV * C[:, 0, 0]).tolist(),
            "amp_eV": (MEV_IN_EV * amp).tolist(), "g_per_A": g_list, "g_shell": g_shell, "origin_A": [0.0, 0.0],
            "lattice_A": L.tolist(), "bond_A": W.bond_A, "tilt_eV": (MEV_IN_EV * tilt).tolist(),
            "normal_cutoff_A": W.kc.rcut_normal_A,
            "info": {"kc_source": W.kc.source, "variant": v.name, "rcut_A": v.rcut_A, "taper": v.taper,
                     "grid": grid, "tol_meV": tol_meV, "z_check_A": z_check_A,
                     "shells_G2_over_G1sq": [round(s[0], 6) for s in shells],
                     "frame": "sheet: x zigzag, hexagon centre at the origin, sheet at z = 0"}}

