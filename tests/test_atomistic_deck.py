"""A LAMMPS run folder's in.lammps is a plain LAMMPS input: run by the lammps module in that folder it reproduces
the run's start energy and first load step's grip force (result.json); log.lammps holds that part of the run."""

import json
from pathlib import Path

import pytest

from cli_helpers import TINY_LAMMPS_SLIDE
from gnrvdw.atomistic.lammps_loader import lammps_module
from gnrvdw.units import ANGSTROM_PER_NM, EV_PER_ANGSTROM_IN_NN
from gnrvdw.validation.cli import main

pytestmark = pytest.mark.lammps


def _run_deck(folder: Path, monkeypatch) -> dict:
    """The deck's variables after lammps.lammps(...).file("in.lammps") in folder (the data file is beside it)."""
    monkeypatch.chdir(folder)
    lmp = lammps_module().lammps(cmdargs=["-nocite", "-log", "deck.log", "-screen", "none"])
    try:
        lmp.file("in.lammps")
        names = ["start_energy_eV", *(f"first_step_grip_{c}" for c in "xyz")]
        return {n: float(lmp.extract_variable(n)) for n in names}
    finally:
        lmp.close()


@pytest.mark.slow
def test_the_input_deck_reproduces_the_start_and_the_first_step(tmp_path, monkeypatch):
    # min_style "cg": the deck's minimisations (LAMMPS CG, the grip-force rule's rounds as LAMMPS `if`s) are the
    # run's own, so the two agree far inside the tolerances; under "newton" they agree within the minimiser's
    # tolerance only (states along the soft sliding mode differ)
    scene = tmp_path / "slide.toml"
    scene.write_text(TINY_LAMMPS_SLIDE.replace("[atomistic]\n", '[atomistic]\nmin_style = "cg"\n'))
    out = tmp_path / "out"
    assert main(["run", str(scene), "--engine", "lammps", "--out", str(out), "--no-progress"]) == 0
    result = json.loads((out / "result.json").read_text())
    folder = out / "lammps"
    deck = (folder / "in.lammps").read_text()
    assert "read_data structure.data" in deck and "min_style cg" in deck and "kolmogorov/crespi/full" in deck
    got = _run_deck(folder, monkeypatch)

    start = result["model"]["start"]
    ftol_A = start["ftol_eV_per_nm"] / ANGSTROM_PER_NM
    n_ribbon = result["model"]["atoms"]["n_ribbon"]
    # the energy a residual force of ftol on every ribbon atom does over 1e-3 A
    assert got["start_energy_eV"] == pytest.approx(start["energy_eV"], abs=n_ribbon * ftol_A * 1e-3)
    grip = [-got[f"first_step_grip_{c}"] * EV_PER_ANGSTROM_IN_NN for c in "xyz"]
    curve = result["curve"]["force_nN"]
    net_ftol_nN = result["model"]["minimiser"]["net_ftol_nN"]
    for c, f in zip(("axial", "lateral", "normal"), grip):
        assert f == pytest.approx(curve[c][1], abs=net_ftol_nN)    # the grip-force rule's tolerance

    log = (folder / "log.lammps").read_text()
    assert log.count("Iterations, force evaluations") >= 3          # the relaxation, the loaded start, step 1
    assert log.count("displace_atoms grip move") == 1               # and no load step after the first
