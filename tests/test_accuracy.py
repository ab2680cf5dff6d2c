"""Accuracy guards: a pinned mesh or step too coarse for the scene's length scales is refused; "auto" resolves
them; every continuum result's error estimate brackets the true error and shrinks at its order."""

import dataclasses
import math

import pytest

from gnrvdw.continuum import InterfaceParams, MaterialParams, ParameterError
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.ribbon import plan
from gnrvdw.validation.accuracy import error_estimate
from gnrvdw.validation.runner import run_in_memory
from gnrvdw.validation.scene import SceneError, scene_from_mapping

LZ = cf.lambda_z_nm(InterfaceParams(), MaterialParams())
LX = cf.lambda_x_nm(InterfaceParams(), MaterialParams())


def _scene(mode, L, end, step, orientation="zigzag", **continuum):
    return scene_from_mapping({"name": "t", "ribbon": {"length_nm": L, "width_nm": 1.0, "orientation": orientation},
                               "loading": {"mode": mode, "end_displacement_nm": end, "step_nm": step},
                               "continuum": continuum})


def _run(scene, scale=1.0):
    """Metrics of the scene with every mesh spacing and the load step x scale (in memory)."""
    ld = scene.loading
    scene = dataclasses.replace(scene, loading=dataclasses.replace(ld, step_nm=ld.step_nm * scale, lift_nm=None))
    with plan.coarsened(scale):
        res = run_in_memory(scene)
    return scene, res["metrics"], res["curve"]


# --- mesh and step guards ----------------------------------------------------------------------------------

def test_a_peel_mesh_coarser_than_lambda_z_is_refused_with_the_key_value_and_limit():
    # mesh_nm = 1.5 (lambda_z = 0.32 nm) gave peak +69 % and stiffness 34 for 14 N/m, silently
    with pytest.raises(ParameterError) as err:
        build(Case(7.0, 1.0, 0.0, "peel", 1.0, mesh_nm=1.5))
    msg = str(err.value)
    assert "\n" not in msg and "mesh_nm = 1.5" in msg and f"{0.75 * LZ:.4g} nm" in msg and "lambda_z" in msg
    build(Case(7.0, 1.0, 0.0, "peel", 1.0, mesh_nm=0.24))  # 0.75 lambda_z: stiffness within 0.8 %


def test_the_engine_refuses_a_too_coarse_mesh_as_a_scene_error():
    with pytest.raises(SceneError, match=r"mesh_nm = 1.5"):
        _run(_scene("peel", 7.0, 0.5, 0.01, mesh_nm=1.5))


@pytest.mark.parametrize("mode,angle,lateral,limit", [
    ("slide", 0.0, "free", 0.45 * LX), ("slide", 0.0, "fixed", 0.45 * LX),
    ("slide", 90.0, "free", LX / 8.0),  # the armchair bifurcation converges slowly
    ("slide", 45.0, "free", 0.45 * LX), ("peel-fixed", 0.0, "free", 0.75 * LZ), ("slide-lifted", 90.0, "free", 0.75 * LZ)])
def test_the_mesh_limit_follows_the_length_the_mode_resolves(mode, angle, lateral, limit):
    case = Case(100.0, 1.0, angle, mode, 0.5, lift_nm=1.0 if mode == "slide-lifted" else 0.0, lateral=lateral)
    assert plan.mesh_limit_nm(case)[0] == pytest.approx(limit)
    plan.check_mesh(dataclasses.replace(case, mesh_nm=100.0 / math.ceil(100.0 / limit)))
    with pytest.raises(ParameterError, match="too coarse"):
        plan.check_mesh(dataclasses.replace(case, mesh_nm=1.05 * limit))


def test_the_actual_spacing_is_checked_not_the_requested_one():
    # the limit is 0.45 lambda_x = 2.18 nm: mesh_nm = 2.45 makes 3 elements of 1.67 nm on L = 5 nm, 2 of 2.15 nm on
    # L = 4.3 nm (both allowed); mesh_nm = 2.5 on L = 20 nm makes 8 of 2.5 nm (refused)
    plan.check_mesh(Case(5.0, 1.0, 0.0, "slide", 0.1, mesh_nm=2.45))
    plan.check_mesh(Case(4.3, 1.0, 0.0, "slide", 0.1, mesh_nm=2.45))
    with pytest.raises(ParameterError):
        plan.check_mesh(Case(20.0, 1.0, 0.0, "slide", 0.1, mesh_nm=2.5))


@pytest.mark.parametrize("mode,angle,lateral", [("peel", 0.0, "free"), ("slide", 0.0, "free"), ("slide", 90.0, "free"),
                                                ("slide", 30.0, "fixed"), ("peel-fixed", 90.0, "free"),
                                                ("slide-lifted", 0.0, "free")])
@pytest.mark.parametrize("L", [0.8, 5.0, 150.0, 1000.0])
def test_auto_always_resolves_the_length_scales(mode, angle, lateral, L):
    case = Case(L, 1.0, angle, mode, 0.5, lift_nm=0.3 if mode == "slide-lifted" else 0.0, lateral=lateral)
    model, _, info = build(case)
    if info["mesh_nm"] is None:  # graded (peel-fixed, slide-lifted): lambda_z/5 where it peels, lambda_x/5 beyond
        assert info["h_min_nm"] <= plan.mesh_limit_nm(case)[0] and info["h_max_nm"] <= 0.5 * LX
    else:
        assert info["h_max_nm"] <= plan.mesh_limit_nm(case)[0]


