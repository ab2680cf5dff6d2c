"""A loading case (gnrvdw.continuum.case.Case) and the solver's options (gnrvdw.continuum.solver.SolverOptions)
refuse a wrong type or value when made: one-line ParameterError naming the field and what is allowed."""

import math

import numpy as np
import pytest

from gnrvdw.continuum import ParameterError
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.solver import SolverOptions


def _case(**kw):
    args = dict(length_nm=20.0, width_nm=1.0)
    args.update(kw)
    return Case(**args)


@pytest.mark.parametrize("kw, says", [
    (dict(angle_deg="armchair"), r"\[ribbon\] angle_deg = 'armchair': must be a finite number"),
    (dict(angle_deg=math.inf), r"angle_deg = inf: must be a finite number"),
    (dict(length_nm=-5.0), r"\[ribbon\] length_nm = -5.0: must be > 0"),
    (dict(length_nm=-5.0, grip_nm=1.0), r"\[ribbon\] length_nm = -5.0: must be > 0"),
    (dict(length_nm="20"), r"length_nm = '20': must be a finite number"),
    (dict(width_nm=0.0), r"\[ribbon\] width_nm = 0.0: must be > 0"),
    (dict(width_nm=True), r"width_nm = True: must be a finite number"),
    (dict(mode="pull"), r"\[loading\] mode = 'pull': allowed peel, peel-fixed, slide, slide-lifted"),
    (dict(end_displacement_nm=0.0), r"\[loading\] end_displacement_nm = 0.0: must be > 0"),
    (dict(end_displacement_nm=math.nan), r"end_displacement_nm = nan: must be a finite number"),
    (dict(lift_nm=-0.1), r"\[loading\] lift_nm = -0.1: must be >= 0"),
    (dict(lateral="loose"), r"\[constraints\] lateral = 'loose': allowed 'free', 'fixed'"),
    (dict(normal=None), r"\[constraints\] normal = None: allowed 'free', 'fixed'"),
    (dict(material={}), r"\[continuum\] material = \{\}: must be a MaterialParams"),
    (dict(interface="kc"), r"\[continuum\] interface = 'kc': must be an InterfaceParams"),
    (dict(fidelity="beam"), r"\[continuum\] fidelity = 'beam': allowed auto, rod"),
    (dict(mesh_nm=0.0), r"\[continuum\] mesh_nm = 0.0: must be 'auto' or a finite number > 0"),
    (dict(mesh_nm="fine"), r"mesh_nm = 'fine': must be 'auto' or a finite number > 0"),
    (dict(grip_rotation="loose"), r"\[continuum\] grip_rotation = 'loose': allowed 'auto', 'clamped', 'free'"),
    (dict(plate_edge="loose"), r"\[continuum\] plate_edge = 'loose': allowed 'rigid', 'axial'"),
    (dict(grip_nm=20.0), r"\[continuum\] grip_nm = 20.0: must be >= 0 and < length_nm \(20\)"),
    (dict(grip_nm=-1.0), r"grip_nm = -1.0: must be >= 0 and < length_nm"),
])
def test_a_case_refuses_a_wrong_field_at_once_naming_it(kw, says):
    with pytest.raises(ParameterError, match=says) as err:
        _case(**kw)
    assert "\n" not in str(err.value)


def test_a_case_takes_numpy_and_integer_numbers_as_given():
    case = _case(length_nm=np.float64(30.0), width_nm=2, angle_deg=np.int64(90), mesh_nm=1, grip_nm=0)
    assert case.width_nm == 2 and isinstance(case.width_nm, int)
    assert case.angle_deg == 90


@pytest.mark.parametrize("kw, says", [
    (dict(step_nm=0.0), r"step_nm = 0.0: must be > 0"),
    (dict(step_nm="0.01"), r"step_nm = '0.01': must be > 0"),
    (dict(min_step_fraction=0.0), r"min_step_fraction = 0.0: must be a number in \(0, 1\]"),
    (dict(first_step_fraction=2.0), r"first_step_fraction = 2.0: must be a number in \(0, 1\]"),
    (dict(gtol=-1e-6), r"gtol = -1e-06: must be a finite number > 0"),
    (dict(etol_eV=math.inf), r"etol_eV = inf: must be a finite number > 0"),
    (dict(max_move_nm=0), r"max_move_nm = 0: must be a finite number > 0"),
    (dict(release_rel=-0.1), r"release_rel = -0.1: must be a finite number >= 0"),
    (dict(trial_iterations=2.5), r"trial_iterations = 2.5: must be an integer >= 1"),
    (dict(max_iterations=0), r"max_iterations = 0: must be an integer >= 1"),
    (dict(predictor="yes"), r"predictor = 'yes': must be True or False"),
    (dict(negative_curvature=1), r"negative_curvature = 1: must be True or False"),
])
def test_solver_options_refuse_a_wrong_value_naming_the_option(kw, says):
    with pytest.raises(ParameterError, match=says):
        SolverOptions(**kw)


def test_the_default_options_and_the_plates_are_accepted():
    assert SolverOptions().step_nm == 0.0025
    assert SolverOptions(step_nm=0.01, release_rel=1e-2, hold_step_after_retry=True).hold_step_after_retry
