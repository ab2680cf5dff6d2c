"""The Newton minimiser of the load steps (atomistic.newton, min_style "newton"), real LAMMPS on tiny ribbons.

Energy first: the generalised force g = T^T f is minus the energy's gradient in the generalised coordinates, and
the stiffness K (finite differences of the forces, atoms coloured by distance) is the derivative of -g; the
coloured K is the dense finite-difference K; and the minimiser reproduces the fixed-step CG curve."""

import numpy as np
import pytest

from gnrvdw.atomistic.builder import build_system
from gnrvdw.atomistic.newton import NewtonOptions, colour_atoms, fd_stiffness
from gnrvdw.atomistic.quasistatic.driver import QuasiStaticRun
from gnrvdw.atomistic.quasistatic.options import AdaptiveSteps, Loading, Minimiser
from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation

pytestmark = pytest.mark.lammps


def test_colouring_separates_atoms_closer_than_the_distance():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 30, (200, 3)) * [1, 1, 0.1]
    c = colour_atoms(x, 6.0)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    same = c[:, None] == c[None]
    np.fill_diagonal(same, False)
    assert d[same].min() >= 6.0
    assert c.max() + 1 < len(x) / 3                     # far fewer calls than atoms
    assert (colour_atoms(x, np.inf) == np.arange(len(x))).all()


@pytest.fixture(scope="module")
def free_slide():
    """A 2 nm zigzag ribbon under an unconstrained slide's grip conditions (axial held; lateral and normal one
    rigid translation each), moved off its built lattice so that every coupling is active (no symmetry zeros)."""
    s = build_system(2.0, 0.8, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.1, 0.1, 0.1))
    with RibbonSimulation(s) as sim:
        qs = QuasiStaticRun(sim, Loading("axial", 0.01, 0.005), Minimiser(style="cg"), predictor="quadratic")
        qs._set_phase("load")
        x = sim.positions_A()
        rng = np.random.default_rng(0)
        x[sim.ribbon_idx] += 0.03 * rng.standard_normal((len(sim.ribbon_idx), 3))
        yield sim, qs._newton_dofs(), x


def test_evaluation_without_setup_is_the_full_evaluation(free_slide):
    sim, dofs, x = free_slide
    grip = lambda: np.array([sim.lmp.extract_fix("gsum", 0, 1, i) for i in range(3)])   # noqa: E731
    sim.set_positions_A(x)
    e_ref, f_ref = sim.evaluate()                        # run 0: the full setup
    grip_ref = grip()
    sim.command("run 0 post no")                         # any command: the next evaluation sets up again
    y = dofs.apply(x, np.full(dofs.n, 0.01))
    e1, f1 = sim.evaluate_positions(y)                   # full setup
    e2, f2 = sim.evaluate_positions(x)                   # run 1 pre no
    assert e2 == pytest.approx(e_ref, rel=0, abs=1e-9)
    assert np.abs(f2 - f_ref).max() < 1e-9
    assert np.abs(grip() - grip_ref).max() < 1e-9       # the grip force the curve records (fix setforce's vector)
    far = x.copy()
    far[sim.ribbon_idx, 0] += 1.5                        # beyond half the skin: LAMMPS rebuilds its lists
    sim.set_positions_A(far)
    e_far, f_far = sim.evaluate()
    e3, f3 = sim.evaluate_positions(x)
    e4, f4 = sim.evaluate_positions(far)
    assert e4 == pytest.approx(e_far, rel=0, abs=1e-9) and np.abs(f4 - f_far).max() < 1e-9


