"""The atomistic-dc fidelity: the rigid substrate as the analytic DC field (atomistic.substrate_field).

The field's numbers come from fitting.dc (the LAMMPS-equivalent W_DC for the MD run's KC file, cutoff 1.6 nm
and taper); the checks: the Fourier series reproduces W_DC, its forces are -dE/dx, and under LAMMPS a flat rigid
ribbon has the full-KC energy at every registry within the DC-LAMMPS agreement of the fitting tests.
"""

import json
import math
import textwrap

import numpy as np
import pytest

from gnrvdw.atomistic.builder import build_system, shift_ribbon
from gnrvdw.atomistic.errors import AtomisticSetupError
from gnrvdw.atomistic.substrate_field import SubstrateField, for_system, without_substrate
from gnrvdw.fitting.dc import AtomMonolayer, make_variant, substrate_field_mapping
from gnrvdw.fitting.kc import read_kc_file

TOL_MEV = 1e-4       # tests/test_fitting_interface_lammps.py: W_DC (lammps variant) against LAMMPS, meV per atom


@pytest.fixture(scope="module")
def W():
    return AtomMonolayer(read_kc_file("CC.KC-full"), make_variant("lammps", rcut_A=16.0, taper=True))


@pytest.fixture(scope="module")
def mapping(W):
    return substrate_field_mapping(W)


@pytest.fixture(scope="module")
def field(mapping):
    return SubstrateField.from_mapping(mapping)


@pytest.mark.slow
def test_series_reproduces_the_dc_energy(W, field):
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.uniform(-6, 6, 3000), rng.uniform(-6, 6, 3000), rng.uniform(2.9, 17.0, 3000)])
    _, _, e = field.energy_forces(x)
    assert np.abs(1e3 * e - W(x[:, 0], x[:, 1], np.minimum(x[:, 2], 16.0))).max() < 0.2 * TOL_MEV
    # beyond the cutoff nothing (the taper takes W smoothly to 0 there)
    far = field.energy_forces([[0.3, 0.1, 16.0], [0.0, 0.0, 30.0]])
    assert far[0] == 0.0 and not far[1].any()


@pytest.mark.slow
def test_tilt_series_reproduces_the_dc_tilt_derivative(W, field):
    rng = np.random.default_rng(6)
    x = np.column_stack([rng.uniform(-6, 6, 1000), rng.uniform(-6, 6, 1000), rng.uniform(2.9, 8.0, 1000)])
    V = field.tilt_derivative(x)
    assert np.abs(1e3 * V - W.tilt_gradient_meV(x[:, 0], x[:, 1], x[:, 2])).max() < 0.2 * TOL_MEV
    # and that is the derivative of the tilted-normal KC sum (Eq A1 with rho_ij against the tilted n_i)
    from gnrvdw.fitting.dc import lammps_taper
    from gnrvdw.fitting.kc import kc_attractive_meV, kc_repulsive_meV

    p, q = W.kc, np.array([0.4, 0.3, 3.4])

    def e_tilt(t):
        n = np.array([t[0], t[1], 1.0]) / math.sqrt(1.0 + t[0] ** 2 + t[1] ** 2)
        d = np.column_stack([q[0] - W.atoms[:, 0], q[1] - W.atoms[:, 1], np.full(len(W.atoms), q[2])])
        r2 = (d * d).sum(axis=1)
        r = np.sqrt(r2)
        rep = kc_repulsive_meV(r, r2 - (d @ n) ** 2, d[:, 0] ** 2 + d[:, 1] ** 2, p)
        return float((lammps_taper(r / 16.0) * (rep + kc_attractive_meV(r, p))).sum())

    assert e_tilt([0.0, 0.0]) == pytest.approx(float(W(*q)), abs=1e-9)
    h = 1e-6
    fd = [(e_tilt([h, 0]) - e_tilt([-h, 0])) / (2 * h), (e_tilt([0, h]) - e_tilt([0, -h])) / (2 * h)]
    np.testing.assert_allclose(W.tilt_gradient_meV(*q), fd, rtol=1e-6)


