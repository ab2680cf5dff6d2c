"""The superlubric limit eps1 -> 0 (Sec. 5.3.1): no corrugation, so no sliding resistance.

At eps1 = 0 the in-plane landscape is flat: a slide is a rigid translation (force 0, energy constant), the
peel-fixed ribbon slides freely under the peel (theta_c -> 90 deg, Eq 44) and its force tends to Gamma0 b
(Eq 45 at F_x^peak = 0, which is Eq 15's steady peel force).  Down to a vanishing corrugation the recorded force
stays the derivative of the recorded energy (energy first: F = dE/d delta along every smooth branch).
"""

import math

import numpy as np
import pytest

from gnrvdw.continuum import InterfaceParams, ParameterError
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.solver import SolverOptions, solve_path
from gnrvdw.validation import analytic

IP0 = InterfaceParams(epsilon1_meV=0.0)
GAMMA0_B = IP0.gamma0_eV_per_nm2 * 1.0  # b = 1 nm, eV/nm


def _run(eps1, L, mode="slide", constraints="free", end=0.6, step=0.0025):
    case = Case(length_nm=L, width_nm=1.0, mode=mode, end_displacement_nm=end, lateral=constraints,
                normal=constraints if mode == "slide" else "free", interface=InterfaceParams(epsilon1_meV=eps1))
    model, path, info = build(case)
    states = solve_path(model, path, SolverOptions(step_nm=step))
    d = np.array([path.controlled(s.t) for s in states])
    return d, np.array([s.energy for s in states]), np.array([s.reaction for s in states]), states, info


def test_eps1_zero_is_accepted_and_negative_refused():
    assert IP0.u1e_eV_per_nm2 == 0.0
    with pytest.raises(ParameterError, match="epsilon1_meV = -0.1: must be >= 0"):
        InterfaceParams(epsilon1_meV=-0.1)


def test_closed_forms_take_their_limits_at_eps1_zero():
    b, L = 1.0, 150.0
    assert cf.tau_xm_eV_per_nm3(IP0) == 0.0 and cf.F_x_max_eV_per_nm(b, IP0) == 0.0 and cf.eps_xm(IP0) == 0.0
    assert cf.lambda_x_nm(IP0) == math.inf and cf.K_x_eV_per_nm2(b, L, IP0) == 0.0
    assert cf.critical_angle_deg(0.0, b, IP0) == 90.0                       # Eq 44: cos theta_c -> 0
    assert cf.F_z_peak_eV_per_nm(0.0, b, IP0) == pytest.approx(cf.F_z_steady_eV_per_nm(b, IP0))  # Eq 45 -> Eq 15, Gamma0 b
    # the limit is continuous: a tiny corrugation gives nearly the same angle and force
    fx = 0.485 * cf.F_x_max_eV_per_nm(b, InterfaceParams(epsilon1_meV=1e-9))
    assert cf.critical_angle_deg(fx, b, IP0) == pytest.approx(90.0, abs=0.1)
    q = {x.key: x.value for x in analytic.quantities(b, L, IP0)}
    assert q["theta_c_deg"] == 90.0 and q["F_xmax_nN"] == 0.0
    assert q["tau_ym_over_tau_xm"] == pytest.approx(
        cf.tau_ym_eV_per_nm3() / cf.tau_xm_eV_per_nm3(), rel=1e-12)  # a constant of Eq 3's shape, its limit at eps1 = 0
    js = analytic.as_json(analytic.quantities(b, L, IP0), b, L)
    assert js["lambda_x_nm"] is None  # JSON has no inf


@pytest.mark.parametrize("constraints", ["fixed", "free"])
@pytest.mark.slow
def test_slide_without_corrugation_is_a_free_translation(constraints):
    d, E, F, states, info = _run(0.0, 20.0, constraints=constraints)
    assert "L/20" in info["why"]  # the mesh: no lambda_x to resolve
    assert not any(s.slip for s in states)
    # |F| is at the energy's round-off: the line search cannot resolve a decrement below ~1e-14 |E|,
    # |E| ~ Gamma0 b L = 31 eV, which leaves ~1e-6 eV/nm in the grip force (1e-6 of Gamma0 b)
    assert np.abs(F[:, 0]).max() < 1e-5 * GAMMA0_B
    assert np.ptp(E) < 1e-12


@pytest.mark.parametrize("mode", ["peel", "peel-fixed"])
@pytest.mark.slow
def test_peel_without_corrugation_tends_to_gamma0_b(mode):
    """Eq 15 (peel) and Eq 45 with F_x^peak = 0 (peel-fixed): the force after the peel front has formed is
    Gamma0 b; peel-fixed's axial reaction vanishes (theta_c = 90 deg, Eq 44).  The transient peak at ~0.41 z0
    (Sec. 5.1, ~2 Gamma0 b) is the bending of the peel front and does not depend on eps1."""
    d, E, F, states, info = _run(0.0, 20.0, mode=mode, end=3.0, step=0.01)
    plateau = F[d > 2.0, 2]  # the detached part's bending adds a term that decays as the lift grows
    assert np.all(np.diff(plateau) < 0) and GAMMA0_B < plateau[-1] < 1.01 * GAMMA0_B
    assert np.abs(F[:, 0]).max() < 0.005 * GAMMA0_B   # loose-stop tolerance of the peel (Gamma0 b scale)
    angle = math.degrees(math.atan2(plateau[-1], abs(F[-1, 0])))
    assert angle > 89.0


def _energy_consistency(d, E, F, states):
    """max |dE/d delta - trapezoid force| over the smooth steps, relative to the force range."""
    slip = np.array([s.slip for s in states[1:]])
    dd = np.diff(d)
    err = (np.diff(E) - 0.5 * (F[1:] + F[:-1]) * dd) / dd
    return float(np.abs(err[~slip]).max() / np.ptp(F))


@pytest.mark.parametrize("eps1,L,constraints", [(1e-6, 150.0, "fixed"), (1e-6, 20.0, "free"), (1e-3, 20.0, "free")])
@pytest.mark.slow
def test_force_is_dE_ddelta_down_to_vanishing_corrugation(eps1, L, constraints):
    """Recorded force against the finite difference of the recorded energy (trapezoid rule per step).

    With the paper's absolute stopping tolerances the predictor's guess was accepted unchanged in most steps
    of a nearly flat landscape (the loose stop leaves ~sqrt(2 k etol) ~ 5e-3 eV/nm in the grip force, k the
    ribbon's axial stiffness): the force was off dE/ddelta by 0.32 (L = 150, 1e-6 meV), 0.80 (L = 20,
    1e-6) and 0.015 (L = 20, 1e-3) of its range; the tolerances now scale with the corrugation."""
    d, E, F, states, _ = _run(eps1, L, constraints=constraints)
    assert np.ptp(F[:, 0]) > 0
    assert _energy_consistency(d, E, F[:, 0], states) < 0.005