def test_generalised_force_is_minus_the_energy_gradient(free_slide):
    sim, dofs, x = free_slide
    e, f = sim.evaluate_positions(x)
    held = np.ones(f.shape, bool)                         # components no coordinate moves: the fixes zero them
    held[dofs.atom, dofs.comp] = False
    for idx, c in dofs.groups:
        held[idx, c] = False
        assert np.ptp(f[idx, c]) < 1e-12                  # fix aveforce: one force for the rigid grip
    assert np.abs(f[held]).max() == 0.0
    assert len(dofs.groups) == 2                          # the grip's lateral and normal translations
    g = dofs.force(f)
    rng = np.random.default_rng(2)
    for _ in range(3):
        v = rng.standard_normal(dofs.n)
        v /= np.linalg.norm(v)
        eps = 1e-4
        ep, _ = sim.evaluate_positions(dofs.apply(x, eps * v))
        em, _ = sim.evaluate_positions(dofs.apply(x, -eps * v))
        assert (ep - em) / (2 * eps) == pytest.approx(-g @ v, rel=1e-5, abs=1e-7)


def test_coloured_stiffness_is_the_dense_fd_stiffness_and_the_forces_derivative(free_slide):
    sim, dofs, x = free_slide
    e, f = sim.evaluate_positions(x)
    K_dense, calls_dense = fd_stiffness(sim.evaluate_positions, x, f, dofs, np.inf)
    K_sparse, calls = fd_stiffness(sim.evaluate_positions, x, f, dofs, NewtonOptions().colour_distance_A)
    assert calls_dense == dofs.n
    assert calls < 0.6 * calls_dense
    # the coloured K holds only its pattern, symmetric (the grip translations' rows and columns full)
    assert K_sparse.nnz < 0.6 * dofs.n ** 2 and (K_sparse != K_sparse.T).nnz == 0
    K, K_dense = K_sparse.toarray(), K_dense.toarray()
    print(f"\ndofs {dofs.n}: dense {calls_dense} calls, coloured {calls}; max |K - K_dense| "
          f"{np.abs(K - K_dense).max():.2e} eV/A^2 of max |K| {np.abs(K_dense).max():.1f}")
    assert np.abs(K - K_dense).max() <= 1e-6 * np.abs(K_dense).max()
    # K is the derivative of -g: against central differences of the forces along random directions; the forward
    # differences of K are first order in h (their error halves with h)
    g = lambda y: dofs.force(sim.evaluate_positions(y)[1])      # noqa: E731
    K2, _ = fd_stiffness(sim.evaluate_positions, x, f, dofs, NewtonOptions().colour_distance_A, h_A=2e-3)
    rng = np.random.default_rng(3)
    for _ in range(2):
        v = rng.standard_normal(dofs.n)
        eps = 2e-4
        kv = -(g(dofs.apply(x, eps * v)) - g(dofs.apply(x, -eps * v))) / (2 * eps)
        err1, err2 = (float(np.abs(k @ v - kv).max() / np.abs(kv).max()) for k in (K, K2))
        print(f"|Kv - dg| / |dg|: h 2e-3 {err2:.2e}, h 1e-3 {err1:.2e}")
        assert err1 < 1e-2 and 0.4 < err1 / err2 < 0.6


def _run(system, loading, minimiser, **kw):
    with RibbonSimulation(system) as sim:
        qs = QuasiStaticRun(sim, loading, minimiser, **kw)
        res = [qs.relax()]
        while not qs.finished:
            res.append(qs.advance())
        assert sim.force_calls == sum(r.force_calls for r in res)
        return res, qs.describe()


