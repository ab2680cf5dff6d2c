"""Structured rectangular mesh of the sheet: nodes on a grid, bilinear (Q1) cells.

The sheet occupies x in [0, L] (x = axial; x = 0 the tail edge, x = L the pulled edge) and
y in [-b/2, b/2] (lateral).  Node (i, j), i = 0..nx along x, j = 0..ny across y, has index
``k = i (ny + 1) + j``: the width runs fastest, so the dofs of one cross-section are contiguous and
a fill-reducing ordering of the sparse Hessian has little to do for a narrow sheet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class Grid:
    length_nm: float
    width_nm: float
    nx: int  # cells along x
    ny: int  # cells across y

    def __post_init__(self):
        if not (self.length_nm > 0 and self.width_nm > 0):
            raise ParameterError(f"plate mesh: length_nm = {self.length_nm!r}, width_nm = {self.width_nm!r}: must be > 0")
        if self.nx < 2 or self.ny < 1:
            raise ParameterError(f"plate mesh: nx = {self.nx!r} (>= 2), ny = {self.ny!r} (>= 1)")

    @property
    def hx(self) -> float:
        return self.length_nm / self.nx

    @property
    def hy(self) -> float:
        return self.width_nm / self.ny

    @property
    def n_nodes(self) -> int:
        return (self.nx + 1) * (self.ny + 1)

    @property
    def n_cells(self) -> int:
        return self.nx * self.ny

    def xy(self) -> np.ndarray:
        """(n_nodes, 2) reference positions (x, y), nm."""
        x = np.linspace(0.0, self.length_nm, self.nx + 1)
        y = np.linspace(-0.5 * self.width_nm, 0.5 * self.width_nm, self.ny + 1)
        X, Y = np.meshgrid(x, y, indexing="ij")
        return np.stack([X.ravel(), Y.ravel()], axis=1)

    def node(self, i, j):
        return np.asarray(i) * (self.ny + 1) + np.asarray(j)

    def cells(self) -> np.ndarray:
        """(n_cells, 4) node indices, counter-clockwise from (i, j): (i,j), (i+1,j), (i+1,j+1), (i,j+1)."""
        i, j = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="ij")
        i, j = i.ravel(), j.ravel()
        return np.stack([self.node(i, j), self.node(i + 1, j), self.node(i + 1, j + 1), self.node(i, j + 1)], axis=1)

    def edge(self, i: int) -> np.ndarray:
        """Node indices of the cross-section x = x_i (i = nx: the pulled edge)."""
        return self.node(i, np.arange(self.ny + 1))


def grid_for(length_nm: float, width_nm: float, h_nm: float, min_across: int = 2, strip_nm: float = 0.0) -> Grid:
    """Cells of size <= h_nm along x; across the width at least ``min_across`` cells and hy <= hx.

    strip_nm > 0: the cells along x are also sized so that a whole number of them spans strip_nm (the grip
    strip: ceil(strip_nm / h_nm) cells of strip_nm / k, to the rounding of L into whole cells, < h^2 / (2 L))."""
    if not (h_nm > 0 and math.isfinite(h_nm)):
        raise ParameterError(f"plate mesh: h_nm = {h_nm!r}: must be > 0")
    if strip_nm > 0:
        k = max(1, int(math.ceil(strip_nm / h_nm - 1e-9)))
        nx = max(2, int(round(length_nm * k / strip_nm)))
    else:
        nx = max(2, int(math.ceil(length_nm / h_nm - 1e-9)))
    hx = length_nm / nx
    ny = max(min_across, int(math.ceil(width_nm / hx - 1e-9)))
    return Grid(length_nm, width_nm, nx, ny)
