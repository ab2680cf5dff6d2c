"""Real tiny LAMMPS jobs: KC spacing and registry, trimmed vs periodic substrate, quasi-static equilibrium."""

import numpy as np
import pytest

from gnrvdw.atomistic.builder import KC_AB_SPACING_NM, KC_AB_SPACINGS_NM, build_system, shift_ribbon
from gnrvdw.atomistic.errors import AtomisticSetupError, LammpsRunError
from gnrvdw.atomistic.quasistatic.driver import QuasiStaticRun
from gnrvdw.atomistic.quasistatic.interactions import Interactions
from gnrvdw.atomistic.quasistatic.options import AdaptiveSteps, Loading, Minimiser
from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation
from gnrvdw.atomistic.quasistatic.spacing import kc_equilibrium_spacing_nm
from gnrvdw.units import EV_PER_ANGSTROM_IN_NN as EV_PER_A_IN_NN

pytestmark = pytest.mark.lammps


def _energy(system, inter=Interactions()):
    with RibbonSimulation(system, inter) as sim:
        e, f = sim.evaluate()
        return e, f[sim.ribbon_idx]


def test_spacing_is_the_kc_minimum():
    # the builder's constants are the minima of the infinite AB bilayer for the options they are kept for
    assert KC_AB_SPACINGS_NM[("CC.KC-full", 1.6, True)] == KC_AB_SPACING_NM
    for (kc, cutoff_nm, taper), d in KC_AB_SPACINGS_NM.items():
        assert kc_equilibrium_spacing_nm(kc, cutoff_nm, taper) == pytest.approx(d, abs=2e-6)
    # for the finite rigid ribbon, the parabola through E(d0 - h), E(d0), E(d0 + h) has its vertex
    # within 0.001 nm of d0 (edge atoms see less substrate, which shifts the minimum only slightly)
    s = build_system(2.5, 0.8, 0.0, cutoff_nm=1.6)
    h = 0.005
    e0, _ = _energy(s)
    em, _ = _energy(shift_ribbon(s, [0, 0, -h]))
    ep, _ = _energy(shift_ribbon(s, [0, 0, h]))
    curvature = ep - 2 * e0 + em
    assert curvature > 0
    vertex = -h * (ep - em) / (2 * curvature)
    assert abs(vertex) < 0.001


def test_ab_lower_than_aa():
    ab, _ = _energy(build_system(2.5, 0.8, 0.0))
    aa, _ = _energy(build_system(2.5, 0.8, 0.0, registry="AA"))
    n = build_system(2.5, 0.8, 0.0).ribbon.sum()
    # KC: AA lies a few meV/atom above AB (Kolmogorov & Crespi 2005: ~10 meV/atom for the bilayer at fixed spacing)
    assert 1e-3 < (aa - ab) / n < 3e-2


@pytest.mark.parametrize("angle", [0.0, 90.0])
def test_trimmed_substrate_matches_periodic(angle, capsys):
    trimmed = build_system(2.5, 0.8, angle, cutoff_nm=1.6)
    periodic = build_system(2.5, 0.8, angle, cutoff_nm=1.6, periodic=True)
    # the ribbon is the same set of atoms in both (same window on the same lattice)
    assert np.allclose(trimmed.positions_nm[trimmed.ribbon], periodic.positions_nm[periodic.ribbon])
    # perturb the ribbon (a non-trivial state: every KC term and normal is exercised)
    out = {}
    for name, s in (("trimmed", trimmed), ("periodic", periodic)):
        pos = s.positions_nm.copy()
        pos[s.ribbon] += np.random.default_rng(1).normal(0, 0.003, (s.ribbon.sum(), 3))
        s = type(s)(**{**s.__dict__, "positions_nm": pos})
        with RibbonSimulation(s) as sim:
            e, f = sim.evaluate()
            out[name] = (e, f[sim.ribbon_idx], sim.force_call_s(3), s.substrate.sum())
    (e1, f1, t1, n1), (e2, f2, t2, n2) = out["trimmed"], out["periodic"]
    assert abs(e1 - e2) < 1e-6
    assert np.abs(f1 - f2).max() < 1e-6
    with capsys.disabled():
        print(f"\n[force call, angle {angle}] trimmed: {n1} substrate atoms {t1 * 1e3:.1f} ms; "
              f"periodic: {n2} substrate atoms {t2 * 1e3:.1f} ms")


def _check_steps(results, ftol_eV_per_A):
    for r in results:
        assert r.converged
        assert r.fmax_free_eV_per_A <= ftol_eV_per_A * (1 + 1e-9)
        # the net force on the free atoms is ~0 (bounded by their count times the tolerance)
        assert np.linalg.norm(r.net_force_free_eV_per_A) <= ftol_eV_per_A * 20


