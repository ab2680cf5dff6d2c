"""The Newton minimiser's checkpoint state (atomistic.newton.NewtonMinimiser.state / restore), without LAMMPS.

A minimiser restored from its state (through an npz, as the run's checkpoint stores it) takes exactly the iterations
of the one that kept running: the same energy evaluations and the same states bit for bit; a fresh one does not.
The energy is a small elastic network on a corrugated substrate (springs between lattice neighbours, a cosine
corrugation), pulled by moving its held end: K is sparse, and the load steps reuse it."""

import io

import numpy as np
import pytest

from gnrvdw.atomistic.newton import Dofs, NewtonMinimiser


def _network():
    """A 12 x 3 triangular patch on the corrugation, pulled along x by its last column (the grip: its x the load,
    its y one rigid translation), the other atoms free in x and y.  Returns (evaluate, call counter, dofs, x0)."""
    nx, ny = 12, 3
    x0 = np.array([[i + 0.5 * (j % 2), 0.87 * j, 0.0] for j in range(ny) for i in range(nx)])
    d = np.linalg.norm(x0[:, None] - x0[None], axis=2)
    pairs = np.argwhere(np.triu((d > 0) & (d < 1.1)))
    r0 = d[pairs[:, 0], pairs[:, 1]]
    calls = [0]

    def evaluate(x):
        calls[0] += 1
        v = x[pairs[:, 1]] - x[pairs[:, 0]]
        r = np.linalg.norm(v, axis=1)
        e = 0.5 * 20.0 * ((r - r0) ** 2).sum() + 0.3 * (1 - np.cos(2 * np.pi * x[:, 0])).sum()
        f = np.zeros_like(x)
        t = (20.0 * (r - r0) / r)[:, None] * v
        np.add.at(f, pairs[:, 0], t)
        np.add.at(f, pairs[:, 1], -t)
        f[:, 0] -= 0.3 * 2 * np.pi * np.sin(2 * np.pi * x[:, 0])
        f[:, 2] = 0.0
        return float(e), f

    col = np.arange(len(x0)) % nx
    free = np.flatnonzero(col < nx - 1)
    grip = np.flatnonzero(col == nx - 1)
    # the free atoms' x and y, the grip one rigid body along y (its x is the load)
    return evaluate, calls, Dofs(np.repeat(free, 2), np.tile([0, 1], len(free)), [(grip, 1)]), x0


def _step(x, k):
    """Load step k: the grip (the last column) moved along x to 0.04 k (from the previous state x)."""
    y = x.copy()
    grip = np.arange(len(x)) % 12 == 11
    y[grip, 0] += 0.04 * k - (x[grip, 0].mean() - (11 + 0.5 * (np.arange(3) % 2)).mean())
    return y


def _converged(dofs):
    return lambda f: float(np.abs(dofs.force(f)).max()) <= 1e-6


def _through_npz(state: dict) -> dict:
    buf = io.BytesIO()
    np.savez(buf, **{k: np.asarray(v) for k, v in state.items()})
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def test_a_restored_minimiser_takes_the_same_iterations_as_the_one_that_kept_running():
    evaluate, calls, dofs, x0 = _network()
    conv = _converged(dofs)
    a = NewtonMinimiser(evaluate, dofs)
    x = x0
    for k in range(1, 4):
        ok, it, e, f, x = a.solve(_step(x, k), conv)
        assert ok
    state = _through_npz(a.state())
    assert not a.stale and bool(state["has_factor"]) and len(state["pairs_rho"]) > 0
    # K is stored sparse: the springs couple only neighbours
    assert len(state["K_data"]) < 0.3 * dofs.n ** 2
    b = NewtonMinimiser(evaluate, dofs)
    b.restore(state)
    fresh = NewtonMinimiser(evaluate, dofs)
    runs = {}
    for name, m in (("kept", a), ("restored", b), ("fresh", fresh)):
        calls[0] = 0
        y, out = x, []
        for k in range(4, 7):
            ok, it, e, f, y = m.solve(_step(y, k), conv)
            assert ok
            out.append((it, e, y))
        runs[name] = (calls[0], out, m.hessians)
    (ca, oa, ha), (cb, ob, hb), (cf, of, _) = runs["kept"], runs["restored"], runs["fresh"]
    assert cb == ca and hb == ha
    for (ia, ea, ya), (ib, eb, yb) in zip(oa, ob):
        assert ia == ib and ea == eb and np.array_equal(ya, yb)
    # without the state the path differs (a stiffness recomputed at the first step, other iterates)
    assert cf != ca or any(not np.array_equal(ya, yf) for (_, _, ya), (_, _, yf) in zip(oa, of))


def test_a_stale_minimiser_without_a_factor_round_trips_and_a_foreign_state_is_refused():
    evaluate, _, dofs, x0 = _network()
    m = NewtonMinimiser(evaluate, dofs)
    state = _through_npz(m.state())
    assert m.stale and not bool(state["has_factor"]) and state["pairs_s"].shape == (0, dofs.n)
    r = NewtonMinimiser(evaluate, dofs)
    r.restore(state)
    assert r.stale and r._factor is None and r._pairs == []
    other = Dofs(dofs.atom[:-2], dofs.comp[:-2], dofs.groups)
    with pytest.raises(ValueError, match="coordinates"):
        NewtonMinimiser(evaluate, other).restore(state)
