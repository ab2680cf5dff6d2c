"""fitting.edges on the committed edge references (docs/edges/profiles.json; no LAMMPS): the fit's checks table, the
rod's own rigid-translation stiffness against the fit's, and the identities the references must hold."""

import json
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.fitting import edges as fe

RAW = json.loads((Path(__file__).resolve().parents[1] / "docs" / "edges" / "profiles.json").read_text())
IP = fe.bulk_interface()


@pytest.mark.parametrize("angle", [0, 90])
def test_fit_has_a_checks_table_and_the_rod_carries_the_fitted_stiffness(angle):
    params, fit = fe.fit_edges(RAW, angle, IP)
    checks = fit["checks"]
    assert checks and all({"reference", "model", "rel_error"} <= set(v) for v in checks.values())
    rec = fe.records(RAW, fe.KINDS[angle])[0]
    rod = fe.rod_rigid_check(RAW, rec, IP, params)
    for c in "xy":      # the rod (RibbonModel's banded Hessian) is the rigid formula the fit checks
        assert rod[f"stiffness_{c}_N_per_m"] == pytest.approx(checks[f"b1_stiffness_{c}_N_per_m"]["model"], rel=2e-3)
    # with the edge term the b = 1 nm profile is closer to MD than without
    rod0 = fe.rod_rigid_check(RAW, rec, IP, None)
    assert rod["profile_x_max_rel_error"] < rod0["profile_x_max_rel_error"]


@pytest.mark.parametrize("key", [k for k in RAW if k != "grid" and "_b" in k])
def test_built_ribbons_have_no_edge_excess(key):
    """Flat rigid layers: every carbon's KC energy depends on its own site only, and a periodic zigzag or armchair
    ribbon has as many carbons on each sublattice, so the built ribbon is the sheet, carbon for carbon."""
    ex = fe.excess(RAW, RAW[key], "built", IP)
    assert max(np.abs(v[1]).max() for v in ex.values()) < 1e-3      # meV per nm of edge


@pytest.mark.parametrize("kind", ["zigzag", "armchair"])
def test_bundled_edges_are_the_fit_of_the_committed_references(kind):
    params = fe.bundled_edges(kind)
    fitted, _ = fe.fit_edges(RAW, 0 if kind == "zigzag" else 90, IP)
    assert params.harmonics.cos_eV_per_nm == pytest.approx(fitted.harmonics.cos_eV_per_nm, rel=1e-9, abs=1e-12)
    assert params.harmonics.sin_eV_per_nm == pytest.approx(fitted.harmonics.sin_eV_per_nm, rel=1e-9, abs=1e-12)
