"""The one honeycomb lattice: bonds, periodicity, stacking shifts and the frames of its users."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gnrvdw.atomistic import lattice

A = 1.42


def _neighbour_distances(xy, box=None):
    tree = cKDTree(xy, boxsize=box)
    d, _ = tree.query(xy, k=4)
    return d[:, 1:]


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.0, -A), (0.25 * A, 1.25 * A), (0.3, -0.7)])
def test_periodic_sheet_has_three_bonds_per_atom_and_the_graphene_density(shift):
    xy, (lx, ly) = lattice.rect_sheet_A(3, 2, A, shift)
    assert xy.shape == (24, 2)
    assert (xy >= 0).all() and (xy[:, 0] < lx).all() and (xy[:, 1] < ly).all()
    d = _neighbour_distances(xy, (lx, ly))
    np.testing.assert_allclose(d, A, rtol=0, atol=1e-12)
    assert len(xy) / (lx * ly) == pytest.approx(lattice.areal_density_per_A2(A), rel=1e-14)


def test_rectangle_disc_and_primitive_cell_are_the_same_lattice():
    L, b = lattice.lattice_vectors_A(A), lattice.basis_A(A)
    prim = {tuple(np.round(p, 9)) for p in (b[None] + (np.arange(-6, 7)[:, None, None] * L[0]
                                                       + np.arange(-6, 7)[:, None, None, None] * L[1])).reshape(-1, 2)}
    rect = lattice.rect_points_A(-4.0, 4.0, -4.0, 4.0, A)
    disc = lattice.disc_points_A(4.0, A)
    assert {tuple(np.round(p, 9)) for p in rect} <= prim and {tuple(np.round(p, 9)) for p in disc} <= prim
    # the origin is a hexagon centre: its six atoms are a away
    np.testing.assert_allclose(np.sort(np.hypot(*disc.T))[:6], A, atol=1e-12)
    assert np.hypot(*disc.T).max() <= 4.0


def test_stacking_shifts_put_half_the_atoms_over_atoms_in_AB_and_BA():
    lower, box = lattice.rect_sheet_A(3, 2, A)
    tree = cKDTree(lower, boxsize=box)
    for name, over in (("AA", 1.0), ("AB", 0.5), ("BA", 0.5), ("SP", 0.0)):
        sx, sy = lattice.stacking_shift_A(name, A)
        upper = np.mod(lower + [sx, sy], box)
        d, _ = tree.query(upper)
        assert np.mean(d < 1e-9) == over, name
    assert lattice.stacking_shift_nm("SP", 0.142) == (0.5 * math.sqrt(3.0) * 0.142, 0.0)
    with pytest.raises(ValueError, match="stacking = 'XY'"):
        lattice.stacking_shift_A("XY", A)


def test_fold_is_a_lattice_translation_into_the_central_cell():
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-30, 30, (2, 200))
    xf, yf = lattice.fold_in_plane_A(x, y, A)
    L = lattice.lattice_vectors_A(A)
    n = np.linalg.solve(L.T, np.vstack([x - xf, y - yf]))
    np.testing.assert_allclose(n, np.round(n), atol=1e-9)
    f = np.linalg.solve(L.T, np.vstack([xf, yf]))
    assert (np.abs(f) <= 0.5 + 1e-12).all()