@pytest.mark.slow
def test_peel_fixed_equilibrium_and_work():
    """Every minimised step is an equilibrium; on a smooth branch dE/d(delta) equals the grip force.

    With the KC taper on (a smooth cutoff) the minimiser reaches 2e-4 eV/A, so the check is tight.
    """
    inter = Interactions(taper=True)
    s = build_system(2.5, 0.8, 0.0, grip_nm=0.3, travel_nm=(0, 0.3, 0.3),
                     spacing_nm=kc_equilibrium_spacing_nm(taper=True))
    mini = Minimiser(style="cg", ftol_eV_per_nm=0.002)
    with RibbonSimulation(s, inter) as sim:
        qs = QuasiStaticRun(sim, Loading("normal", 0.15, 0.05, prescribed=("axial", "lateral", "normal")), mini)
        res = [qs.relax()] + [qs.step(k) for k in (1, 2, 3)]
    _check_steps(res, mini.ftol_eV_per_A)
    assert res[0].energy_eV == pytest.approx(0.0, abs=1e-6)
    for a, b in zip(res[1:-1], res[2:]):
        work = 0.5 * (a.force_nN[2] + b.force_nN[2]) / EV_PER_A_IN_NN * 10.0 * 0.05     # eV
        assert b.energy_eV - a.energy_eV == pytest.approx(work, rel=0.03)
    # in-plane held: the grip does not move in-plane; the normal displacement is the control
    assert np.allclose([r.end_nm[2] for r in res], [0, 0.05, 0.10, 0.15], atol=1e-9)
    assert np.allclose([r.end_nm[0] for r in res[1:]], 0.0, atol=1e-9)


@pytest.mark.slow
def test_slide_equilibrium_and_free_directions():
    s = build_system(2.5, 0.8, 90.0, grip_nm=0.3, travel_nm=(0.1, 0.3, 0.5))
    mini = Minimiser(style="cg")
    with RibbonSimulation(s) as sim:
        qs = QuasiStaticRun(sim, Loading("axial", 0.04, 0.02), mini)
        res = [qs.relax(), qs.step(1), qs.step(2)]
    _check_steps(res, mini.ftol_eV_per_A)
    # lateral and normal free: the grip's reaction there is ~0; the axial one resists the pull
    for r in res[1:]:
        assert abs(r.force_nN[1]) < 0.02 and abs(r.force_nN[2]) < 0.02
        assert r.force_nN[0] > 0.05
    assert res[2].end_nm[0] == pytest.approx(0.04, abs=1e-9)


def test_lost_atoms_is_a_one_line_run_error():
    s = build_system(2.5, 0.8, 0.0)
    with RibbonSimulation(s) as sim:
        x = sim.positions_A()
        x[sim.ribbon_idx[0], 2] += 200.0     # far outside the fixed box
        sim.set_positions_A(x)
        with pytest.raises(LammpsRunError) as exc:
            sim.evaluate()
    msg = str(exc.value)
    assert "Lost atoms" in msg and "\n" not in msg


def test_missing_potential_file_and_bad_pairing():
    s = build_system(2.5, 0.8, 0.0)
    with pytest.raises(AtomisticSetupError, match="interlayer_file = 'nope.KC'"):
        RibbonSimulation(s, Interactions(interlayer_file="nope.KC"))
    h = build_system(2.5, 0.8, 0.0, edges="hydrogen")
    with pytest.raises(AtomisticSetupError, match="no C-H parameters"):
        RibbonSimulation(h, Interactions(interlayer_file="CC.KC-full", hydrogen_interlayer=True))
    with pytest.raises(AtomisticSetupError, match="tersoff"):
        RibbonSimulation(h, Interactions(intralayer="tersoff", interlayer_file="CH_taper.KC"))


def test_hydrogen_edges_and_other_intralayer_potentials_run():
    h = build_system(2.5, 0.8, 0.0, edges="hydrogen")
    e_h, f_h = _energy(h, Interactions(interlayer_file="CH_taper.KC", hydrogen_interlayer=True))
    e_c, f_c = _energy(h)       # the H atoms only passivate: KC between the carbons alone
    assert e_c > e_h            # with CH_taper.KC the H atoms add adhesion
    s = build_system(2.5, 0.8, 0.0)
    e_t, f_t = _energy(s, Interactions(intralayer="tersoff"))
    e_a, f_a = _energy(s, Interactions(intralayer="airebo"))
    for e, f in ((e_h, f_h), (e_c, f_c), (e_t, f_t), (e_a, f_a)):
        assert np.isfinite(e) and e < 0 and np.all(np.isfinite(f))
    # newton's third law inside the ribbon: the ribbon's net in-plane force comes only from the substrate,
    # which is tiny for a flat AB ribbon
    assert np.abs(f_t[:, :2].sum(axis=0)).max() < 1e-3


