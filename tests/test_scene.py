"""The scene file: defaults, validation with one-line errors, parameter files, and the examples."""

import subprocess
import sys
from pathlib import Path

import pytest

from gnrvdw.continuum import InterfaceParams, MaterialParams, write_parameter_file
from gnrvdw.validation.scene import SceneError, load_scene, scene_from_mapping

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))

MINIMAL = """
[ribbon]
length_nm = 20.0
width_nm = 1.0
orientation = "armchair"
[loading]
mode = "slide"
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_defaults_are_filled_in(tmp_path):
    scene = load_scene(write(tmp_path, MINIMAL))
    assert scene.ribbon.angle_deg == 90.0
    assert scene.loading.controlled == "axial" and scene.loading.step_nm == 0.0025
    assert scene.constraints.lateral == "free" and scene.constraints.normal == "free"
    assert scene.material == MaterialParams() and scene.interface == InterfaceParams()
    assert scene.output.fields_every == 10 and scene.name == "scene"
    d = scene.to_dict()
    assert d["continuum"] and d["atomistic"]  # engine tables with their defaults
    # the filled-in scene is itself a valid scene and reads back to the same thing
    again = scene_from_mapping({k: v for k, v in d.items()})
    assert again.to_dict() == d


def test_parameter_files_are_read_relative_to_the_scene(tmp_path):
    write_parameter_file(tmp_path / "iface.toml", InterfaceParams(epsilon1_meV=0.2))
    write_parameter_file(tmp_path / "mat.toml", material=MaterialParams(youngs_2d_N_per_m=243.0))
    scene = load_scene(write(tmp_path, MINIMAL + '[interface]\nfile = "iface.toml"\nbeta = 20.0\n'
                             '[material]\nfile = "mat.toml"\n'))
    assert scene.interface.epsilon1_meV == 0.2 and scene.interface.beta == 20.0
    assert scene.material.youngs_2d_N_per_m == 243.0


@pytest.mark.parametrize("edit, words", [
    (lambda t: t + "colour = 'red'\n", ["colour", "allowed"]),
    (lambda t: t.replace("width_nm = 1.0", "width_nm = 0.0"), ["width_nm", "> 0"]),
    (lambda t: t.replace("length_nm = 20.0", "length_nm = -5"), ["length_nm", "> 0"]),
    (lambda t: t.replace("length_nm = 20.0", "length_nm = 'long'"), ["length_nm", "number"]),
    (lambda t: t.replace('orientation = "armchair"', ""), ["orientation", "missing"]),
    (lambda t: t.replace('orientation = "armchair"', 'orientation = "chiral"'), ["chiral_angle_deg", "required"]),
    (lambda t: t.replace('orientation = "armchair"', 'orientation = "diagonal"'), ["orientation", "zigzag"]),
    (lambda t: t.replace('mode = "slide"', 'mode = "twist"'), ["mode", "peel"]),
    (lambda t: t + "step_nm = 5.0\nend_displacement_nm = 1.0\n", ["step_nm", "end_displacement_nm"]),
    (lambda t: t + "lift_nm = 1.0\n", ["lift_nm", "slide-lifted"]),
    (lambda t: t.replace('mode = "slide"', 'mode = "peel"') + "[constraints]\nnormal = 'fixed'\n", ["normal", "peel"]),
    (lambda t: t + "[constraints]\nlateral = 'clamped'\n", ["lateral", "free"]),
    (lambda t: t + "[interface]\nbeta = 'x'\n", ["beta", "number"]),
    (lambda t: t + "[interface]\nfile = 'missing.toml'\n", ["missing.toml", "does not exist"]),
    (lambda t: t + "[output]\nfields_every = 0\n", ["fields_every", ">= 1"]),
    (lambda t: t + "[continuum]\nbogus = 1\n", ["bogus"]),
    (lambda t: t + "[atomistic]\nbogus = 1\n", ["bogus"]),
    (lambda t: t + "[ribbon\n", ["not valid TOML"]),
])
def test_bad_scenes_name_the_key(tmp_path, edit, words):
    path = write(tmp_path, edit(MINIMAL))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    message = str(err.value)
    assert "\n" not in message
    for w in words:
        assert w in message


@pytest.mark.slow
def test_cli_reports_a_bad_scene_in_one_line(tmp_path):
    path = write(tmp_path, MINIMAL.replace("width_nm = 1.0", "width_nm = -1.0"))
    exe = [sys.executable, "-c", "import sys; from validation.cli import main; sys.exit(main())"]
    for args in (["run", str(path), "--engine", "continuum", "--out", str(tmp_path / "o")],
                 ["run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]):
        p = subprocess.run(exe + args, capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_load(path):
    scene = load_scene(path)
    assert scene.ribbon.length_nm > 0 and scene.loading.n_steps >= 1
