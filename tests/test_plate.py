"""The plate model of wide ribbons (continuum.plate): exact derivatives, convergence order, the sparse linear
algebra, agreement with the rod at b = 1 nm, and a plate scene through ``gnrvdw run``."""

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.continuum import MaterialParams, ParameterError
from gnrvdw.continuum.plate import (Grid, PlateModel, PlateSpec, SparseAlgebra, WideSheet, auto_choice, solver_options,
                             wide_sheet_peak)
from gnrvdw.continuum.plate import build as plate_build
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.ribbon import fields_for
from gnrvdw.continuum.solver import LoadPath, SolverOptions, init_path, minimize, solve_path, step
from gnrvdw.continuum import closed_form as cf
from gnrvdw.units import N_per_m_from_eV_per_nm2
from gnrvdw.validation.engines import plate_fields
from gnrvdw.validation.metrics import initial_stiffness, soliton_2d
from cli_helpers import gnrvdw_cmd as _gnrvdw

ALL = ("axial", "lateral", "normal")


@pytest.mark.parametrize("angle", [0.0, 90.0, 30.0])
@pytest.mark.parametrize("fields", [ALL, ("axial", "normal"), ("axial", "lateral"), ("axial",)])
def test_gradient_hessian_and_reaction_match_finite_differences(angle, fields):
    m = PlateModel(PlateSpec(Grid(6.0, 2.0, 4, 3), angle, fields))
    rng = np.random.default_rng(1)
    q = rng.normal(scale=0.05, size=m.n_dofs)  # moderate rotations: |w'| ~ 0.1, strains ~ 3 %
    end = np.array([0.07, 0.0, 0.0])
    _assert_exact_derivatives(m, q, end)


def _assert_exact_derivatives(m, q, end):
    """Gradient and (symmetric) sparse Hessian against central differences, and the grip force as
    dE/d(grip displacement), the grip group moving as a whole."""
    E, g, H, reac = m.evaluate(q, end)
    h = 1e-6
    eye = np.eye(m.n_dofs)
    g_fd = np.array([(m.energy(q + h * e, end) - m.energy(q - h * e, end)) / (2 * h) for e in eye])
    H_fd = np.array([(m.evaluate(q + h * e, end, 1)[1] - m.evaluate(q - h * e, end, 1)[1]) / (2 * h) for e in eye])
    Hd = H.toarray()
    assert np.abs(g_fd - g).max() < 1e-7 * np.abs(g).max()
    assert np.abs(H_fd - Hd).max() < 1e-7 * np.abs(Hd).max()
    assert np.abs(Hd - Hd.T).max() < 1e-12 * np.abs(Hd).max()
    dE = (m.energy(q, end + [h, 0, 0]) - m.energy(q, end - [h, 0, 0])) / (2 * h)
    assert reac[0] == pytest.approx(dE, rel=1e-7)


def test_flat_ab_start_is_a_stable_zero_energy_equilibrium():
    m = PlateModel(PlateSpec(Grid(5.0, 3.0, 5, 3)))
    E, g, H, reac = m.evaluate(np.zeros(m.n_dofs), np.zeros(3))
    assert E == 0.0 and np.abs(g).max() < 1e-10 and np.abs(reac).max() < 1e-10
    assert SparseAlgebra.factor(H) is not None


def test_sparse_algebra_inertia_and_lowest_mode_match_dense():
    m = PlateModel(PlateSpec(Grid(6.0, 3.0, 6, 3)))
    H = m.evaluate(np.zeros(m.n_dofs), np.array([0.03, 0, 0]))[2]
    lam = np.linalg.eigvalsh(H.toarray())
    assert lam[0] > 0 and SparseAlgebra.factor(H) is not None
    Hs = SparseAlgebra.shifted(H, -0.5 * (lam[0] + lam[1]))  # exactly one negative eigenvalue
    assert SparseAlgebra.factor(Hs) is None
    lo, v = SparseAlgebra.lowest(Hs)
    assert lo == pytest.approx(0.5 * (lam[0] - lam[1]), rel=1e-6, abs=1e-9 * abs(lam).max())
    assert np.linalg.norm(Hs @ v - lo * v) < 1e-5 * abs(lam).max()


