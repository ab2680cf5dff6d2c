"""The Python API (gnrvdw.Scene, gnrvdw.run, gnrvdw.Result): the README's library example runs, the API gives what
the CLI gives, a result survives result.json, and bad scenes raise the CLI's one-line errors."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gnrvdw
from gnrvdw.examples import example_path
from gnrvdw.validation.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Library.*?```python\n(.*?)```", text, re.S)
    assert block, "README.md has a '## Library' section with a python block"
    return block.group(1)


def test_the_readme_library_example_is_short_and_prints_the_peak_of_its_own_curve():
    code = _readme_example()
    assert len(code.strip().splitlines()) <= 10
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), namespace)
    result = namespace["result"]
    axial = result.force_nN["axial"]
    # the peak the example prints is the curve's own maximum of the controlled (axial) force, at its displacement
    assert result.peak_force_nN == pytest.approx(axial.max(), rel=1e-12)
    assert f"{result.peak_force_nN:.3f}" in out.getvalue()
    assert result.end_displacement_nm.shape == axial.shape == result.energy_eV.shape


def test_the_api_gives_the_cli_result_bit_for_bit(tmp_path):
    scene_file = example_path("slide_zigzag_constrained_L5")
    assert main(["run", str(scene_file), "--engine", "continuum", "--out", str(tmp_path / "cli"),
                 "--no-progress"]) == 0
    cli = json.loads((tmp_path / "cli" / "result.json").read_text())
    api = gnrvdw.run(gnrvdw.Scene.from_toml(scene_file), out=tmp_path / "api")
    assert api.metrics == cli["metrics"]
    assert api.data["curve"] == cli["curve"]
    loaded = gnrvdw.Result.load(tmp_path / "api")
    np.testing.assert_array_equal(loaded.force_nN["axial"], api.force_nN["axial"])
    assert loaded.out_dir == tmp_path / "api"


def test_a_result_survives_save_and_load(tmp_path):
    scene = gnrvdw.Scene.from_dict({"ribbon": {"length_nm": 2, "width_nm": 1, "orientation": "armchair"},
                                    "loading": {"mode": "slide", "end_displacement_nm": 0.05, "step_nm": 0.01}})
    result = gnrvdw.run(scene, error_estimate=False)
    again = gnrvdw.Result.load(result.save(tmp_path / "r"))
    assert again.data == json.loads(json.dumps(result.data))
    for c in ("axial", "lateral", "normal"):
        np.testing.assert_array_equal(again.force_nN[c], result.force_nN[c])
    with pytest.raises(ValueError, match="schema"):
        gnrvdw.Result.from_dict({"schema": "other"})


@pytest.mark.parametrize("keys, message", [
    ({"length_nm": -5, "width_nm": 1, "orientation": "zigzag", "mode": "slide"}, r"\[ribbon\] length_nm = -5"),
    ({"length_nm": 5, "width_nm": 1, "orientation": "armchiar", "mode": "slide"}, r"\[ribbon\] orientation"),
    ({"length_nm": 5, "width_nm": 1, "orientation": "zigzag", "mode": "slide", "lenght": 3}, r"unknown scene key"),
    ({"length_nm": 5, "width_nm": 1, "orientation": "zigzag"}, r"missing required key 'mode'"),
])
def test_a_bad_scene_raises_the_clis_one_line_error(keys, message):
    with pytest.raises(gnrvdw.SceneError, match=message) as info:
        gnrvdw.Scene.from_keywords(**keys)
    assert "\n" not in str(info.value)


def test_the_package_has_a_version():
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", gnrvdw.__version__)


@pytest.mark.slow
def test_the_api_reference_builds_from_the_docstrings(tmp_path):
    """docs/make_api.py: pdoc over every module of the namespace, the API's names documented."""
    p = subprocess.run([sys.executable, str(ROOT / "docs" / "make_api.py"), str(tmp_path)], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    top = (tmp_path / "gnrvdw.html").read_text()
    for name in ("Scene", "Result", "run", "compare", "report", "build"):
        assert name in top
    api = (tmp_path / "gnrvdw" / "validation" / "api.html").read_text()
    assert "peak_force_nN" in api and "from_keywords" in (tmp_path / "gnrvdw" / "validation" / "scene.html").read_text()
    for page in ("continuum/ribbon.html", "continuum/potential.html", "continuum/closed_form.html",
                 "atomistic/quasistatic/driver.html", "fitting/gsfe.html", "validation/api.html"):
        assert (tmp_path / "gnrvdw" / page).is_file(), page
