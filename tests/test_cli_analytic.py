"""``gnrvdw analytic`` and ``gnrvdw plot``: the console script end to end, including bad input."""

import json
import subprocess
import sys

import pytest

from gnrvdw.continuum import InterfaceParams, write_parameter_file
from gnrvdw.validation.cli import main

REQUIRED_KEYS = ("lambda_z_nm", "lambda_x_nm", "k_z_N_per_m3", "K_z_N_per_m", "F_z_ss_nN", "tau_xm_GPa", "eps_xm",
                 "F_xmax_nN", "F_ymax_nN", "eps_ym", "K_x_N_per_m", "theta_c_deg", "F_z_peak_nN")


def run_cli(*args):
    """The installed console script in a subprocess (what a user types)."""
    exe = [sys.executable, "-c", "import sys; from validation.cli import main; sys.exit(main())"]
    return subprocess.run(exe + list(args), capture_output=True, text=True, timeout=120)


def test_analytic_json_has_the_paper_numbers():
    p = run_cli("analytic", "--json")
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    for key in REQUIRED_KEYS:
        assert key in data
    assert data["lambda_z_nm"] == pytest.approx(0.32, abs=0.005)
    assert data["lambda_x_nm"] == pytest.approx(4.85, abs=0.01)
    assert data["K_z_N_per_m"] == pytest.approx(14.4, abs=0.1)
    assert data["F_xmax_nN"] == pytest.approx(5.6, abs=0.05)
    assert data["F_ymax_nN"] == pytest.approx(1.5 * data["F_xmax_nN"], rel=1e-12)
    assert data["theta_c_deg"] == pytest.approx(24.0, abs=0.5)
    assert data["F_z_peak_nN"] == pytest.approx(1.2, abs=0.05)


def test_analytic_scales_with_width_and_reads_params(tmp_path, capsys):
    params = tmp_path / "p.toml"
    write_parameter_file(params, InterfaceParams(epsilon1_meV=0.266))
    assert main(["analytic", "--json", "--width-nm", "2", "--params", str(params)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert main(["analytic", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    # F_x^max ~ b sqrt(eps1) (Eq 22); the peel stiffness ~ b and does not depend on eps1 (Eq 14)
    assert data["F_xmax_nN"] == pytest.approx(ref["F_xmax_nN"] * 2 * 2**0.5, rel=1e-12)
    assert data["K_z_N_per_m"] == pytest.approx(2 * ref["K_z_N_per_m"], rel=1e-12)


def test_analytic_table_shows_units_and_paper_values(capsys):
    assert main(["analytic"]) == 0
    out = capsys.readouterr().out
    assert "lambda_z" in out and "nm" in out and "N/m" in out
    line = next(l for l in out.splitlines() if "Eq 22" in l)
    assert line.split()[-1] == "5.6"


@pytest.mark.parametrize("args, words", [
    (["analytic", "--width-nm", "-1"], ["--width-nm", "positive"]),
    (["analytic", "--length-nm", "abc"], ["--length-nm", "number"]),
    (["analytic", "--params", "/no/such/file.toml"], ["does not exist"]),
])
def test_bad_input_is_one_line_exit_2(args, words):
    p = run_cli(*args)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    for w in words:
        assert w in p.stderr


@pytest.mark.parametrize("content, words", [
    ("[interface]\nepsilon9_meV = 1\n", ["epsilon9_meV", "allowed"]),
    ("[interface]\nbeta = 'big'\n", ["beta", "number"]),
    ("[materials]\npoisson = 0.2\n", ["materials", "allowed"]),
    ("[material]\npoisson = 0.7\n", ["poisson", "0.5"]),
    ("not toml at all [\n", ["not valid TOML"]),
])
def test_bad_parameter_files(tmp_path, content, words):
    f = tmp_path / "bad.toml"
    f.write_text(content)
    p = run_cli("analytic", "--params", str(f))
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    for w in words:
        assert w in p.stderr


@pytest.mark.slow
def test_plots_are_written(tmp_path):
    for what in ("tractions", "landscape"):
        out = tmp_path / f"{what}.png"
        assert main(["plot", what, "--out", str(out)]) == 0
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