def test_mesh_convergence_order_is_two():
    # Q1 displacements with 2x2 Gauss points (membrane, interface) and second-order finite-difference curvatures:
    # the discrete energy and the grip force converge as O(h^2) (observed 1.8-1.9 on these meshes)
    E, F = [], []
    for n in (1, 2, 4):
        m = PlateModel(PlateSpec(Grid(8.0, 4.0, 8 * n, 4 * n), 0.0))
        r = minimize(m, np.zeros(m.n_dofs), np.array([0.05, 0, 0]), SolverOptions(step_nm=0.01))
        E.append(r.energy)
        F.append(r.reaction[0])
    for X in (E, F):
        order = math.log2(abs(X[1] - X[0]) / abs(X[2] - X[1]))
        assert 1.6 < order < 2.4


def _curve(model, path, opts=SolverOptions(step_nm=0.0025)):
    st = solve_path(model, path, opts)
    d = np.array([s.t for s in st])
    F = np.array([s.reaction[0] for s in st])
    return d, F, st


@pytest.mark.slow
@pytest.mark.parametrize("angle,lateral,normal,end", [(0.0, "fixed", "free", 0.15), (0.0, "free", "free", 0.1),
                                                      (90.0, "fixed", "free", 0.2), (90.0, "free", "free", 0.08)])
def test_plate_matches_the_rod_at_b_1nm(angle, lateral, normal, end):
    # the same physics at b = 1 nm: peak force and initial stiffness within 2 % (on a short ribbon and the same
    # axial mesh; the L = 100 nm comparison is in docs/plate).  Lateral fixed holds u_y = 0 on the whole sheet
    # (plane strain): stiffer by sqrt(1 / (1 - nu^2)) = 1.3 % than the rod's uniaxial stress.
    case = Case(20.0, 1.0, angle, "slide", end, lateral=lateral, normal=normal, mesh_nm=0.5)
    rod = _curve(*build(case)[:2])
    plate = _curve(*plate_build(case, fields_for(case)[0])[:2], solver_options(0.0025))
    assert plate[1].max() == pytest.approx(rod[1].max(), rel=0.02)
    assert initial_stiffness(plate[0], plate[1]) == pytest.approx(initial_stiffness(rod[0], rod[1]), rel=0.02)
    assert all(s.stable for s in plate[2])


def test_auto_choice_and_refusals():
    assert auto_choice(Case(100.0, 1.0))[0] is False
    use, why = auto_choice(Case(100.0, 20.0))
    assert use and "plate" in why and "soliton" in why
    assert auto_choice(Case(100.0, 20.0, mode="peel"))[0] is False
    model, path, info = build(Case(20.0, 8.0, mode="slide"))
    assert info["fidelity"] == "plate" and "width 8 nm" in info["why"] and "> 1" in info["why"]
    with pytest.raises(ParameterError, match="mode = 'peel' not supported"):
        build(Case(20.0, 8.0, mode="peel", fidelity="plate"))
    with pytest.raises(ParameterError, match="grip_rotation"):
        build(Case(20.0, 8.0, fidelity="plate", grip_rotation="free"))
    with pytest.raises(ParameterError, match="GiB"):
        build(Case(2000.0, 2000.0, fidelity="plate"))


def _synthetic_band(angle_deg, length, width, fwhm=13.0, jump=0.246, tensile=False):
    """Cell centres, strains and displacements of a straight band (Gaussian profile) across a strip: the
    displacement jumps along the band (shear) or along its normal (tensile)."""
    x, y = np.meshgrid(np.linspace(0, length, 2 * int(length) + 1), np.linspace(-width / 2, width / 2,
                       2 * int(width) + 1), indexing="ij")
    xy = np.column_stack([x.ravel(), y.ravel()])
    t = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    n = np.array([-t[1], t[0]])
    d = n if tensile else t
    s = (xy - [length / 2, 0]) @ n
    sig = fwhm / (2 * math.sqrt(2 * math.log(2)))
    g = jump * np.exp(-0.5 * (s / sig) ** 2) / (sig * math.sqrt(2 * math.pi))  # d(u.d)/ds
    u = np.outer(0.5 * jump * (1 + np.vectorize(math.erf)(s / (sig * math.sqrt(2)))), d)
    # strains of u = f(s) d: e_ij = (f' / 2)(d_i n_j + d_j n_i)
    return xy, np.column_stack([g * d[0] * n[0], g * d[1] * n[1], g * (d[0] * n[1] + d[1] * n[0])]), u