@pytest.mark.slow
def test_newton_reproduces_the_fixed_step_cg_curve():
    """The tiny constrained zigzag slide over its first force maximum (at ~0.07 nm; tests/test_atomistic_lammps.py):
    fixed scene steps by LAMMPS CG with only the grip moved, against min_style "newton" from the quadratic
    predictor with adaptive steps.  Both stop on the same rules (every atom's force <= ftol, the free atoms' net
    axial force <= 0.002 nN: each grip force is within that of the equilibrium's) and relax the start to the
    engine's start tolerance (at the plain ftol the relaxed start of CG sits 4e-4 eV off along the soft sliding
    mode, Newton's converges past its tolerance: both curves then shift), so the curves agree within 2.5 x 0.002 nN
    wherever both have a point, the maximum is at the same grid point, and Newton costs a fraction of the calls."""
    s = build_system(2.2, 1.0, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.2, 0.3, 0.5))
    step = 0.01
    loading = Loading("axial", 0.08, step, lateral="fixed", normal="fixed")
    fixed, _ = _run(s, loading, Minimiser(style="cg", net_ftol_nN=0.002), predictor="none", start_ftol_eV_per_nm=0.001)
    new, model = _run(s, loading, Minimiser(style="newton", net_ftol_nN=0.002, slip_style="cg"), predictor="quadratic",
                      adaptive=AdaptiveSteps(max_step_nm=0.04), start_ftol_eV_per_nm=0.001)
    by_grid = {round(r.end_displacement_nm / step): r for r in fixed}
    assert len(by_grid) == 9 and len(new) < len(fixed)
    for r in new:
        k = round(r.end_displacement_nm / step)
        assert r.converged and r.fmax_free_eV_per_A <= Minimiser().ftol_eV_per_A
        assert r.force_nN[0] == pytest.approx(by_grid[k].force_nN[0], abs=2.5 * 0.002)
        assert r.energy_eV == pytest.approx(by_grid[k].energy_eV, abs=2e-4)
    peak_fixed = max(fixed, key=lambda r: r.force_nN[0])
    peak_new = max(new, key=lambda r: r.force_nN[0])
    assert peak_new.end_displacement_nm == pytest.approx(peak_fixed.end_displacement_nm)
    calls_fixed, calls_new = (sum(r.force_calls for r in rs) for rs in (fixed, new))
    print(f"\nforce calls: fixed-step CG {calls_fixed}, newton {calls_new}; {model['newton']}")
    assert calls_new < calls_fixed / 4
    assert model["newton"]["stiffness_matrices"] >= 2 and model["newton"]["fallbacks"] == 0


@pytest.mark.slow
def test_newton_slips_where_fixed_step_cg_slips():
    """A 1.2 nm ribbon lifted by its fully held grip (peel-fixed) comes off the substrate at 0.35 nm: a slip (the
    energy released in the step).  Newton takes the steps before it and the slip step is then redone by CG from the
    plain start (only the grip moved), as the fixed-step CG run takes every step: the slip is at the same grid point,
    and every grip force agrees within 2.5 x the grip-force rule's 0.002 nN."""
    s = build_system(1.2, 0.8, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.1, 0.1, 0.5))
    step = 0.05
    loading = Loading("normal", 0.4, step, prescribed=("axial", "lateral", "normal"))
    fixed, _ = _run(s, loading, Minimiser(style="cg", net_ftol_nN=0.002), predictor="none", start_ftol_eV_per_nm=0.001)
    new, model = _run(s, loading, Minimiser(style="newton", net_ftol_nN=0.002, slip_style="cg"), predictor="quadratic",
                      adaptive=AdaptiveSteps(max_step_nm=0.2), start_ftol_eV_per_nm=0.001)
    slips = [[r.end_displacement_nm for r in rs if r.slip] for rs in (fixed, new)]
    assert slips[0] == pytest.approx([0.35]) and slips[1] == pytest.approx(slips[0])
    by_grid = {round(r.end_displacement_nm / step): r for r in fixed}
    for r in new:
        assert r.force_nN[2] == pytest.approx(by_grid[round(r.end_displacement_nm / step)].force_nN[2], abs=2.5 * 0.002)
    print(f"\nforce calls: fixed-step CG {sum(r.force_calls for r in fixed)}, newton {sum(r.force_calls for r in new)};"
          f" {model['newton']}")
    assert sum(r.force_calls for r in new) < sum(r.force_calls for r in fixed)