def test_grip_reaction_is_the_total_potential_force_on_the_grip():
    """fix setforce's vector (what QuasiStaticRun reads) is the grip's summed potential force, all
    three components, even those it does not set; fix aveforce gives every grip atom the mean."""
    s = build_system(2.5, 0.8, 0.0, grip_nm=0.3)
    with RibbonSimulation(s) as sim:
        x = sim.positions_A()
        x[sim.ribbon_idx] += np.random.default_rng(0).normal(0, 0.02, (len(sim.ribbon_idx), 3))
        sim.set_positions_A(x)
        _, raw = sim.evaluate()
        total = raw[sim.grip_idx].sum(axis=0)
        sim.commands(["fix gsum grip setforce NULL NULL 0.0", "fix gave grip aveforce 0.0 0.0 NULL"])
        _, f = sim.evaluate()
        v = np.array([sim.lmp.extract_fix("gsum", 0, 1, i) for i in range(3)])
    assert np.allclose(v, total, atol=1e-10)
    g = f[sim.grip_idx]
    assert np.allclose(g[:, 2], 0.0) and np.allclose(g[:, :2], total[:2] / len(g), atol=1e-12)


@pytest.mark.slow
def test_slide_lifted_holds_the_height():
    s = build_system(2.2, 0.8, 0.0, grip_nm=0.3, travel_nm=(0.1, 0.3, 0.6))
    mini = Minimiser(style="cg")
    with RibbonSimulation(s) as sim:
        qs = QuasiStaticRun(sim, Loading("axial", 0.04, 0.02, lift_nm=0.1, prescribed=("axial", "lateral", "normal")), mini)
        res = [qs.relax(), qs.step(1), qs.step(2)]
    _check_steps(res, mini.ftol_eV_per_A)
    assert np.allclose([r.end_nm[2] for r in res], 0.1, atol=1e-9)     # lifted, then slid at that height
    assert np.allclose([r.end_nm[1] for r in res], 0.0, atol=1e-9)     # the lifted end held laterally, as the continuum's
    assert all(r.force_nN[2] > 0.1 for r in res)                       # holding it up against adhesion
    assert res[0].energy_eV > 0.05                                      # above the flat start
    assert res[2].end_nm[0] == pytest.approx(0.04, abs=1e-9)


def test_untapered_kc_runs_at_a_looser_tolerance():
    """taper = false (KC as parametrised) works, but only to ~2e-3 eV/A (see Interactions)."""
    inter = Interactions(taper=False)
    s = build_system(2.2, 0.8, 0.0, grip_nm=0.3, travel_nm=(0.1, 0.3, 0.5),
                     spacing_nm=kc_equilibrium_spacing_nm(taper=False))
    mini = Minimiser(style="cg", ftol_eV_per_nm=0.02)
    with RibbonSimulation(s, inter) as sim:
        qs = QuasiStaticRun(sim, Loading("axial", 0.02, 0.02), mini)
        res = [qs.relax(), qs.step(1)]
    _check_steps(res, mini.ftol_eV_per_A)
    assert res[1].force_nN[0] > 0.05


@pytest.mark.slow
def test_bare_edges_stretch_the_ribbon_hydrogen_edges_do_not():
    """Edge stress: relaxed on the substrate, a bare 1 nm zigzag ribbon is ~2 % longer than the lattice it was cut
    from (REBO's dangling-bond edges want to be longer), a hydrogen-passivated one keeps the substrate's period.
    This is why the scene default is edges = "hydrogen" (docs/scene.md)."""
    strain = {}
    for edges in ("bare", "hydrogen"):
        s = build_system(4.0, 1.0, 0.0, edges=edges)
        with RibbonSimulation(s) as sim:
            x0 = sim.positions_A()[sim.ribbon_idx]
            x1 = QuasiStaticRun(sim, Loading("axial", 0.05, 0.05), Minimiser(style="cg")).relax().positions_A
        carbon = s.symbols[s.ribbon] == "C"
        middle = carbon & (np.abs(x0[:, 0]) < 12.0)          # away from the ribbon's two ends
        strain[edges] = np.polyfit(x0[middle, 0], x1[middle, 0], 1)[0] - 1.0
    assert 0.01 < strain["bare"] < 0.03
    assert abs(strain["hydrogen"]) < 1e-3