def test_soliton_metrics_of_a_synthetic_band():
    # a shear band at +60 deg from x across a 100 nm square, FWHM 10 nm; then the same band tensile
    xy, e, u = _synthetic_band(60.0, 100.0, 100.0, fwhm=10.0)
    m = soliton_2d(xy, e, xy, u)
    assert m["soliton_angle_deg"] == pytest.approx(60.0, abs=1.0)
    assert m["soliton_fwhm_nm"] == pytest.approx(10.0, rel=0.1)
    assert m["soliton_type"] == "shear"
    xy, e, u = _synthetic_band(60.0, 100.0, 100.0, fwhm=10.0, tensile=True)
    assert soliton_2d(xy, e, xy, u)["soliton_type"] == "tensile"


@pytest.mark.parametrize("angle", [10.0, 55.0, 66.0, 75.0, -66.0])
def test_soliton_angle_of_a_band_cut_by_the_ribbons_edges(angle):
    # a band crossing a 30 nm strip: the cells above half its peak form a parallelogram whose ends are the free
    # edges, so their second moment leans toward the slices (62.4 deg for a 66 deg band); the centre line does not
    xy, e, u = _synthetic_band(angle, 50.0, 30.0)
    m = soliton_2d(xy, e, xy, u)
    assert m["soliton_angle_deg"] == pytest.approx(angle, abs=0.2)
    assert m["soliton_fwhm_nm"] == pytest.approx(13.0, rel=0.02)


def _band_angles(poisson, slips, length=50.0, width=30.0):
    """(band angle, jump angle) after each of the first ``slips`` slips of an unconstrained zigzag plate slide."""
    case = Case(length, width, 0.0, "slide", 0.3, lateral="free", normal="free",
                material=MaterialParams(poisson=poisson))
    model, path, _ = plate_build(case, fields_for(case)[0])
    opts = solver_options(0.0175)
    st, out = init_path(model, path, opts), []
    while len(out) < slips and st.t < path.t_end - 1e-12:
        st = step(model, path, st, opts)
        if st.slip:
            m = plate_fields.soliton_metrics(model, model.full(st.q, path.end(st.t)))
            if m["soliton_fwhm_nm"] is not None:  # a band, not the small relaxation slips between them
                assert m["soliton_least_energy_angle_deg"] == cf.soliton_band_angle_deg(
                    m["soliton_jump_angle_deg"], MaterialParams(poisson=poisson))
                out.append((m["soliton_angle_deg"], m["soliton_jump_angle_deg"]))
    return out


@pytest.mark.slow
def test_the_band_takes_the_angle_of_least_line_energy_and_follows_poissons_ratio():
    # b = 30 nm, L = 50 nm, zigzag: the band nucleates at a corner; its angle is the minimum over phi of
    # sqrt(M(phi - beta)) / sin(phi) (closed_form.soliton_band_angle_deg, with the band's own jump angle beta),
    # which depends on nu only: 70.8 deg at nu = 0, 55.9 deg at nu = 0.45 (the paper's "+-60" is neither)
    (phi0, beta0), = _band_angles(0.0, 1)
    assert 29.0 < beta0 < 33.0                                  # the jump AB -> BA, ~30 deg from the pull
    assert phi0 == pytest.approx(cf.soliton_band_angle_deg(beta0, MaterialParams(poisson=0.0)), abs=1.0)
    soft = _band_angles(0.45, 3)
    best = [cf.soliton_band_angle_deg(b, MaterialParams(poisson=0.45)) for _, b in soft]
    phis = [p for p, _ in soft]
    # nucleated steeper, the band turns toward its least-energy angle as it glides (measured 62.1, 60.3, 59.2
    # against 55.9; a longer ribbon, L = 100 nm, reaches 57.1 after seven slips)
    assert np.all(np.diff(phis) < 0) and all(p > b for p, b in zip(phis, best))
    assert phis[-1] - best[-1] < 4.0
    assert phi0 - phis[-1] > 0.7 * (cf.soliton_band_angle_deg(30.0, MaterialParams(poisson=0.0))
                                    - cf.soliton_band_angle_deg(30.0, MaterialParams(poisson=0.45)))


SCENE = """
name = "plate_cli"
[ribbon]
length_nm = 10.0
width_nm = 8.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.1
step_nm = 0.0175
[continuum]
fidelity = "plate"
"""


