"""Sliding of a narrow ribbon (Secs. 3.2, 5.2): closed forms, the paper's FEM values, length dependence,
the symmetric saddle of the unconstrained armchair slide, energy balance, mesh convergence."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec, uniform
from gnrvdw.continuum.solver import LoadPath, SolverOptions, minimize, solve_path
from gnrvdw.validation.report.claims import CLAIMS as CL

A = 0.142  # bond length (nm)
FX = cf.F_x_max_eV_per_nm(1.0)
FY = cf.F_y_max_eV_per_nm(1.0)


def slide(L, angle=0.0, lateral="free", normal="free", end=0.3, step=0.0025):
    model, path, info = build(Case(L, 1.0, angle, "slide", end, lateral=lateral, normal=normal))
    states = solve_path(model, path, SolverOptions(step_nm=step))
    d = np.array([s.t for s in states])
    F = np.array([s.reaction[0] for s in states])
    return model, path, states, d, F


def peaks(d, F, frac=0.8):
    """Positions and values of the local maxima at least frac x the largest."""
    i = np.flatnonzero((F[1:-1] > F[:-2]) & (F[1:-1] >= F[2:])) + 1
    i = i[F[i] >= frac * F.max()]
    return d[i], F[i]


def fwhm(s, e):
    k = int(np.argmax(e))
    half = 0.5 * e[k]
    j = k
    while j > 0 and e[j] > half:
        j -= 1
    m = k
    while m < len(e) - 1 and e[m] > half:
        m += 1
    left = np.interp(half, [e[j], e[j + 1]], [s[j], s[j + 1]])
    right = np.interp(half, [e[m], e[m - 1]], [s[m], s[m - 1]])
    return right - left


# ------------------------------------------------------------------ constrained 1D sliding (Figs 4-7)

def test_constrained_zigzag_normal_fixed_follows_eq21_22():
    model, path, states, d, F = slide(150.0, 0.0, "fixed", "fixed", end=0.4)
    i = int(np.argmax(F))
    assert F[i] == pytest.approx(FX, **CL["fig4:peak"].tol)  # Eq (22)
    assert d[i] == pytest.approx(CL["fig4:peak_at"].paper, **CL["fig4:peak_at"].tol)  # at sqrt(3) a / 2
    # before the peak the curve is Eq (21) of the infinitely long ribbon
    sel = d < 0.11
    assert np.allclose(F[sel], cf.F_x_eV_per_nm(d[sel], 1.0), rtol=0.02, atol=0.01 * FX)
    dp, _ = peaks(d, F)
    # period sqrt(3) a
    assert len(dp) == 2 and dp[1] - dp[0] == pytest.approx(CL["fig4:period"].paper, **CL["fig4:period"].tol)
    assert all(s.stable for s in states)


def test_constrained_zigzag_normal_free_is_about_10_percent_lower_with_a_1p5_percent_soliton():
    model, path, states, d, F = slide(150.0, 0.0, "fixed", "free", end=0.26)
    assert CL["fig4a:peak"].lo < F.max() / FX < CL["fig4a:peak"].hi  # Fig. 4a: ~10 % lower
    # the soliton that forms at delta = sqrt(3) a (Fig. 4d point 3-4): peak strain ~1.5 %, FWHM ~14 nm
    k = int(np.argmin(abs(d - math.sqrt(3) * A)))
    st = states[k]
    e = model.axial_strain(st.q, path.end(st.t))
    assert e.max() == pytest.approx(CL["fig4d:max_strain"].paper, **CL["fig4d:max_strain"].tol)
    assert e.max() < cf.eps_xm()                                      # below Eq (20): normal relaxation
    assert fwhm(model.spec.nodes_nm, e) == pytest.approx(CL["fig4d:fwhm"].paper, **CL["fig4d:fwhm"].tol)
    w_end = [model.full(s.q, path.end(s.t))[-1, 2] for s in states]
    assert 0.05 * A < max(np.abs(w_end)) < 0.2 * A                    # Fig. 4b: |u_z| ~ 0.1 a


def test_constrained_armchair_normal_fixed_follows_eq31_32():
    model, path, states, d, F = slide(60.0, 90.0, "fixed", "fixed", end=0.6)
    i = int(np.argmax(F[d < 0.3]))
    assert F[i] == pytest.approx(FY, **CL["fig6:peak"].tol)  # Eq (32)
    assert d[i] == pytest.approx(CL["fig6:peak_at"].paper, **CL["fig6:peak_at"].tol)  # primary peak at delta = a (AA)
    # secondary peak ~ Fy^max / 3 near 2.5 a (saddle point)
    sec = (d > 2.1 * A) & (d < 2.9 * A)
    assert F[sec].max() == pytest.approx(FY / 3, rel=0.05)
    dp, _ = peaks(d, F)
    # period 3a
    assert len(dp) == 2 and dp[1] - dp[0] == pytest.approx(CL["fig6:period"].paper, **CL["fig6:period"].tol)


def test_constrained_armchair_normal_free_is_about_20_percent_lower():
    model, path, states, d, F = slide(60.0, 90.0, "fixed", "free", end=0.2)
    assert CL["fig6a:peak"].lo < F.max() / FY < CL["fig6a:peak"].hi


# ------------------------------------------------------------------ unconstrained sliding (Figs 8-11)

@pytest.mark.slow
def test_unconstrained_zigzag_snake_sliding():
    model, path, states, d, F = slide(150.0, 0.0, end=0.3)
    assert F.max() / FX == pytest.approx(CL["fig8:peak"].paper, **CL["fig8:peak"].tol)  # Fig. 8a
    assert F.max() < 1.03 * cf.F_x_unconstrained_eV_per_nm(np.linspace(0, 0.2, 400), 1.0).max()  # <= Eq (36)
    dp, _ = peaks(d, F)
    # period sqrt(3)a/2
    assert len(dp) >= 2 and dp[1] - dp[0] == pytest.approx(CL["fig8:period"].paper, **CL["fig8:period"].tol)
    v_end = np.array([model.full(s.q, path.end(s.t))[-1, 1] for s in states])
    assert v_end.min() > -0.01 * A and v_end.max() < 0.5 * A * 1.03   # Fig. 8b: between 0 and a/2
    assert v_end.max() > 0.4 * A
    assert all(s.stable for s in states)


@pytest.mark.slow
def test_unconstrained_armchair_leaves_the_symmetric_saddle_deterministically():
    model, path, states, d, F = slide(150.0, 90.0, end=0.5)
    v_end = np.array([model.full(s.q, path.end(s.t))[-1, 1] for s in states])
    # the straight path is a symmetric saddle (no lateral gradient): a solver that never looks at negative
    # curvature stays on it and reports the constrained peak ~0.81 Fy^max (same model, lateral fixed)
    i1 = int(np.argmax(F[d < 0.1]))
    assert F[i1] / FY < 0.5
    assert all(s.stable for s in states)
    # lateral jumps, all to +lateral (the documented side), between the discrete values n sqrt(3) a / 2
    # (Eq 37); each jump overshoots a little and settles back (Fig. 10b), by less than 0.1 a
    step_v = math.sqrt(3) * A / 2
    assert v_end.min() > -1e-6
    assert np.all(np.diff(v_end) > -0.1 * A)
    for d_at, n in ((0.02, 0), (0.2, 1), (0.42, 2), (0.5, 3)):
        assert v_end[np.argmin(abs(d - d_at))] == pytest.approx(n * step_v, abs=0.05 * A)
    # period 1.5 a (Fig. 10a)
    dp, fp = peaks(d, F, 0.9)
    assert len(dp) >= 2 and np.diff(dp).min() == pytest.approx(CL["fig10:period"].paper, **CL["fig10:period"].tol)
    # primary peak 0.458 Fy^max (Fig. 10a/12, issue: +-5 %).  It needs the grip of the paper's shells, whose
    # end edge is displaced as a whole and so cannot rotate in plane (grip_rotation "clamped", the default
    # for slides): the clamp delays the lateral jump past Eq (41)'s undelayed switch (Fy^max / 3)
    assert fp.max() / FY == pytest.approx(CL["fig10:peak"].paper, **CL["fig10:peak"].tol)
    # secondary peaks at Fy^max / 3 (Eq 41 / Fig. 10a)
    sec = F[(d > 0.12) & (d < 0.17)].max()
    assert sec / FY == pytest.approx(1 / 3, rel=0.05)


@pytest.mark.slow
def test_chiral_45_peak_is_about_half_fx_max():
    model, path, states, d, F = slide(150.0, 45.0, end=0.25)
    # Fig. 11a: F_theta^peak ~ 0.5 Fx^max
    assert F.max() / FX == pytest.approx(CL["fig11:peak"].paper, **CL["fig11:peak"].tol)


# ------------------------------------------------------------------ length dependence (Figs 5, 7, 12)

@pytest.mark.parametrize("L", [2.0, 5.0, 20.0, 150.0])
@pytest.mark.parametrize("lateral,normal", [("fixed", "fixed"), ("free", "free")])
def test_linear_sliding_stiffness_follows_eq27(L, lateral, normal):
    model, path, info = build(Case(L, 1.0, 0.0, "slide", 0.3, lateral=lateral, normal=normal))
    r = minimize(model, np.zeros(model.n_dofs), np.array([1e-5, 0.0, 0.0]), SolverOptions())
    assert r.reaction[0] / 1e-5 == pytest.approx(cf.K_x_eV_per_nm2(1.0, L), rel=0.03)
    # and the displacement profile is Eq (26)
    Q = model.full(r.q, [1e-5, 0, 0])
    s = model.spec.nodes_nm
    lx = cf.lambda_x_nm()
    u26 = r.reaction[0] * lx / (model.EA) * np.cosh(s / lx) / np.sinh(L / lx)
    assert np.allclose(Q[:, 0], u26, rtol=0.03, atol=0.01 * 1e-5)


def test_peak_force_flat_for_long_ribbons_and_rigid_flake_for_short():
    tau = cf.tau_xm_eV_per_nm3()
    pk = {}
    for L in (5.0, 20.0, 40.0):
        for lat in ("fixed", "free"):
            end = 0.25 if lat == "fixed" else 0.13
            pk[L, lat] = slide(L, 0.0, lat, "fixed" if lat == "fixed" else "free", end=end)[4].max()
    # flat for L > 20 nm (Figs 5b, 12): within 1 % of the L = 40 value (and of Eq 22 / 0.485 Fx^max)
    assert pk[20.0, "fixed"] == pytest.approx(pk[40.0, "fixed"], **CL["fig5:flat"].tol)
    assert pk[20.0, "free"] == pytest.approx(pk[40.0, "free"], **CL["fig12zz:flat"].tol)
    # short ribbons slide like rigid flakes: tau_xm b L constrained, 0.5 tau_xm b L unconstrained (Eq 35)
    assert pk[5.0, "fixed"] == pytest.approx(tau * 5.0, **CL["fig5:rigid5"].tol)
    assert pk[5.0, "free"] == pytest.approx(0.5 * tau * 5.0, **CL["fig12zz:rigid5"].tol)
    # ... and a 2 nm one even closer
    assert slide(2.0, 0.0, "fixed", "fixed", end=0.25)[4].max() == pytest.approx(tau * 2.0, **CL["fig5:rigid2"].tol)


# ------------------------------------------------------------------ energy balance and convergence

def test_energy_balance_work_equals_stored_plus_released():
    model, path, states, d, F = slide(150.0, 0.0, "fixed", "fixed", end=0.4)
    E = np.array([s.energy for s in states])
    W_steps = 0.5 * (F[1:] + F[:-1]) * np.diff(d)          # work of the grip, trapezoid
    slip = np.array([s.slip for s in states[1:]])
    assert slip.any()
    rel = np.array([s.released_eV for s in states[1:]])
    mismatch = W_steps - np.diff(E)                           # what each step did not store
    # smooth steps store all the work (forces are exact energy derivatives) ...
    assert np.abs(mismatch[~slip]).sum() < 1e-3 * np.abs(W_steps).sum()
    # ... slips release energy, never absorb it
    assert np.all(rel[slip] > 0)
    # total: work of the grip = stored energy + energy released at slips
    assert W_steps.sum() == pytest.approx(E[-1] - E[0] + rel[slip].sum(), rel=1e-3, abs=1e-3)


def test_mesh_convergence_orders():
    # peel force at delta_z = 0.8 nm (past the peak, front at lambda_z scale): linear interpolation of w
    # and one turning angle per node make the discrete energy O(h^2) -> observed order ~2
    def peel_force(h):
        m = RibbonModel(RibbonSpec(3.2, 1.0, uniform(3.2, h), 0, ("axial", "normal"), ("normal",)))
        return solve_path(m, LoadPath("normal", 0.8), SolverOptions(step_nm=0.8 / 12))[-1].reaction[2]
    f = [peel_force(h) for h in (0.1, 0.05, 0.025)]
    order = math.log2(abs(f[1] - f[0]) / abs(f[2] - f[1]))
    assert 1.7 < order < 2.3

    # constrained slide: the end force converges faster than O(h^2) (observed ~4: smooth soliton,
    # two-point Gauss rule) and is converged to 1e-5 at the auto mesh lambda_x / 5 ~ 1 nm
    def slide_force(h):
        m = RibbonModel(RibbonSpec(40.0, 1.0, uniform(40.0, h), 0, ("axial",), ("axial",)))
        return solve_path(m, LoadPath("axial", 0.12), SolverOptions(step_nm=0.01))[-1].reaction[0]
    g = [slide_force(h) for h in (4.0, 2.0, 1.0)]
    order_s = math.log2(abs(g[1] - g[0]) / abs(g[2] - g[1]))
    assert order_s > 2.0
    assert abs(g[2] - g[1]) / g[2] < 2e-4


@pytest.mark.slow
def test_plain_newton_stays_on_the_symmetric_saddle_ours_leaves_it():
    # unconstrained armchair: on the straight path the lateral gradient vanishes by symmetry (f is even in
    # the lateral displacement), so Newton without negative-curvature handling stays there, through states
    # that are saddles, and reports the laterally constrained peak (~0.81 Fy^max, as the issue measured)
    def run(**kw):
        model, path, info = build(Case(60.0, 1.0, 90.0, "slide", 0.2))
        states = solve_path(model, path, SolverOptions(step_nm=0.0025, **kw))
        F = np.array([s.reaction[0] for s in states])
        v = max(abs(model.full(s.q, path.end(s.t))[-1, 1]) for s in states)
        return F.max() / FY, v, states
    plain_peak, plain_v, plain_states = run(negative_curvature=False)
    assert plain_peak == pytest.approx(0.81, abs=0.01) and plain_v < 1e-9
    assert not all(s.stable for s in plain_states)        # it did stop on saddles
    peak, v, states = run()
    assert peak == pytest.approx(0.458, rel=0.05) and v > 0.5 * math.sqrt(3) * A / 2
    assert all(s.stable for s in states)


@pytest.mark.slow
def test_a_free_grip_rotation_lets_the_armchair_ribbon_jump_earlier():
    """The pulled end's in-plane rotation matters for the symmetric bifurcation (and only there).

    With the end free to rotate the straight path loses stability earlier and the peak drops to 0.411
    Fy^max, between Eq (41)'s undelayed switch (1/3) and the clamped grip's 0.457; the zigzag slide, which
    has no symmetric saddle, hardly notices (0.486 free vs 0.489 clamped).
    """
    def peak(angle, rotation, L=60.0, end=0.2):
        model, path, info = build(Case(L, 1.0, angle, "slide", end, grip_rotation=rotation))
        assert info["grip_rotation"] == rotation
        return max(s.reaction[0] for s in solve_path(model, path, SolverOptions(step_nm=0.0025)))
    assert peak(90.0, "free") / FY == pytest.approx(0.411, abs=0.01)
    assert peak(90.0, "clamped") / FY == pytest.approx(0.457, abs=0.01)
    zz = [peak(0.0, r, end=0.15) / FX for r in ("free", "clamped")]
    assert zz[0] == pytest.approx(0.485, rel=0.04) and zz[1] == pytest.approx(0.485, rel=0.04)
    assert abs(zz[1] - zz[0]) < 0.01


def test_branch_choice_is_deterministic():
    # the symmetric saddle is left on the documented side; two runs are identical to the last bit
    runs = [slide(30.0, 90.0, end=0.08) for _ in range(2)]
    assert np.array_equal(runs[0][4], runs[1][4])
    v = [np.array([r[0].full(s.q, r[1].end(s.t))[-1, 1] for s in r[2]]) for r in runs]
    assert np.array_equal(v[0], v[1]) and v[0].max() > 0.1   # jumped, to +lateral


def test_mesh_convergence_of_the_peel_peak_force():
    # the peak itself (parabola through the 5 points around the maximum of a fine load grid): the
    # observed order on coarse meshes is ~2.9 (pre-asymptotic, above the O(h^2) of the energy), and at the
    # auto mesh lambda_z / 5 = 0.064 nm the peak is converged to < 1e-5
    def peak(h):
        m = RibbonModel(RibbonSpec(3.2, 1.0, uniform(3.2, h), 0, ("axial", "normal"), ("normal",)))
        st = solve_path(m, LoadPath("normal", 0.2), SolverOptions(step_nm=0.0025))
        F = np.array([s.reaction[2] for s in st])
        d = np.array([s.t for s in st])
        i = int(np.argmax(F))
        c = np.polyfit(d[i - 2:i + 3], F[i - 2:i + 3], 2)
        return c[2] - c[1] ** 2 / (4 * c[0])
    f = [peak(h) for h in (0.4, 0.2, 0.1, 0.05)]
    order = math.log2(abs(f[1] - f[0]) / abs(f[2] - f[1]))
    assert 2.0 < order < 4.0
    assert abs(f[3] - f[2]) / f[3] < 2e-5
