"""The honeycomb lattice of graphene: one definition for every builder in the project.

Frame (the paper's Fig. A1a and Sec. 2.1): x along a zigzag direction, y along an armchair direction.
With bond length a the lattice is spanned by a1 = (sqrt3 a, 0) and a2 = (sqrt3 a / 2, 3 a / 2); the
reference lattice has a hexagon centre at the origin and the two-atom basis (0, a), (sqrt3 a / 2, a / 2).
Every other lattice in the project is this one translated: the ribbon/substrate builder
(:mod:`atomistic.builder`) puts an atom at the origin (the reference lattice shifted by the AB shift
(0, -a)); the elastic cells shift it off the box faces.

Stacking shifts (of an upper layer from AA, the (x, y) of Eq. A8): AA (0, 0), AB (0, -a), BA (0, +a),
SP (sqrt3 a / 2, 0).

Units: the functions take and return Angstrom (``*_A``; the LAMMPS files and the fitting work in
Angstrom) except :func:`stacking_shift_nm`.  This module imports nothing from the project.
"""

from __future__ import annotations

import math

import numpy as np

SQRT3 = math.sqrt(3.0)
#: stacking shifts of the upper layer from AA, in units of the bond a
STACKING_SHIFTS_BONDS = {"AA": (0.0, 0.0), "AB": (0.0, -1.0), "BA": (0.0, 1.0), "SP": (0.5 * SQRT3, 0.0)}


def lattice_vectors_A(bond_A: float) -> np.ndarray:
    """(2, 2): rows a1 = (sqrt3 a, 0), a2 = (sqrt3 a/2, 3a/2)."""
    return np.array([[SQRT3 * bond_A, 0.0], [0.5 * SQRT3 * bond_A, 1.5 * bond_A]])


def basis_A(bond_A: float) -> np.ndarray:
    """(2, 2): the two atoms of the primitive cell, (0, a) and (sqrt3 a/2, a/2); the origin is a hexagon centre."""
    return np.array([[0.0, bond_A], [0.5 * SQRT3 * bond_A, 0.5 * bond_A]])


def areal_density_per_A2(bond_A: float) -> float:
    """rho_s = 1/A0 = 4 / (3 sqrt3 a^2) atoms per A^2."""
    return 4.0 / (3.0 * SQRT3 * bond_A**2)


def stacking_shift_A(name: str, bond_A: float, allowed=tuple(STACKING_SHIFTS_BONDS)) -> tuple[float, float]:
    """In-plane shift (Angstrom) of the upper layer from AA for the stacking ``name`` (one of ``allowed``)."""
    if name not in allowed:
        raise ValueError(f"stacking = {name!r}: allowed: {', '.join(allowed)}")
    sx, sy = STACKING_SHIFTS_BONDS[name]
    return sx * bond_A, sy * bond_A


def stacking_shift_nm(name: str, bond_nm: float, allowed=tuple(STACKING_SHIFTS_BONDS)) -> tuple[float, float]:
    """The same as :func:`stacking_shift_A` with the bond and the shift in nm."""
    return stacking_shift_A(name, bond_nm, allowed)


def _wrap(v: np.ndarray, period: float) -> np.ndarray:
    """v translated by whole periods into [0, period); values a hair below a period wrap to ~0 (no ties)."""
    return v - period * np.floor(v / period + 1e-9)


def rect_cell_A(bond_A: float, shift_A=(0.0, 0.0)) -> tuple[np.ndarray, tuple[float, float]]:
    """The orthogonal 4-atom cell (sqrt3 a x 3a) of the lattice translated by ``shift_A``.

    Returns ((4, 2) positions wrapped into [0, sqrt3 a) x [0, 3a) and ordered by (x, y); (Lx, Ly)).
    """
    cx, cy = SQRT3 * bond_A, 3.0 * bond_A
    # the four atoms of the reference lattice in [0, sqrt3 a) x [0, 3a)
    pos = np.array([[0.0, bond_A], [0.5 * SQRT3 * bond_A, 0.5 * bond_A],
                    [0.5 * SQRT3 * bond_A, 2.5 * bond_A], [0.0, 2.0 * bond_A]])
    if shift_A[0] != 0.0 or shift_A[1] != 0.0:
        pos = pos + np.asarray(shift_A, float)
    pos = np.column_stack([_wrap(pos[:, 0], cx), _wrap(pos[:, 1], cy)])
    return pos[np.lexsort((pos[:, 1], pos[:, 0]))], (cx, cy)


def rect_sheet_A(nx: int, ny: int, bond_A: float, shift_A=(0.0, 0.0)) -> tuple[np.ndarray, tuple[float, float]]:
    """(4 nx ny, 2) positions of the nx x ny periodic supercell of :func:`rect_cell_A`; (Lx, Ly)."""
    pos, (lx, ly) = rect_cell_A(bond_A, shift_A)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    off = np.stack([i.ravel() * lx, j.ravel() * ly], axis=1)
    return (off[:, None, :] + pos[None, :, :]).reshape(-1, 2), (nx * lx, ny * ly)


def rect_points_A(xlo: float, xhi: float, ylo: float, yhi: float, bond_A: float, shift_A=(0.0, 0.0)) -> np.ndarray:
    """(n, 2) sites of the lattice translated by ``shift_A`` with xlo <= x < xhi, ylo <= y < yhi.

    Tiles :func:`rect_cell_A` from the origin, so a rectangle whose edges are whole cells from the origin
    holds an exactly periodic sheet.
    """
    cell, (cx, cy) = rect_cell_A(bond_A, shift_A)
    i = np.arange(math.floor(xlo / cx) - 1, math.ceil(xhi / cx) + 1)
    j = np.arange(math.floor(ylo / cy) - 1, math.ceil(yhi / cy) + 1)
    I, J = np.meshgrid(i, j, indexing="ij")
    origins = np.stack([I.ravel() * cx, J.ravel() * cy], axis=1)
    pts = (origins[:, None, :] + cell[None, :, :]).reshape(-1, 2)
    eps = 1e-6 * bond_A
    keep = (pts[:, 0] >= xlo - eps) & (pts[:, 0] < xhi - eps) & (pts[:, 1] >= ylo - eps) & (pts[:, 1] < yhi - eps)
    return pts[keep]


def disc_points_A(radius_A: float, bond_A: float) -> np.ndarray:
    """(M, 2) sites of the reference lattice within ``radius_A`` of the origin (a hexagon centre)."""
    L = lattice_vectors_A(bond_A)
    n = int(math.ceil(radius_A / (1.5 * bond_A))) + 2
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    cells = i.reshape(-1, 1) * L[0] + j.reshape(-1, 1) * L[1]
    pts = (cells[:, None, :] + basis_A(bond_A)[None, :, :]).reshape(-1, 2)
    return pts[np.einsum("ij,ij->i", pts, pts) <= radius_A**2]


def fold_in_plane_A(x, y, bond_A: float):
    """(x, y) translated by lattice vectors into the primitive cell centred on the origin (broadcast arrays)."""
    L = lattice_vectors_A(bond_A)
    inv = np.linalg.inv(L.T)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    f1 = inv[0, 0] * x + inv[0, 1] * y
    f2 = inv[1, 0] * x + inv[1, 1] * y
    f1 -= np.round(f1)
    f2 -= np.round(f2)
    return f1 * L[0, 0] + f2 * L[1, 0], f1 * L[0, 1] + f2 * L[1, 1]