def test_saddle_exit_leaves_the_symmetric_path_where_its_lowest_mode_turns_negative():
    """A mirror-symmetric start (an unconstrained armchair slide) has no force along the antisymmetric mode, so a
    minimiser climbs the straight path past its bifurcation; with saddle_exit every accepted state's lowest
    stiffness mode is checked and a negative one is followed, as the continuum does.  Measured on this 2.5 nm
    ribbon: one exit, at 0.025 nm (where the lowest eigenvalue crosses zero); the curve leaves the axis (the
    end 0.034 nm sideways at the peak) and peaks at 0.567 nN against 0.611 on the straight path.  Before the
    exit both runs are the same: the check moves nothing."""
    out = {}
    for exit_ in (False, True):
        s = build_system(2.5, 0.8, 90.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.1, 0.2, 0.1))
        with RibbonSimulation(s) as sim:
            qs = QuasiStaticRun(sim, Loading("axial", 0.045, 0.0025), Minimiser(style="newton", slip_style="cg"),
                                predictor="quadratic", saddle_exit=exit_)
            res = [qs.relax()] + [qs.step(k) for k in range(1, 19)]
            out[exit_] = (np.array([r.force_nN[0] for r in res]), np.array([r.end_nm[1] for r in res]),
                          qs.describe().get("saddle_exit"))
    (f0, lat0, _), (f1, lat1, info) = out[False], out[True]
    assert info["exits"] >= 1 and info["checks"] == 18
    first = int(np.flatnonzero(np.abs(f1 - f0) > 1e-3)[0])
    assert 6 <= first <= 12                                   # the bifurcation: 0.015-0.03 nm
    assert np.abs(lat0[:first]).max() < 2e-3                  # the straight path keeps the end on the axis
    i = int(np.argmax(f1))
    assert abs(lat1[i]) > 0.01                                # the exit's branch leaves it
    assert f1.max() < 0.97 * f0.max()


def test_saddle_exit_without_the_newton_minimiser_is_refused_before_any_work(tmp_path):
    import subprocess
    import textwrap

    from cli_helpers import TINY_LAMMPS_SLIDE, gnrvdw_cmd, one_line, repo_env
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(TINY_LAMMPS_SLIDE) + 'min_style = "cg"\nsaddle_exit = true\n')
    p = subprocess.run(gnrvdw_cmd() + ["run", str(path), "--engine", "lammps", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, env=repo_env(), timeout=120)
    line = one_line(p.stderr)
    assert p.returncode == 2 and "saddle_exit" in line and "newton" in line, line
    assert not (tmp_path / "out").exists()


def test_sparse_and_dense_linear_algebra_give_the_same_curve(monkeypatch):
    """The same Newton run with K + sigma I factorised sparse (the default, SuperLU) and dense (Cholesky): the
    factors solve the same matrix to rounding, so the minimiser takes the same steps and the curves agree to the
    minimiser's tolerance (the grip-force rule's 0.002 nN) -- the tiny 2 nm free slide, over the start of its
    first sliding ramp."""
    from functools import partial

    from gnrvdw.atomistic import newton as newton_module
    out = {}
    for algebra in ("sparse", "dense"):
        monkeypatch.setattr(newton_module, "NewtonOptions", partial(NewtonOptions, linear_algebra=algebra))
        s = build_system(2.0, 0.8, 0.0, edges="hydrogen", grip_nm=0.3, travel_nm=(0.1, 0.1, 0.1))
        with RibbonSimulation(s) as sim:
            qs = QuasiStaticRun(sim, Loading("axial", 0.03, 0.005), Minimiser(style="newton", net_ftol_nN=0.002),
                                predictor="quadratic")
            res = [qs.relax()] + [qs.step(k) for k in range(1, 7)]
            assert qs.newton.options.linear_algebra == algebra and qs.newton.hessians >= 1
            out[algebra] = (np.array([r.force_nN for r in res]), np.array([r.energy_eV for r in res]),
                            [r.converged for r in res], qs.describe()["newton"])
    (fs, es, cs, ms), (fd, ed, cd, md) = out["sparse"], out["dense"]
    print(f"\nmax |dF| {np.abs(fs - fd).max():.2e} nN, max |dE| {np.abs(es - ed).max():.2e} eV; sparse {ms}, "
          f"dense {md}")
    assert all(cs) and all(cd)
    assert np.abs(fs - fd).max() <= 0.002
    assert np.abs(es - ed).max() <= 1e-4
    assert ms["fallbacks"] == md["fallbacks"] == 0
