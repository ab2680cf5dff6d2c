"""Peeling (Secs. 3.1, 5.1), peeling with the end fixed (5.3.1) and sliding with a lifted end (5.3.2)."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.solver import SolverOptions, minimize, solve_path
from gnrvdw.units import EV_PER_NM_IN_NN as NN
from gnrvdw.validation.report.claims import CLAIMS as CL

Z0 = 0.334
G0B = cf.F_z_steady_eV_per_nm(1.0)  # Gamma0 b, eV/nm
FX = cf.F_x_max_eV_per_nm(1.0)


def run(case, step):
    model, path, info = build(case)
    states = solve_path(model, path, SolverOptions(step_nm=step))
    d = np.array([path.controlled(s.t) for s in states])
    R = np.array([s.reaction for s in states])
    return model, path, states, d, R


@pytest.mark.slow
def test_peel_L7_fig3():
    model, path, states, d, R = run(Case(7.0, 1.0, 0.0, "peel", 6.0), 0.01)
    F = R[:, 2]
    # initial stiffness: the solver refines the first steps (step/16), the first secant is the slope;
    # Eq (14) and the paper's 14.4 N/m (the traction stiffens by ~8.5 uz/z0, so only tiny steps see it)
    K0 = F[1] / d[1] * NN
    assert K0 == pytest.approx(CL["fig3:K0"].paper, **CL["fig3:K0"].tol)
    assert K0 == pytest.approx(cf.K_z_eV_per_nm2(1.0, 7.0) * NN, rel=0.03)
    i = int(np.argmax(F))
    assert F[i] == pytest.approx(CL["fig3:peak"].paper * G0B, **CL["fig3:peak"].tol)  # peak ~2 Gamma0 b
    assert d[i] == pytest.approx(CL["fig3:peak_at"].paper * Z0, **CL["fig3:peak_at"].tol)  # at delta_z ~0.41 z0
    plateau = np.median(F[(d > 3.0) & (d < 5.0)])
    assert plateau == pytest.approx(G0B, **CL["fig3:plateau"].tol)  # Eq (15), Rivlin
    assert all(s.stable for s in states) and not any(s.slip for s in states)
    # the detached part is vertical (90-degree peel) and the adhered part has not slid (Sec. 5.1)
    ang = model.segment_angles_deg(states[-1].q, path.end(states[-1].t))
    assert np.median(ang[-20:]) == pytest.approx(90.0, abs=1.0)
    assert abs(model.full(states[-1].q, path.end(states[-1].t))[0, 0]) < 0.02 * 0.142


def test_peel_force_vanishes_after_complete_peel_off():
    L = 3.0
    model, path, states, d, R = run(Case(L, 1.0, 0.0, "peel", L + 1.0), 0.01)
    F = R[:, 2]
    assert F[d >= L + 0.9].max() < 0.01 * G0B
    assert all(s.stable for s in states)


@pytest.mark.parametrize("L", [0.5, 1.0, 5.0, 10.0])
def test_linear_peel_stiffness_follows_eq14(L):
    model, path, info = build(Case(L, 1.0, 0.0, "peel", 1.0))
    r = minimize(model, np.zeros(model.n_dofs), np.array([0.0, 0.0, 1e-5]), SolverOptions())
    assert r.reaction[2] / 1e-5 == pytest.approx(cf.K_z_eV_per_nm2(1.0, L), rel=0.01)


def test_peel_stiffness_and_peak_independent_of_length_above_5nm_smaller_below_1nm():
    out = {}
    for L in (0.5, 5.0, 10.0):
        model, path, states, d, R = run(Case(L, 1.0, 0.0, "peel", 0.3), 0.005)
        out[L] = (R[1, 2] / d[1], R[:, 2].max())
    assert out[5.0][0] == pytest.approx(out[10.0][0], **CL["fig3b:K_flat"].tol)
    assert out[5.0][1] == pytest.approx(out[10.0][1], **CL["fig3b:peak_flat"].tol)
    assert out[0.5][0] < CL["fig3b:K_short"].below * out[10.0][0]  # Fig. 3b: stiffness drops below ~1 nm
    assert out[0.5][1] < CL["fig3b:peak_short"].below * out[10.0][1]  # and so does the peak


@pytest.mark.slow
def test_peel_fixed_zigzag_fig15_stick_slip_and_critical_angle():
    model, path, states, d, R = run(Case(100.0, 1.0, 0.0, "peel-fixed", 0.8), 0.005)
    # same initial stiffness as the peel
    assert R[1, 2] / d[1] * NN == pytest.approx(CL["fig15:K0"].paper, **CL["fig15:K0"].tol)
    slips = [k for k, s in enumerate(states) if s.slip]
    # first slip at delta_z ~0.6 nm
    assert slips and CL["fig15:first_slip"].lo < d[slips[0]] < CL["fig15:first_slip"].hi
    i = int(np.argmax(R[:, 2]))                                       # the peak before the slips
    assert d[i] < d[slips[-1]]
    # F_z^peak ~1.2 nN (Eq 45)
    assert R[i, 2] * NN == pytest.approx(CL["fig15:Fz_peak"].paper, **CL["fig15:Fz_peak"].tol)
    # axial reaction ~ the unconstrained slide peak 0.485 Fx^max: measured 0.507 (converged in mesh); the
    # end's lateral motion is fixed here, which stiffens the snake-like relaxation near the grip a little
    assert R[i, 0] / FX == pytest.approx(CL["fig15:Fx_at_peak"].paper, **CL["fig15:Fx_at_peak"].tol)
    # the force is along the detached part (Eq 42); its angle at the last equilibrium before the first slip
    # (where the forces drop; the later, larger release is the soliton leaving at the tail) is the critical
    # angle: measured 24.1 deg (22.2 deg at the F_z peak, which comes slightly before the slip)
    k = slips[0]
    theta = math.degrees(math.atan2(R[k - 1, 2], R[k - 1, 0]))
    assert theta == pytest.approx(CL["fig15:theta_c"].paper, **CL["fig15:theta_c"].tol)  # Eq (44), Fig. S11b
    assert theta == pytest.approx(cf.critical_angle_deg(R[k - 1, 0], 1.0), **CL["eq44:self"].tol)
    assert R[slips[0], 2] < 0.8 * R[i, 2]                            # the peel force drops at the slip
    assert all(s.stable for s in states)


@pytest.mark.slow
def test_peel_fixed_armchair_fig16_two_peak_levels():
    model, path, states, d, R = run(Case(100.0, 1.0, 90.0, "peel-fixed", 2.0), 0.005)
    pre = [R[k - 1, 2] * NN for k, s in enumerate(states) if s.slip]
    # primary (0.458 Fy^max family)
    assert max(pre) == pytest.approx(CL["fig16:primary"].paper, **CL["fig16:primary"].tol)
    # secondary (Fy^max / 3 family)
    assert any(abs(p - CL["fig16:secondary"].paper) < CL["fig16:secondary"].abs for p in pre[1:])


@pytest.mark.slow
def test_slide_lifted_zigzag_fig17_peaks_like_unconstrained_slide_with_abrupt_drops():
    model, path, states, d, R = run(Case(100.0, 1.0, 0.0, "slide-lifted", 0.3, lift_nm=2.0), 0.005)
    on = np.array([path.controlled(s.t) > 0 for s in states])
    F = R[on, 0]
    # ~ the unconstrained slide peak
    assert F.max() / FX == pytest.approx(CL["fig17a:peak"].paper, **CL["fig17a:peak"].tol)
    drops = [states[k - 1].reaction[0] - states[k].reaction[0] for k, s in enumerate(states) if s.slip and on[k]]
    smooth = np.median(np.abs(np.diff(F)))
    assert drops and max(drops) > 0.2 * F.max() and max(drops) > 20 * smooth  # abrupt drops (Fig. 17a)
    # normal reaction peaks as in Fig. 15
    assert R[on, 2].max() * NN == pytest.approx(CL["fig17a:Fz"].paper, **CL["fig17a:Fz"].tol)