def test_auto_refines_the_armchair_bifurcation_and_says_so():
    _, _, info = build(Case(150.0, 1.0, 90.0, "slide", 0.5))
    assert info["mesh_nm"] == pytest.approx(LX / 10.0) and "refined from lambda_x/5" in info["why"]
    _, _, info = build(Case(150.0, 1.0, 90.0, "slide", 0.5, lateral="fixed"))
    assert info["mesh_nm"] == pytest.approx(LX / 5.0)


def test_without_corrugation_lambda_x_is_infinite_and_only_the_length_limits_the_mesh():
    case = Case(100.0, 1.0, 0.0, "slide", 0.5, interface=InterfaceParams(epsilon1_meV=1e-300))
    assert plan.mesh_limit_nm(case)[0] > 1e100
    assert plan.mesh_for(case)[1] == pytest.approx(5.0)  # L / 20


@pytest.mark.parametrize("mode,limit", [("peel", InterfaceParams().z0_nm / 25.0), ("peel-fixed", InterfaceParams().z0_nm / 25.0),
                                        ("slide", InterfaceParams().bond_nm / 8.0)])
def test_a_step_past_the_limit_is_refined_with_a_note(mode, limit):
    from gnrvdw.validation.engines import continuum_engine as ce
    from gnrvdw.validation.scene import Loading, Ribbon, Scene

    def scene(step):
        return Scene(ribbon=Ribbon(10.0, 1.0, "zigzag"), loading=Loading(mode, 1.0, step),
                     continuum=ce.parse_options({}))
    assert plan.step_limit_nm(Case(10.0, 1.0, 0.0, mode, 1.0))[0] == pytest.approx(limit)
    assert ce.step_for(scene(limit)) == (limit, "")
    step, note = ce.step_for(scene(1.01 * limit))
    assert step == pytest.approx(limit) and "refined from step_nm" in note and f"{limit:.4g}" in note
    with plan.coarsened(2.0):       # the error estimate's coarse rerun may take twice the limit
        assert ce.step_for(scene(2.0 * limit))[0] == pytest.approx(2.0 * limit)


# --- the error estimate ------------------------------------------------------------------------------------

SLIDE = dict(mode="slide", L=20.0, end=0.13, step=0.0025)   # unconstrained zigzag: order 2 in mesh and step


@pytest.mark.parametrize("case,keys", [(SLIDE, ("peak_force_nN", "initial_stiffness_N_per_m"))])
@pytest.mark.slow
def test_the_estimate_brackets_the_true_error_and_shrinks_at_its_order(case, keys):
    # true error: against the same scene with mesh and step / 4 (its own error is ~1/16 of the run's).
    # Measured: peak 1.17, stiffness 0.74 x the true error; halving mesh and step shrinks the estimates 4.5x, 2.7x.
    # The peel is not tested here: its peak, and its stiffness read as a tangent (validation.stiffness), change by
    # < 1e-4 with mesh and step, the level of the solver's tolerance and of the reading's own uncertainty
    # (tests/test_initial_stiffness.py reads the peel's tangent at three steps against Eq 14).
    scene = _scene(case["mode"], case["L"], case["end"], case["step"])
    _, ref, _ = _run(scene, 0.25)
    _, m1, c1 = _run(scene, 1.0)
    half, m2, c2 = _run(scene, 0.5)
    e1 = error_estimate(scene, m1, c1)  # the rerun stops past the first peak, the run's curve is cut there too
    assert error_estimate(scene, m1)["metrics"][keys[0]]["abs"] == pytest.approx(e1["metrics"][keys[0]]["abs"],
                                                                               rel=0.3)  # the whole path: the same
    with plan.coarsened(0.5):
        e2 = error_estimate(half, m2, c2)
    for k in keys:
        true = abs(m1[k] - ref[k])
        est = e1["metrics"][k]
        assert est["value"] == m1[k] and est["order"] == 2.0 and est["method"].startswith("richardson")
        assert true / 3.0 <= est["abs"] <= 3.0 * true, (k, est["abs"], true)
        assert est["rel"] == pytest.approx(est["abs"] / abs(m1[k]))
        ratio = est["abs"] / e2["metrics"][k]["abs"]
        assert 2.5 <= ratio <= 7.0, (k, ratio)  # 2^2 = 4 expected
    run = e1["coarse_run"]
    assert run["mesh_factor"] == 2.0 and run["step_factor"] == 2.0 and run["wall_s"] > 0
    assert run["end_displacement_nm"] < scene.loading.end_displacement_nm


@pytest.mark.slow
def test_the_period_error_is_at_least_a_load_step():
    scene = _scene("slide", 150.0, 0.3, 0.005)
    _, m, c = _run(scene)
    e = error_estimate(scene, m, c)["metrics"]["period_nm"]
    assert m["period_nm"] is not None and e["abs"] >= 0.005 and e["method"].startswith("sampling")
    # Eq (36): period sqrt(3) a / 2; the estimate covers the difference
    assert abs(m["period_nm"] - math.sqrt(3.0) * InterfaceParams().bond_nm / 2.0) <= 1.5 * e["abs"]


def test_a_failing_coarse_rerun_leaves_the_estimate_empty_and_says_why():
    # the estimate never fails a run: a rerun that is refused (here the scene itself) gives abs None and the reason
    scene = _scene("peel", 7.0, 0.5, 0.01, mesh_nm=1.5)
    e = error_estimate(scene, {"peak_force_nN": 1.0})
    assert e["coarse_run"] is None and e["metrics"]["peak_force_nN"]["abs"] is None
    assert "mesh_nm = 1.5" in e["metrics"]["peak_force_nN"]["method"]
