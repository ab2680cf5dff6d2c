"""The continuum scene adapter: options, bad input, a real run into the recorder, resume, the examples."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import EV_PER_NM_IN_NN as NN
from gnrvdw.validation import runner
from gnrvdw.validation.engines import continuum_engine as ce
from gnrvdw.validation.scene import Constraints, Loading, Output, Ribbon, Scene, SceneError

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))


def make_scene(ribbon, loading, constraints=None, continuum=None, fields_every=10, name="t"):
    """A Scene from plain tables (the scene module's dataclasses; the [continuum] table via parse_options)."""
    return Scene(ribbon=Ribbon(**ribbon), loading=Loading(**loading), constraints=Constraints(**(constraints or {})),
                 continuum=ce.parse_options(continuum or {}), output=Output(fields_every=fields_every), name=name)


def scene_from_file(path):
    d = tomllib.loads(Path(path).read_text())
    return make_scene(d["ribbon"], d["loading"], d.get("constraints"), d.get("continuum"),
                      d.get("output", {}).get("fields_every", 10), d.get("name", "x"))


PEEL = dict(ribbon=dict(length_nm=3.0, width_nm=1.0, orientation="zigzag"),
            loading=dict(mode="peel", end_displacement_nm=0.5, step_nm=0.01))


def test_parse_options_defaults_and_errors():
    assert ce.parse_options({}) == {"fidelity": "auto", "mesh_nm": "auto", "grip_rotation": "auto",
                                  "grip_nm": 0.0, "plate_edge": "rigid", "edges": "none", "checkpoint_every": 20}
    assert ce.parse_options({"mesh_nm": 0.5})["mesh_nm"] == 0.5
    for table, words in [({"colour": 1}, ["colour", "allowed", "fidelity"]),
                         ({"fidelity": "shell"}, ["fidelity", "rod"]),
                         ({"mesh_nm": -1}, ["mesh_nm", "> 0"]),
                         ({"mesh_nm": "fine"}, ["mesh_nm", "auto"]),
                         ({"grip_rotation": "welded"}, ["grip_rotation", "clamped"]),
                         ({"grip_nm": -0.5}, ["grip_nm", ">= 0"]),
                         ({"plate_edge": "welded"}, ["plate_edge", "rigid", "axial"]),
                         ({"edges": "measured"}, ["edges", "auto", "none", "fitted"]),
                         ({"checkpoint_every": 0}, ["checkpoint_every", ">= 1"])]:
        with pytest.raises(SceneError) as exc:
            ce.parse_options(table)
        msg = str(exc.value)
        assert "\n" not in msg and all(w in msg for w in words), msg


def test_bad_scenes_give_one_line_scene_errors(tmp_path):
    cases = [
        (make_scene(PEEL["ribbon"], PEEL["loading"], continuum={"mesh_nm": 1.5}), ["mesh_nm", "too coarse"]),
        (make_scene(PEEL["ribbon"], PEEL["loading"], continuum={"fidelity": "chain"}), ["fidelity", "normal"]),
        (make_scene(PEEL["ribbon"], PEEL["loading"], continuum={"fidelity": "rod-inplane"}), ["fidelity", "normal"]),
        (make_scene(dict(length_nm=3.0, width_nm=1.0, orientation="zigzag"),
                    dict(mode="slide-lifted", end_displacement_nm=0.2, step_nm=0.0025, lift_nm=2.0)), ["lift_nm"]),
    ]
    for scene, words in cases:
        with pytest.raises(SceneError) as exc:
            runner.run(scene, "continuum", tmp_path / "x", progress=False)
        msg = str(exc.value)
        assert "\n" not in msg and all(w in msg for w in words), msg
    # normal fixed with a peel cannot even be built as a scene
    with pytest.raises(SceneError):
        make_scene(PEEL["ribbon"], PEEL["loading"], constraints={"normal": "fixed"})


def test_a_step_too_large_is_refined_and_said(tmp_path):
    scene = make_scene(dict(length_nm=20.0, width_nm=1.0, orientation="zigzag"),
                       dict(mode="slide", end_displacement_nm=0.2, step_nm=0.05))
    res = runner.run(scene, "continuum", tmp_path / "s", progress=False)
    d = np.asarray(res["curve"]["end_displacement_nm"])
    assert "refined from step_nm = 0.05" in res["model"]["why"] and res["model"]["step_nm"] <= 0.142 / 8
    assert np.diff(d).max() <= 0.142 / 8 + 1e-12 and d[-1] == pytest.approx(0.2)


def test_run_records_every_step_and_the_model(tmp_path):
    scene = make_scene(**PEEL, fields_every=5)
    result = runner.run(scene, "continuum", tmp_path / "peel", progress=False)
    model = result["model"]
    assert model["fidelity"] == "rod" and model["fields"] == ["axial", "normal"]
    assert model["dofs"] > 0 and 0 < model["mesh_nm"] < 0.1 and "lambda_z" in model["why"]
    c = result["curve"]
    d = np.array(c["end_displacement_nm"])
    assert d[0] == 0.0 and d[-1] == pytest.approx(0.5) and np.all(np.diff(d) > 0)
    assert c["force_nN"]["normal"][0] == 0.0 and all(c["stable"])
    Fz = np.array(c["force_nN"]["normal"])
    assert Fz.max() == pytest.approx(2 * cf.F_z_steady_eV_per_nm(1.0) * NN, rel=0.05)
    assert np.allclose(c["end_nm"]["normal"], d)                      # the grip's displacement is the end's
    assert result["metrics"]["peak_force_nN"] == pytest.approx(Fz.max())
    files = {p.name for p in (tmp_path / "peel").iterdir()}
    assert {"result.json", "curve.csv", "fields.npz", runner.CHECKPOINT, runner.MANIFEST} <= files
    assert not (tmp_path / "peel" / runner.RUNNING).exists()
    with np.load(tmp_path / "peel" / "fields.npz") as z:
        assert any("u_nm" in k for k in z.files)


class _Stop(Exception):
    pass


def test_interrupted_run_resumes_to_the_same_result(tmp_path, monkeypatch):
    tables = dict(ribbon=dict(length_nm=30.0, width_nm=1.0, orientation="zigzag"),
                  loading=dict(mode="slide", end_displacement_nm=0.3, step_nm=0.005),
                  constraints=dict(lateral="fixed", normal="fixed"), continuum={"checkpoint_every": 7})
    scene = make_scene(**tables)
    ref = runner.run(scene, "continuum", tmp_path / "ref", progress=False)["curve"]
    previous = runner.run(make_scene(**PEEL), "continuum", tmp_path / "run", progress=False)

    orig = ce.Session.advance
    count = {"n": 0}

    def advance_then_die(self, wants):
        count["n"] += 1
        if count["n"] == 31:
            raise _Stop  # killed in the step after step 30; the last checkpoint is at 29 steps (1 + 4 x 7)
        return orig(self, wants)

    monkeypatch.setattr(ce.Session, "advance", advance_then_die)
    with pytest.raises(_Stop):
        runner.run(scene, "continuum", tmp_path / "run", progress=False, checkpoint_interval_s=0.0)
    monkeypatch.setattr(ce.Session, "advance", orig)
    # the killed run lives in run/.running; the previous finished run is untouched
    assert json.loads((tmp_path / "run" / "result.json").read_text())["curve"] == previous["curve"]
    assert len((tmp_path / "run" / runner.RUNNING / "progress.jsonl").read_text().splitlines()) == 31

    res = runner.run(scene, "continuum", tmp_path / "run", resume=True, progress=False)
    c = res["curve"]
    assert res["model"]["resumed_from_steps"] == [29]
    assert len(c["end_displacement_nm"]) == len(ref["end_displacement_nm"])
    assert np.allclose(c["end_displacement_nm"], ref["end_displacement_nm"])
    assert np.allclose(c["force_nN"]["axial"], ref["force_nN"]["axial"], rtol=1e-9, atol=1e-9)
    assert json.loads((tmp_path / "run" / "result.json").read_text())["curve"]["end_displacement_nm"] == \
        c["end_displacement_nm"]
    assert not (tmp_path / "run" / runner.RUNNING).exists()


def test_resume_refuses_a_changed_scene_and_names_the_change(tmp_path, monkeypatch):
    s1 = make_scene(**PEEL)
    orig = ce.Session.advance

    def die(self, wants):
        if self.k >= 5:
            raise _Stop
        return orig(self, wants)

    monkeypatch.setattr(ce.Session, "advance", die)
    with pytest.raises(_Stop):
        runner.run(s1, "continuum", tmp_path / "o", progress=False)
    monkeypatch.setattr(ce.Session, "advance", orig)
    s2 = make_scene(PEEL["ribbon"], dict(mode="peel", end_displacement_nm=0.3, step_nm=0.005))
    with pytest.raises(SceneError) as exc:
        runner.run(s2, "continuum", tmp_path / "o", resume=True, progress=False)
    msg = str(exc.value)
    assert "\n" not in msg and "[loading] end_displacement_nm 0.5 -> 0.3" in msg and "step_nm" in msg, msg
    # the output cadence is not part of the scene a resume must match
    s3 = make_scene(**PEEL, fields_every=3)
    d = runner.run(s3, "continuum", tmp_path / "o", resume=True, progress=False)["curve"]["end_displacement_nm"]
    assert d[0] == 0.0 and d[-1] == pytest.approx(0.5)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_are_runnable_scenes(path):
    scene = scene_from_file(path)
    ce.check(scene)
    model, lp, info = ce.build(ce.case_of(scene))
    assert info["dofs"] == model.n_dofs > 0
    assert json.dumps(info)  # the model record is JSON-serialisable
    # fine mesh where the ribbon peels: lambda_z / 5
    if scene.loading.mode != "slide":
        assert info["h_min_nm"] < 0.07
