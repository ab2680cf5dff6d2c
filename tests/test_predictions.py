"""The closed form drawn on a run's curve is the one that applies to its scene (or none), named with its equation."""

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import nN_from_eV_per_nm
from gnrvdw.validation.predictions import direction, force_curve
from gnrvdw.validation.runner import run_in_memory
from gnrvdw.validation.scene import scene_from_mapping

D = np.linspace(0.0, 0.6, 1201)


def _scene(L, orientation="zigzag", angle=None, lateral="fixed", normal="fixed", mode="slide", end=0.3):
    ribbon = {"length_nm": L, "width_nm": 1.0, "orientation": orientation}
    if angle is not None:
        ribbon["chiral_angle_deg"] = angle
    return scene_from_mapping({"name": "p", "ribbon": ribbon,
                               "loading": {"mode": mode, "end_displacement_nm": end, "step_nm": 0.0025},
                               "constraints": {"lateral": lateral, **({"normal": normal} if mode == "slide" else {})}})


def _peak_of_run(scene):
    return max(run_in_memory(scene)["curve"]["force_nN"]["axial"])


@pytest.mark.parametrize("orientation,lateral,eq", [("zigzag", "fixed", "Eq (16)"), ("zigzag", "free", "Eq (35)"),
                                                    ("armchair", "fixed", "Eq (28)")])
def test_a_short_ribbon_is_drawn_against_the_rigid_flake(orientation, lateral, eq):
    # L = 5 nm ~ lambda_x: no room for the soliton of Eqs 21-22; it slides as a flake, peak tau b L (Sec. 5.2)
    label, f = force_curve(_scene(5.0, orientation, lateral=lateral), D)
    assert label.startswith("rigid flake") and eq in label
    mode = ("unconstrained-" if lateral == "free" else "constrained-") + orientation
    assert f.max() == pytest.approx(nN_from_eV_per_nm(cf.rigid_flake_peak_eV_per_nm(1.0, 5.0, mode)), rel=2e-3)


def test_the_rigid_flake_is_what_the_short_ribbon_does():
    # the L = 5 nm constrained zigzag slide: 2.7-2.9 nN in both engines; the rigid flake 2.88; Eq 22's 5.58
    scene = _scene(5.0)
    peak = _peak_of_run(scene)
    assert force_curve(scene, D)[1].max() == pytest.approx(peak, rel=0.05)
    assert nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(1.0)) > 1.9 * peak


@pytest.mark.parametrize("orientation,lateral,eq", [("zigzag", "fixed", "Eq (21)"), ("zigzag", "free", "Eq (36)"),
                                                    ("armchair", "fixed", "Eq (31)"), ("armchair", "free", "Eq (41)")])
def test_a_long_ribbon_is_drawn_against_the_semi_infinite_closed_form(orientation, lateral, eq):
    label, f = force_curve(_scene(100.0, orientation, lateral=lateral), D)
    assert label.startswith("long ribbon") and eq in label


def test_the_short_unconstrained_armchair_keeps_eq_41():
    # its rigid-flake peak G1 U1e b L = 3.32 nN is above Eq 41's F_y^max / 3 = 2.79 nN, and the L = 5 nm run
    # peaks at 2.75 nN: the lower bound is the one that applies
    label, f = force_curve(_scene(5.0, "armchair", lateral="free", normal="free"), D)
    assert "Eq (41)" in label and f.max() == pytest.approx(nN_from_eV_per_nm(cf.F_y_max_eV_per_nm(1.0)) / 3.0, rel=1e-3)


@pytest.mark.parametrize("lateral", ["fixed", "free"])
@pytest.mark.slow
def test_chiral_30_is_drawn_as_the_armchair_in_phase(lateral):
    # both engines start a 30-degree ribbon in BA (continuum.start_stacking), so it meets the stackings of the
    # 90-degree one in the same order: the same curve, and the runs agree to round-off
    arm, c30 = _scene(40.0, "armchair", lateral=lateral), _scene(40.0, "chiral", 30.0, lateral=lateral)
    a, c = force_curve(arm, D), force_curve(c30, D)
    assert a[0] == c[0] and np.array_equal(a[1], c[1])
    assert _peak_of_run(c30) == pytest.approx(_peak_of_run(arm), rel=1e-9)


@pytest.mark.parametrize("angle", [45.0, 15.0, 10.9])
def test_a_chiral_direction_has_no_closed_form(angle):
    assert direction(angle) is None and force_curve(_scene(100.0, "chiral", angle, lateral="free"), D) is None


def test_the_peel_is_drawn_against_eq_14_and_the_lifted_modes_against_none():
    label, f = force_curve(_scene(7.0, mode="peel", lateral="free", end=1.0), D)
    assert label == "Eq (14) linear"
    assert force_curve(_scene(100.0, mode="peel-fixed", lateral="free", end=1.0), D) is None


def test_the_reference_peak_is_that_of_the_closed_form_drawn():
    from gnrvdw.validation.predictions import reference_values
    short, long_ = _scene(5.0), _scene(100.0, "armchair", lateral="free", normal="free")
    assert reference_values(short)["peak_force_nN"] == pytest.approx(
        nN_from_eV_per_nm(cf.rigid_flake_peak_eV_per_nm(1.0, 5.0, "constrained-zigzag")), rel=1e-4)
    assert reference_values(long_)["peak_force_nN"] == pytest.approx(nN_from_eV_per_nm(cf.F_y_max_eV_per_nm(1.0)) / 3.0,
                                                                     rel=1e-4)
    assert "peak_force_nN" not in reference_values(_scene(100.0, "chiral", 45.0, lateral="free"))
