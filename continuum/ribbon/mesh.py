"""1D meshes along the ribbon axis: uniform, or graded (fine only where the ribbon peels).

A mesh is just the sorted array of node positions ``s_nm`` (shape (n,)), from the
tail (s = 0) to the pulled end (s = L).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError


def uniform(length_nm: float, h_nm: float) -> np.ndarray:
    """Nodes at spacing <= h_nm over [0, L]; shape (n,), n >= 3."""
    if not (length_nm > 0 and h_nm > 0):
        raise ParameterError(f"mesh: length_nm = {length_nm!r}, h_nm = {h_nm!r}: must be > 0")
    n_el = max(2, int(math.ceil(length_nm / h_nm - 1e-9)))
    return np.linspace(0.0, length_nm, n_el + 1)


def graded(length_nm: float, h_coarse_nm: float, h_fine_nm: float, fine_from_nm: float,
           growth: float = 1.25) -> np.ndarray:
    """Fine spacing h_fine on [fine_from, L], growing geometrically (ratio <= growth) to h_coarse toward the tail.

    Used where only the pulled end's neighbourhood peels (peel-fixed, slide-lifted):
    the peel front needs ~lambda_z/5, the rest only ~lambda_x/10.
    """
    if h_fine_nm >= h_coarse_nm or fine_from_nm <= 0:
        return uniform(length_nm, min(h_fine_nm, h_coarse_nm) if fine_from_nm <= 0 else h_coarse_nm)
    fine = uniform(length_nm - fine_from_nm, h_fine_nm) + fine_from_nm
    nodes = [fine[0]]
    h = h_fine_nm
    x = fine[0]
    while x > 0:
        h = min(h * growth, h_coarse_nm)
        x = x - h
        nodes.append(x)
    if len(nodes) > 1:
        # stretch the graded part so that it ends exactly at 0 (spacings scale uniformly)
        nodes = np.array(nodes[::-1])
        x0 = fine[0]
        span = x0 - nodes[0]
        nodes = x0 - (x0 - nodes) * (x0 / span)
        nodes[0] = 0.0
        # merge an extremely short first element created by the rescale
        if len(nodes) > 2 and nodes[1] - nodes[0] < 0.3 * h_fine_nm:
            nodes = np.delete(nodes, 1)
        return np.concatenate([nodes[:-1], fine])
    return fine
