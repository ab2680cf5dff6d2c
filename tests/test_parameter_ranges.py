"""Parameter files checked for sense: a value outside any real 2D vdW interface is refused with the likely unit
mistake named, in a parameter file, in a scene (inline or ``file =``) and in ``gnrvdw analytic --params`` alike."""

import glob
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gnrvdw.continuum import InterfaceParams, MaterialParams, ParameterError, load_parameter_file
from gnrvdw.continuum.parameters import PLAUSIBLE
from gnrvdw.examples import EXAMPLES_DIR
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.validation.scene import SceneError, load_scene

ROOT = Path(__file__).resolve().parents[1]

#: (table, key, value, words the one-line error must carry: the key, the value, the range, the hint)
MISTAKES = [
    ("interface", "epsilon0_meV", 0.0411, ["epsilon0_meV = 0.0411", "1 to 500 meV", "eV written into a *_meV"]),
    ("interface", "epsilon0_meV", 0.25, ["J/m^2"]),                      # Gamma0 instead of eps0
    ("interface", "epsilon1_meV", 133.0, ["0 to 100 meV", "ueV"]),
    ("interface", "z0_nm", 3.34, ["z0_nm = 3.34", "0.2 to 1 nm", "Angstrom written into a *_nm key is 10x too big"]),
    ("interface", "z0_nm", 3.34e-10, ["metres"]),
    ("interface", "bond_nm", 1.42, ["bond_nm = 1.42", "Angstrom"]),
    ("interface", "beta", 2870.0, ["beta = 2870", "1 to 200"]),
    ("interface", "curvature0_meV", 900.0, ["curvature0_meV = 900", "-100 to 100 meV", "adhesion"]),
    ("material", "youngs_2d_N_per_m", 1.0, ["youngs_2d_N_per_m = 1.0", "20 to 800 N/m", "TPa"]),
    ("material", "youngs_2d_N_per_m", 1000.0, ["GPa"]),
    ("material", "youngs_2d_N_per_m", 2153.0, ["eV/nm^2"]),
    ("material", "bending_eV", 1500.0, ["bending_eV = 1500", "0.1 to 50 eV", "meV written into an *_eV key"]),
    ("material", "bending_eV", 2.4e-19, ["joules"]),
    ("material", "poisson", 16, ["poisson = 16", "not a percentage"]),
]


def _toml(table, key, value):
    return f"[{table}]\n{key} = {value!r}\n"


@pytest.mark.parametrize("table,key,value,words", MISTAKES)
def test_unit_mistake_in_a_parameter_file_is_named(tmp_path, table, key, value, words):
    f = tmp_path / "p.toml"
    f.write_text(_toml(table, key, value))
    with pytest.raises(ParameterError) as exc:
        load_parameter_file(f)
    msg = str(exc.value)
    assert "\n" not in msg and f"[{table}]" in msg
    for w in words:
        assert w in msg


SCENE = """[ribbon]
length_nm = 5.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
"""


@pytest.mark.parametrize("how", ["inline", "file", "override"])
def test_the_same_check_in_a_scene(tmp_path, how):
    (tmp_path / "i.toml").write_text("[interface]\nz0_nm = 0.335\n")
    (tmp_path / "bad.toml").write_text("[interface]\nz0_nm = 3.35\n")
    table = {"inline": "z0_nm = 3.35\n", "file": 'file = "bad.toml"\n', "override": 'file = "i.toml"\nz0_nm = 3.35\n'}
    s = tmp_path / "s.toml"
    s.write_text(SCENE + "[interface]\n" + table[how])
    with pytest.raises(SceneError, match=r"z0_nm = 3.35: outside the plausible range 0.2 to 1 nm.*Angstrom"):
        load_scene(s)


def test_the_same_check_in_analytic_params(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(_toml("interface", "z0_nm", 3.34))
    r = subprocess.run([sys.executable, "-m", "gnrvdw.validation.cli", "analytic", "--params", str(f)],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 2
    assert "z0_nm = 3.34" in r.stderr and "Angstrom" in r.stderr and "Traceback" not in r.stderr


def test_every_bundled_file_and_the_papers_values_are_accepted():
    files = glob.glob(str(BUNDLED_FITS / "**" / "*.toml"), recursive=True)
    assert len(files) >= 5
    for f in files:
        load_parameter_file(f)  # the multi-shell fits: shell_* arrays, curvature0_meV, anharmonicity0_meV
    scenes = glob.glob(str(EXAMPLES_DIR / "*.toml"))
    assert scenes
    for f in scenes:
        load_scene(f)
    InterfaceParams.from_mapping(InterfaceParams().to_mapping())
    MaterialParams.from_mapping(MaterialParams().to_mapping())
    # the paper's values sit well inside each range: a factor >= 1.4 from either bound (0 excepted; the tightest
    # is the bond: C-C, 0.142 nm, is the shortest honeycomb bond there is, 0.1 nm would be 30 % shorter)
    paper = {**InterfaceParams().to_mapping(), **MaterialParams().to_mapping()}
    for key, r in PLAUSIBLE.items():
        v = paper.get(key)
        if isinstance(v, float) and v > 0:
            assert 1.4 * r.lo <= v <= r.hi / 1.4, key


def test_eps1_zero_and_a_programs_own_values_are_not_refused():
    load = InterfaceParams.from_mapping({"epsilon1_meV": 0.0})
    assert load.epsilon1_meV == 0.0
    InterfaceParams(bond_nm=0.0142)  # a program (a test, a fit's trial point) may build what it likes
