"""atomistic.edge_runs: the axially periodic ribbon's geometry and the flat-layer identity of its KC energy."""

import numpy as np
import pytest

from gnrvdw.atomistic.edge_runs import EdgeJob, edge_geometry


@pytest.mark.parametrize("angle", [0, 90])
def test_periodic_ribbon_has_balanced_sublattices_hydrogen_edges_and_the_sheet_energy_per_carbon(angle):
    g = edge_geometry(1.0, angle)
    sheet = edge_geometry(None, angle)
    assert g["n_hydrogen"] > 0 and sheet["n_hydrogen"] == 0
    assert 0.9 < g["effective_width_nm"] < 1.2
    with EdgeJob(g) as job, EdgeJob(sheet) as ref:
        sig = job.sublattice[job.carbon]
        assert sig.sum() == 0                        # as many carbons over hexagon centres as over substrate atoms
        for t in ((0.0, 0.0, 0.0), (0.0, 0.142, 0.0), (0.07, 0.03, 0.01)):
            e, e_ref = job.kc_energy_eV(t), ref.kc_energy_eV(t)
            assert e / g["n_carbon"] == pytest.approx(e_ref / sheet["n_carbon"], rel=1e-9)
        rows = job.shape_summary()["rows"]
        assert {r["side"] for r in rows} == {-1, 1} and all(abs(r["shift_lateral_nm"]) < 1e-12 for r in rows)
        assert np.isfinite(job.ribbon_axial_force_eV_per_A())