@pytest.mark.slow
def test_predictor_and_adaptive_steps_reproduce_the_fixed_step_curve():
    """A tiny constrained zigzag slide over its first force maximum (at ~0.065 nm): fixed scene steps with
    only the grip moved, against the quadratic predictor with adaptive steps.  Both stop on the grip-force
    rule (net residual force on the free atoms <= 0.002 nN), which bounds each run's grip-force error; so
    the two curves agree within 2.5 x that (two such errors and a margin) wherever both have a point, the
    maximum is recorded at the same grid point, and the new way costs fewer force calls."""
    s = build_system(2.2, 1.0, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.2, 0.3, 0.5))
    # start_steps = 3 at the scene's step: the adaptive run keeps its first three steps one grid step long (the
    # points the initial stiffness is read from)
    loading = Loading("axial", 0.08, 0.005, lateral="fixed", normal="fixed", start_steps=3)
    mini = Minimiser(style="cg", net_ftol_nN=0.002)
    runs = {}
    for name, kw in (("fixed", dict(predictor="none")),
                     ("new", dict(predictor="quadratic", adaptive=AdaptiveSteps(max_step_nm=0.02)))):
        with RibbonSimulation(s) as sim:
            qs = QuasiStaticRun(sim, loading, mini, **kw)
            res = [qs.relax()]
            while not qs.finished:
                res.append(qs.advance())
            assert sim.force_calls == sum(r.force_calls for r in res)
        _check_steps(res, mini.ftol_eV_per_A)
        runs[name] = res
    fixed = {round(r.end_displacement_nm / 0.005): r for r in runs["fixed"]}
    assert len(fixed) == 17
    new = runs["new"]
    assert len(new) < len(fixed)                          # some steps were longer than the scene's
    assert [round(r.end_displacement_nm / 0.005) for r in new[:4]] == [0, 1, 2, 3]
    for r in new:
        k = round(r.end_displacement_nm / 0.005)
        assert r.end_displacement_nm == pytest.approx(0.005 * k, abs=1e-12)      # on the scene's grid
        assert r.force_nN[0] == pytest.approx(fixed[k].force_nN[0], abs=2.5 * 0.002)
        assert r.energy_eV == pytest.approx(fixed[k].energy_eV, abs=2e-4)
    peak_fixed = max(fixed.values(), key=lambda r: r.force_nN[0])
    peak_new = max(new, key=lambda r: r.force_nN[0])
    assert peak_new.end_displacement_nm == pytest.approx(peak_fixed.end_displacement_nm)
    assert sum(r.force_calls for r in new[1:]) < sum(r.force_calls for r in runs["fixed"][1:])


def test_the_edges_offset_the_relaxed_start_as_one_over_the_width():
    """A hydrogen-edged zigzag ribbon relaxed on full KC does not stay on the built AB registry: its edges relax
    and the whole ribbon shifts sideways until the interface force on its interior balances theirs.  An edge
    force against an areal stiffness: the offset goes as 1 / b (measured 6.40 and 3.11 pm at b = 1 and 2 nm,
    L = 2.5 nm; 7.15 pm for the matrix's 5 nm ribbon).  KC's AB well is sharp enough that this moves the rigid-
    translation stiffness (measured relaxed / built 0.753 and 0.898): the edge-free continuum starts on the
    ideal registry (docs/compare.md).  The stiffness is the energy's second difference; it must equal minus the
    derivative of the summed interface force (central differences of the forces)."""
    offset_nm, softening = {}, {}
    for b in (1.0, 2.0):
        s = build_system(2.5, b, 0.0, edges="hydrogen", grip_nm=0.3)
        with RibbonSimulation(s) as sim:
            built = sim.positions_A()
            k_built = sim.rigid_translation_stiffness_N_per_m(built)
            if b == 1.0:           # before any fix: the forces are the potential's own
                h = 0.01
                fx = []
                for u in (-h, h):
                    x = built.copy()
                    x[sim.ribbon_idx, 0] += u
                    fx.append(sim.evaluate_positions(x)[1][sim.ribbon_idx, 0].sum())
                assert k_built == pytest.approx(-(fx[1] - fx[0]) / (2 * h) * EV_PER_A_IN_NN * 10.0, rel=2e-3)
                assert k_built > 0
            qs = QuasiStaticRun(sim, Loading("axial", 0.01, 0.01), Minimiser(style="cg", ftol_eV_per_nm=0.001))
            qs.relax()
            c = sim.ribbon_idx[s.symbols[sim.ribbon_idx] == "C"]
            offset_nm[b] = (qs.ref_A[c] - built[c]).mean(axis=0) / 10.0
            softening[b] = sim.rigid_translation_stiffness_N_per_m(qs.ref_A) / k_built
    lateral = {b: o[1] for b, o in offset_nm.items()}
    assert 0.004 < abs(lateral[1.0]) < 0.010 and abs(offset_nm[1.0][0]) < 1e-4   # sideways, not along the axis
    assert lateral[1.0] / lateral[2.0] == pytest.approx(2.0, rel=0.15)
    assert softening[1.0] < softening[2.0] < 1.0