@pytest.mark.slow
def test_plate_scene_through_the_console_script(tmp_path):
    scene = tmp_path / "plate.toml"
    scene.write_text(SCENE)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    p = subprocess.run(_gnrvdw() + ["run", str(scene), "--engine", "continuum", "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr
    r = json.loads((out / "result.json").read_text())
    assert r["model"]["fidelity"] == "plate" and r["model"]["cells"][1] >= 2
    m = r["metrics"]
    # the initial stiffness is the rod's, (Et b / lambda_x) tanh(L / lambda_x) (Eq 27), raised at most by the
    # lateral restraint of the rigid grip edge (plane strain there: <= 1 / sqrt(1 - nu^2))
    k27 = N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(8.0, 10.0))
    assert k27 * 0.995 < m["initial_stiffness_N_per_m"] < k27 / math.sqrt(1 - 0.16**2)
    assert r["slips"]["end_displacement_nm"], "a slip within the first period"
    assert m["soliton_type"] in ("tensile", "shear", "mixed") and -90 < m["soliton_angle_deg"] <= 90
    assert (out / "plate_strain_slip1.png").stat().st_size > 5000
    import meshio
    mesh = meshio.read(out / "plate_slip1_post.vtu")
    assert mesh.points.shape[0] == (r["model"]["cells"][0] + 1) * (r["model"]["cells"][1] + 1)
    assert set(mesh.cell_data) >= {"e_xx", "e_yy", "g_xy"}
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.replace('mode = "slide"', 'mode = "peel"').replace("step_nm = 0.0175", "step_nm = 0.02"))
    p = subprocess.run(_gnrvdw() + ["run", str(bad), "--engine", "continuum", "--out", str(tmp_path / "b"), "--no-progress"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "plate" in p.stderr


@pytest.mark.parametrize("fields", [ALL, ("axial", "lateral"), ("axial", "normal")])
def test_deformable_grip_edge_derivatives(fields):
    # edge = "axial": only the axial displacement prescribed on the pulled edge, its nodes otherwise free
    m = PlateModel(PlateSpec(Grid(4.0, 2.0, 3, 2), 90.0, fields, edge="axial"))
    assert m.n_dofs == len(fields) * m.n_nodes - len(m.edge)
    rng = np.random.default_rng(3)
    q = rng.normal(scale=0.05, size=m.n_dofs)
    end = np.array([0.05, 0.0, 0.0])
    _assert_exact_derivatives(m, q, end)


def _mirror(grid, Q):
    """The sheet reflected about its centre line y = 0: node (i, j) -> (i, ny - j), lateral displacement negated."""
    idx = np.arange(grid.n_nodes)
    return Q[grid.node(idx // (grid.ny + 1), grid.ny - idx % (grid.ny + 1))] * [1.0, -1.0, 1.0]


def test_free_grip_edge_contracts_symmetrically_and_lowers_the_energy():
    # the armchair landscape is symmetric about the pulling axis, so is the equilibrium of a symmetric sheet; freeing
    # the edge's lateral motion (a constraint removed) can only lower the minimum energy, hence the force, and the
    # freed edge contracts laterally as a stretched sheet does (Poisson), which the rigid edge forbids
    g = Grid(8.0, 6.0, 8, 6)
    end = np.array([0.02, 0.0, 0.0])
    res = {}
    for edge in ("rigid", "axial"):
        m = PlateModel(PlateSpec(g, 90.0, edge=edge))
        r = minimize(m, np.zeros(m.n_dofs), end, SolverOptions(step_nm=0.01))
        assert r.stable
        res[edge] = (r, m.full(r.q, end))
    (rr, Qr), (ra, Qa) = res["rigid"], res["axial"]
    assert ra.energy < rr.energy and ra.reaction[0] < rr.reaction[0]
    for Q in (Qr, Qa):
        assert np.abs(_mirror(g, Q) - Q).max() < 1e-9
    v_edge = Qa[g.edge(g.nx), 1]
    assert v_edge[0] > 0 > v_edge[-1]  # the corners move inwards (y = -b/2 up, y = +b/2 down)
    assert np.ptp(Qr[g.edge(g.nx), 1]) < 1e-12


@pytest.mark.parametrize("edge", ["rigid", "axial"])
def test_straight_armchair_path_loses_stability_to_a_mirror_antisymmetric_mode(edge):
    # the straight (mirror-symmetric) path of an unconstrained armchair slide climbs toward AA stacking, a maximum of
    # the landscape: its lowest Hessian eigenvalue falls to zero with a mode antisymmetric about the pulling axis,
    # and the first slip leaves the symmetric subspace for the nearest BA site off the axis (Fig. 9b's stair path):
    # lateral a cos 30 deg, axial a / 2 (a the C-C bond, Sec. 2)
    import scipy.sparse.linalg as spla
    g = Grid(8.0, 6.0, 8, 6)
    m = PlateModel(PlateSpec(g, 90.0, edge=edge))
    path = LoadPath("axial", 0.1)
    opts = solver_options(0.0175)
    st = init_path(m, path, opts)
    lam_mode = []
    while not st.slip:
        st = step(m, path, st, opts)
        if not st.slip:
            H = m.evaluate(st.q, path.end(st.t))[2]
            lam, vec = spla.eigsh(H.tocsc(), k=1, sigma=-1e-6, which="LM")
            D = m.full(vec[:, 0], np.zeros(3))
            lam_mode.append((lam[0], np.linalg.norm(D - _mirror(g, D)) / (2 * np.linalg.norm(D))))
            assert np.abs(_mirror(g, m.full(st.q, path.end(st.t))) - m.full(st.q, path.end(st.t))).max() < 1e-9
    lam_last, anti_last = lam_mode[-1]
    assert lam_last < 0.1 * lam_mode[0][0] and anti_last > 0.99
    Q = m.full(st.q, path.end(st.t))
    a = m.spec.interface.bond_nm
    assert abs(Q[:, 1].mean()) == pytest.approx(a * math.sqrt(3) / 2, rel=0.05)
    assert Q[:, 0].mean() == pytest.approx(a / 2, rel=0.1)


def test_plate_edge_scene_option():
    model, path, info = plate_build(Case(20.0, 8.0, 90.0, "slide", 0.1, plate_edge="axial"), ALL)
    assert model.spec.edge == "axial" and info["plate_edge"] == "axial" and "plate_edge = 'axial'" in info["why"]
    assert plate_build(Case(20.0, 8.0, 90.0, "slide", 0.1), ALL)[2]["plate_edge"] == "rigid"
    with pytest.raises(ParameterError, match="plate_edge = 'loose'"):
        Case(20.0, 8.0, plate_edge="loose")
    from gnrvdw.validation.engines.continuum_engine import parse_options
    from gnrvdw.validation.scene import SceneError
    assert parse_options({})["plate_edge"] == "rigid"
    with pytest.raises(SceneError, match=r"plate_edge = 'x': allowed 'rigid', 'axial'"):
        parse_options({"plate_edge": "x"})


def test_grip_strip_moves_as_one_with_exact_derivatives():
    """grip_nm: the cross-sections within it of the pulled edge join the grip group (the MD grip's rigid patch)."""
    m = PlateModel(PlateSpec(Grid(6.0, 2.0, 4, 3), 30.0, ALL, grip_nm=3.0))     # hx 1.5: a strip of two cells
    assert m.grip_cells_along == 2 and len(m.edge) == 3 * 4
    rng = np.random.default_rng(2)
    q = rng.normal(scale=0.05, size=m.n_dofs)
    end = np.array([0.07, 0.0, 0.0])
    Q = m.full(q, end)
    assert np.ptp(Q[m.edge], axis=0).max() == 0.0                                  # the strip translates as one
    _assert_exact_derivatives(m, q, end)
    with pytest.raises(ParameterError, match="grip_nm"):
        PlateSpec(Grid(6.0, 2.0, 4, 3), grip_nm=6.0)


def test_grip_strip_stiffens_the_plate_as_the_rods_grip_segment():
    """At b = 1 nm the plate with a 1 nm grip strip has the rod's initial stiffness with a 1 nm rigid grip segment
    (within the 2 % of the plate-rod agreement), and both are stiffer than with the edge alone: the strip carries
    the interface's k b g in parallel with the shorter elastic part."""
    def k0(case, plate):
        model, path = (plate_build(case, fields_for(case)[0])[:2] if plate else build(case)[:2])
        d, F, _ = _curve(model, path)
        return initial_stiffness(d, F)

    kw = dict(lateral="fixed", normal="fixed", mesh_nm=0.5)
    strip = Case(10.0, 1.0, 0.0, "slide", 0.01, grip_nm=1.0, **kw)
    plain = Case(10.0, 1.0, 0.0, "slide", 0.01, **kw)
    k_plate, k_rod = k0(strip, True), k0(strip, False)
    # plane strain of the plate with lateral fixed: 1/sqrt(1 - nu^2) stiffer than the rod (see the b = 1 nm test)
    assert k_plate == pytest.approx(k_rod, rel=0.02)
    assert k_plate > k0(plain, True) * 1.01 and k_rod > k0(plain, False) * 1.01


@pytest.mark.parametrize("length,grip,mesh", [(19.986, 0.5502, "auto"), (10.0, 1.0, 0.5), (20.0, 0.7, 0.3),
                                              (100.0, 2.5, "auto")])
def test_the_grip_strip_is_whole_cells_no_longer_than_asked(length, grip, mesh):
    # the strip is the grip's length to the rounding of L into whole cells (< h^2 / L), with cells no longer
    # than the auto or pinned size: a strip shorter than one auto cell refines the axis (it used to be dropped)
    case = Case(length, 4.0, 90.0, "slide", 0.01, grip_nm=grip, mesh_nm=mesh)
    model, _, info = plate_build(case, fields_for(case)[0])
    h_asked = plate_build(Case(length, 4.0, 90.0, "slide", 0.01, mesh_nm=mesh), ("axial",))[0].grid.hx
    hx = model.grid.hx
    assert hx <= h_asked * (1 + hx / length) and model.grip_cells_along >= 1
    assert info["grip_strip_nm"] == pytest.approx(grip, abs=hx * hx / length)



@pytest.mark.parametrize("angle", [0.0, 90.0])
def test_wide_sheet_gradient_and_banded_hessian_match_finite_differences(angle):
    w = WideSheet(4.0, 0.5, angle)
    rng = np.random.default_rng(3)
    x = rng.normal(scale=0.03, size=w.n)
    E, g, ab = w.energy(x, hess=True)
    H = np.zeros((w.n, w.n))
    for k in range(ab.shape[0]):  # lower band -> dense symmetric
        i = np.arange(w.n - k)
        H[i + k, i] = ab[k, : w.n - k]
        H[i, i + k] = ab[k, : w.n - k]
    h = 1e-6
    eye = np.eye(w.n)
    g_fd = np.array([(w.energy(x + h * e, grad=False)[0] - w.energy(x - h * e, grad=False)[0]) / (2 * h) for e in eye])
    H_fd = np.array([(w.energy(x + h * e)[1] - w.energy(x - h * e)[1]) / (2 * h) for e in eye])
    assert np.abs(g_fd - g).max() < 1e-7 * np.abs(g).max()
    assert np.abs(H_fd - H).max() < 1e-6 * np.abs(H).max()


@pytest.mark.slow
def test_the_wide_sheet_limit_lies_between_the_closed_forms():
    # Fig. 13's b -> infinity (continuum.plate.wide): with the lateral motion locked (G -> infinity) and the closed
    # forms' assumptions (u_z = 0, C11 = Et) it is Eq 32 and Eq 22 exactly; the real shear modulus puts the
    # armchair peak between the unconstrained (Eq 41) and the locked one, the zigzag's near Eq 36's
    Et = MaterialParams().youngs_2d_eV_per_nm2
    locked = wide_sheet_peak(90.0, shear_factor=1e4, c11_eV_per_nm2=Et, normal=False).peak_per_width_N_per_m
    assert locked == pytest.approx(N_per_m_from_eV_per_nm2(cf.F_y_max_eV_per_nm(1.0)), rel=1e-4)
    zz_locked = wide_sheet_peak(0.0, shear_factor=1e4, c11_eV_per_nm2=Et, normal=False, lateral=False)
    assert zz_locked.peak_per_width_N_per_m == pytest.approx(N_per_m_from_eV_per_nm2(cf.F_x_max_eV_per_nm(1.0)), rel=1e-4)
    arm = wide_sheet_peak(90.0, h_nm=0.5, tol_nm=1e-5).peak_per_width_N_per_m
    arm_locked = wide_sheet_peak(90.0, shear_factor=1e4).peak_per_width_N_per_m
    free = N_per_m_from_eV_per_nm2(cf.F_y_max_eV_per_nm(1.0) / 3.0)  # Eq 41's primary peak
    assert 1.5 * free < arm < 0.85 * arm_locked
    zz = wide_sheet_peak(0.0).peak_per_width_N_per_m
    assert zz == pytest.approx(N_per_m_from_eV_per_nm2(cf.F_x_max_eV_per_nm(1.0) / 2.0), rel=0.1)
    with pytest.raises(ParameterError, match="h_nm"):
        wide_sheet_peak(0.0, h_nm=-1.0)