@pytest.mark.slow
def test_forces_are_minus_the_energy_gradient(field):
    rng = np.random.default_rng(4)
    x = np.column_stack([rng.uniform(-3, 3, 40), rng.uniform(-3, 3, 40), rng.uniform(2.0, 8.0, 40)])
    x[0, 2] = 2.1              # below the first sample: the tangent continuation, still exact derivatives
    t = rng.normal(0.0, 0.05, (40, 2))
    h = 1e-5
    for tilt in (None, t):
        _, f, _ = field.energy_forces(x, tilt)
        for d in range(3):
            dx = np.zeros(3)
            dx[d] = h
            fd = np.array([-(field.energy_forces((p + dx)[None], None if tilt is None else tilt[i:i + 1])[0]
                             - field.energy_forces((p - dx)[None], None if tilt is None else tilt[i:i + 1])[0])
                           / (2 * h) for i, p in enumerate(x)])
            np.testing.assert_allclose(f[:, d], fd, atol=1e-8 * max(1.0, np.abs(fd).max()))


@pytest.mark.slow
def test_mapping_round_trip_and_placement(mapping, field):
    again = SubstrateField.from_mapping(json.loads(json.dumps(field.to_mapping())))
    p = np.array([[0.4, -0.7, 3.3], [1.9, 2.2, 4.1]])
    np.testing.assert_array_equal(again.energy_forces(p)[2], field.energy_forces(p)[2])
    # rotated by 30 deg and moved: the placed field at R r + o equals the original at r, forces rotated
    th = math.radians(30.0)
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    o = np.array([0.5, -1.2])
    moved = field.placed(R, o)
    q = p.copy()
    q[:, :2] = p[:, :2] @ R.T + o
    e1, f1, _ = field.energy_forces(p)
    e2, f2, _ = moved.energy_forces(q)
    assert e2 == pytest.approx(e1, abs=1e-13)
    np.testing.assert_allclose(f2[:, :2], f1[:, :2] @ R.T, atol=1e-12)
    np.testing.assert_allclose(moved.tilt_derivative(q), field.tilt_derivative(p) @ R.T, atol=1e-12)
    with pytest.raises(AtomisticSetupError, match="format"):
        SubstrateField.from_mapping({**mapping, "format": "x"})
    with pytest.raises(AtomisticSetupError, match="reciprocal"):
        SubstrateField.from_mapping({**mapping, "g_per_A": (np.asarray(mapping["g_per_A"]) * 1.1).tolist()})


def test_without_substrate_keeps_the_ribbon():
    s = build_system(2.0, 0.8, 0.0, edges="hydrogen")
    r = without_substrate(s)
    assert r.substrate.sum() == 0 and r.ribbon.sum() == s.ribbon.sum()
    np.testing.assert_array_equal(r.positions_nm, s.positions_nm[s.ribbon])
    np.testing.assert_array_equal(r.grip, s.grip[s.ribbon])


# --- under LAMMPS ---------------------------------------------------------------------------------------------

def _flat_only(fld):
    """The field without its tilt series (the ribbon's normals taken along z)."""
    return SubstrateField.from_mapping({k: v for k, v in fld.to_mapping().items() if k != "tilt_eV"})


def _sims(system, fld):
    from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation

    return (RibbonSimulation(system),
            RibbonSimulation(without_substrate(system), substrate_field=for_system(fld, system.angle_deg,
                                                                                     system.bond_nm)))


@pytest.mark.lammps
@pytest.mark.parametrize("angle", [0.0, 90.0])
def test_flat_rigid_ribbon_has_the_full_kc_energy_at_every_registry(field, angle):
    a = 0.142
    base = build_system(2.0, 0.8, angle, edges="hydrogen")
    n_c = int((base.ribbon & (base.symbols == "C")).sum())
    shifts = {"AB": (0, 0, 0), "AA": (0, a, 0), "SP": (0, -a / 2, 0), "between": (0.031, 0.047, 0.02)}
    for name, d in shifts.items():
        full, dc = _sims(shift_ribbon(base, d), field)
        with full, dc:
            e1, f1 = full.evaluate()
            e2, f2 = dc.evaluate()
            r = full.ribbon_idx
            assert abs(e2 - e1) * 1e3 / n_c < TOL_MEV, name
            # every force equal: the normal ones through the first-order normal term (exact at zero tilt)
            assert np.abs(f2[r] - f1[r]).max() < 1e-6, name
    # without the tilt series the normal forces miss KC's normal terms where the registry has no symmetry
    full, flat = _sims(shift_ribbon(base, shifts["SP"]), _flat_only(field))
    with full, flat:
        dz = flat.evaluate()[1][full.ribbon_idx, 2] - full.evaluate()[1][full.ribbon_idx, 2]
        assert np.abs(dz).max() > 0.01 and abs(dz.sum()) < 1e-4


