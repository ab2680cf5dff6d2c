"""The run recorder: results written as they go, never half-written, and resumable."""

import json
import math

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import nN_from_eV_per_nm
from gnrvdw.validation.recorder import RunRecorder, StepFields
from gnrvdw.validation.scene import Constraints, Loading, Ribbon, Scene


def slide_scene():
    return Scene(ribbon=Ribbon(150.0, 1.0, "zigzag"), loading=Loading("slide", 0.6, 0.01),
                 constraints=Constraints(lateral="fixed", normal="fixed"), name="synthetic")


def feed(rec, d_values):
    """Record the closed-form curve of Eq (21) (a stand-in *input*, not an engine result) step by step."""
    for d in d_values:
        f = float(nN_from_eV_per_nm(cf.F_x_eV_per_nm(d, 1.0)))
        step = rec.n_steps
        fields = None
        if rec.wants_fields(step):
            s = np.linspace(0, 150, 31)
            fields = StepFields(s, np.zeros((31, 3)), np.full(31, f / 345.0))
        rec.record_step(end_displacement_nm=d, force_nN=(f, 0.0, 0.0), end_nm=(d, 0, 0), tail_nm=(0, 0, 0),
                        energy_eV=0.0, stable=True, fields=fields)


def test_finish_writes_every_output(tmp_path):
    rec = RunRecorder(tmp_path, slide_scene(), "continuum")
    d = np.arange(0, 0.6001, 0.01)
    feed(rec, d)
    result = rec.finish(model={"fidelity": "test", "fields": ["axial"], "dofs": 1, "mesh_nm": None, "why": ""},
                        wall_s=0.1)
    for name in ("result.json", "curve.csv", "curve.png", "fields.npz"):
        assert (tmp_path / name).stat().st_size > 0
    on_disk = json.loads((tmp_path / "result.json").read_text())
    assert on_disk["schema"] == "gnrvdw.result/1" and on_disk == json.loads(json.dumps(result))
    assert set(on_disk["metrics"]) == {"peak_force_nN", "peak_nN", "initial_stiffness_N_per_m",
                                       "initial_stiffness_uncertainty_N_per_m", "steady_force_nN",
                                       "period_nm", "max_strain", "soliton_fwhm_nm", "critical_angle_deg",
                                       "detached_line_angle_deg"}
    assert on_disk["metrics"]["peak_force_nN"] == pytest.approx(nN_from_eV_per_nm(cf.F_x_max_eV_per_nm(1.0)), rel=1e-3)
    assert on_disk["scene"]["loading"]["step_nm"] == 0.01 and "lift_nm" not in on_disk["scene"]["loading"]
    rows = (tmp_path / "curve.csv").read_text().splitlines()
    assert len(rows) == len(d) + 1
    with np.load(tmp_path / "fields.npz") as z:
        assert z["u_nm"].shape == (len(range(0, len(d), 10)), 31, 3)


def test_resume_after_a_kill_keeps_finished_steps(tmp_path):
    d = np.arange(0, 0.6001, 0.01)
    full = RunRecorder(tmp_path / "full", slide_scene(), "continuum")
    feed(full, d)
    rec = RunRecorder(tmp_path / "cut", slide_scene(), "continuum")
    feed(rec, d[:25])
    # a kill in the middle of writing step 25: a partial line at the end of the progress file
    with open(tmp_path / "cut" / "progress.jsonl", "a") as fh:
        fh.write('{"step": 25, "end_displ')
    resumed = RunRecorder(tmp_path / "cut", slide_scene(), "continuum", resume=True)
    assert resumed.n_steps == 25
    resumed.rewind(20)  # the engine's checkpoint was at step 20
    assert resumed.n_steps == 20
    assert not (tmp_path / "cut" / "fields" / "step_000020.npz").exists()
    feed(resumed, d[20:])
    assert resumed.curve() == full.curve()
    with pytest.raises(RuntimeError, match="checkpoint"):
        RunRecorder(tmp_path / "cut", slide_scene(), "continuum", resume=True).rewind(10_000)


def test_a_fresh_run_clears_an_old_one(tmp_path):
    feed(RunRecorder(tmp_path, slide_scene(), "continuum"), [0.0, 0.01])
    assert RunRecorder(tmp_path, slide_scene(), "continuum").n_steps == 0
    assert not (tmp_path / "progress.jsonl").exists()
    assert math.isclose(RunRecorder(tmp_path, slide_scene(), "continuum", resume=True).n_steps, 0)