@pytest.mark.lammps
def test_lammps_forces_are_minus_the_energy_gradient(field):
    s = build_system(1.5, 0.8, 0.0, edges="hydrogen")
    pos = s.positions_nm.copy()
    pos[s.ribbon] += np.random.default_rng(5).normal(0, 0.004, (s.ribbon.sum(), 3))
    _, dc = _sims(type(s)(**{**s.__dict__, "positions_nm": pos}), field)
    with dc:
        x0 = dc.positions_A()
        _, f = dc.evaluate()
        h = 1e-4
        assert dc.field.normals
        for i in (0, 7, 30, len(x0) - 1):          # carbons (inner, edge) and an edge hydrogen (REBO only)
            for d in range(3):
                e = []
                for sgn in (1, -1):
                    x = x0.copy()
                    x[i, d] += sgn * h
                    dc.set_positions_A(x)
                    e.append(dc.evaluate()[0])
                assert f[i, d] == pytest.approx(-(e[0] - e[1]) / (2 * h), abs=2e-6)
        assert dc.field.calls >= 25


SLIDE = """
name = "tiny_slide"
[ribbon]
length_nm = 2.2
width_nm = 0.8
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.1
step_nm = 0.02
[constraints]
lateral = "fixed"
normal = "fixed"
[atomistic]
grip_nm = 0.3
start_steps = 0
"""


@pytest.mark.lammps
def test_tiny_slide_follows_full_kc(tmp_path, monkeypatch):
    """The engine's substrate = 'dc' against full KC.  The relaxed ribbon is not flat (~0.04 A rms ripple over
    the registry) and KC's repulsion depends on its tilted normals: with their first-order term the curve is
    full KC's within ~2 % (peak 0.8050 vs 0.8050 nN), without it (dc_normals = false) +8 % (0.867)."""
    from gnrvdw.validation.cli import main

    monkeypatch.setenv("GNRVDW_CACHE", str(tmp_path / "cache"))
    curves = {}
    for sub in ("atoms", "dc", "dc-flat"):
        path = tmp_path / f"{sub}.toml"
        path.write_text(textwrap.dedent(SLIDE) + f'substrate = "{"atoms" if sub == "atoms" else "dc"}"\n'
                        + ("dc_normals = false\n" if sub == "dc-flat" else ""))
        assert main(["run", str(path), "--engine", "lammps", "--out", str(tmp_path / sub), "--no-progress"]) == 0
        res = json.loads((tmp_path / sub / "result.json").read_text())
        curves[sub] = np.asarray(res["curve"]["force_nN"]["axial"])
        assert res["model"]["potentials"]["substrate"] == ("atoms" if sub == "atoms" else "dc")
    assert res["model"]["atoms"]["n_substrate"] == 0
    assert res["model"]["potentials"]["substrate_field"]["shells"] >= 13
    full, dc, flat = curves["atoms"], curves["dc"], curves["dc-flat"]
    peak = full.max()
    assert abs(dc.max() - peak) / peak < 0.01
    assert np.abs(dc - full).max() / peak < 0.03
    assert np.argmax(dc) == np.argmax(full)
    assert np.abs(flat - full).max() / peak > 3 * np.abs(dc - full).max() / peak


def test_scene_options():
    from gnrvdw.validation.engines import lammps_engine
    from gnrvdw.validation.scene import SceneError

    assert lammps_engine.parse_options({})["substrate"] == "atoms"
    assert lammps_engine.parse_options({"substrate": "dc"})["substrate"] == "dc"
    with pytest.raises(SceneError, match="substrate = 'field'"):
        lammps_engine.parse_options({"substrate": "field"})


def test_dc_needs_carbon_only_interface(tmp_path):
    from gnrvdw.validation.engines import lammps_engine
    from gnrvdw.validation.scene import SceneError, load_scene

    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(SLIDE) + 'substrate = "dc"\nhydrogen_interlayer = true\n'
                    'interlayer_file = "CH_taper.KC"\n')
    with pytest.raises(SceneError, match="hydrogen_interlayer = false"):
        lammps_engine.check(load_scene(path))
