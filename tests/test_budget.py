"""Input checked for sense before any work: the memory and time estimate (validation.budget) and the scene's
bounds on values that describe no ribbon."""

import glob
import tracemalloc
from pathlib import Path

import pytest

from gnrvdw.constants import AREA_PER_ATOM_NM2
from gnrvdw.continuum.plan import build
from gnrvdw.validation import budget
from gnrvdw.validation.budget import check_budget, estimate
from gnrvdw.validation.scene import SceneError, load_scene

ROOT = Path(__file__).resolve().parents[1]


def _scene(tmp_path, L=150.0, b=1.0, orientation="zigzag", mode="slide", extra=""):
    f = tmp_path / "s.toml"
    f.write_text(f'[ribbon]\nlength_nm = {L!r}\nwidth_nm = {b!r}\norientation = "{orientation}"\n'
                 f'[loading]\nmode = "{mode}"\n{extra}')
    return load_scene(f)


@pytest.mark.parametrize("engine", ["continuum", "lammps"])
@pytest.mark.parametrize("mode", ["slide", "peel"])
def test_a_kilometre_ribbon_is_refused_before_memory_grows(tmp_path, engine, mode):
    scene = _scene(tmp_path, L=1e9, mode=mode)
    tracemalloc.start()
    with pytest.raises(SceneError) as exc:
        check_budget(scene, engine)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1e6  # counted, not built: no mesh or atoms allocated (a built mesh would be ~8 GB)
    msg = str(exc.value)
    assert "\n" not in msg and "GB (limit" in msg and "raise it with --max-memory-gb" in msg
    assert "length_nm = 1e+09" in msg  # what dominates: the size driver named


def test_time_limit_and_the_explicit_overrides(tmp_path):
    scene = _scene(tmp_path, L=1e5, mode="peel")       # 1.6e6 nodes at lambda_z/5, 390 steps: hours
    est = estimate(scene, "continuum")
    assert 1.0 < est.time_h < 24.0 and 1.0 < est.memory_gb < 20.0
    with pytest.raises(SceneError, match=r"needs ~[\d.]+ h \(limit 1 h; raise it with --max-time-h\)"):
        check_budget(scene, "continuum", max_time_h=1.0, max_memory_gb=100.0)
    assert check_budget(scene, "continuum", max_time_h=100.0, max_memory_gb=100.0) == est
    with pytest.raises(SceneError, match=r"limit 0.5 GB; raise it with --max-memory-gb"):
        check_budget(scene, "continuum", max_memory_gb=0.5, max_time_h=100.0)


def test_a_tiny_step_is_refused_on_time(tmp_path):
    scene = _scene(tmp_path, extra="end_displacement_nm = 10.0\nstep_nm = 1e-6\n")  # 1e7 steps of the Fig 4 ribbon
    with pytest.raises(SceneError, match=r"h \(limit 24 h; raise it with --max-time-h\).*step_nm = 1e-06"):
        check_budget(scene, "continuum", max_memory_gb=1e3)


def test_a_wide_sheet_is_counted_as_a_plate(tmp_path):
    scene = _scene(tmp_path, L=1000.0, b=1000.0)          # fidelity auto -> plate, 1e6 nodes
    est = estimate(scene, "continuum")
    assert est.size["fidelity"] == "plate" and est.size["nodes"] > 1e6
    with pytest.raises(SceneError, match="plate: .* nodes"):
        check_budget(scene, "continuum", max_memory_gb=10.0)


def test_default_limits():
    meminfo = Path("/proc/meminfo")
    if meminfo.exists():
        total_gb = int(meminfo.read_text().split("MemTotal:")[1].split()[0]) * 1024 / 1e9
        assert budget.default_max_memory_gb() == pytest.approx(total_gb / 2, rel=0.01)
    assert budget.DEFAULT_MAX_TIME_H == 24.0


def test_every_example_fits_and_the_rod_count_matches_the_built_mesh():
    """The counted nodes follow continuum.ribbon.plan's mesh rules (if those change, this test says so)."""
    from gnrvdw.validation.budget import _case  # noqa: PLC0415

    for f in sorted(glob.glob(str(ROOT / "examples/*.toml"))):
        scene = load_scene(f)
        est = check_budget(scene, "continuum", max_memory_gb=4.0, max_time_h=2.0)
        if est.size["fidelity"] == "rod":
            built = build(_case(scene))[0].n_nodes
            assert est.size["nodes"] == pytest.approx(built, rel=0.1), f
    small = load_scene(ROOT / "examples/slide_zigzag_constrained_L5.toml")
    est = check_budget(small, "lammps", max_memory_gb=4.0, max_time_h=2.0)
    assert 1500 < est.size["atoms"] < 2500  # the built system: 252 ribbon + ~1650 substrate atoms


def test_more_ranks_share_the_time_not_the_system():
    scene = load_scene(ROOT / "examples/slide_zigzag_constrained.toml")
    one, four = estimate(scene, "lammps"), estimate(scene, "lammps", ranks=4)
    assert four.time_s == pytest.approx(one.time_s / 4) and four.size["atoms"] == one.size["atoms"]


# --- values that describe no ribbon ---------------------------------------------------------------------------

@pytest.mark.parametrize("L,b,orientation,words", [
    (150.0, 1e-9, "zigzag", ["width_nm = 1e-09", "two rows of atoms", ">= 0.284"]),
    (0.1, 1.0, "zigzag", ["length_nm = 0.1", "one lattice period", "0.246 nm for zigzag"]),
    (0.4, 1.0, "armchair", ["length_nm = 0.4", "0.426 nm for armchair"]),
])
def test_meaningless_sizes_are_refused_with_the_reason(tmp_path, L, b, orientation, words):
    with pytest.raises(SceneError) as exc:
        _scene(tmp_path, L=L, b=b, orientation=orientation)
    for w in words:
        assert w in str(exc.value)


def test_a_short_ribbon_above_one_period_is_a_scene(tmp_path):
    """Peels of L < 1 nm are a hard case worth running, not nonsense."""
    scene = _scene(tmp_path, L=0.5, b=0.3, orientation="armchair", mode="peel")
    assert check_budget(scene, "continuum").time_s < 60.0


def test_the_newton_minimisers_sparse_matrices_grow_with_the_ribbon_and_cg_needs_none(tmp_path):
    # n = 3 x ribbon atoms coordinates: the stiffness matrix and its factor are sparse, their bytes linear in n
    # (atomistic.newton), so the paper's L = 150 nm scene fits beside LAMMPS where dense matrices (5 x 8 n^2
    # bytes, 19 GB) did not
    runs = {L: (estimate(_scene(tmp_path, L=L), "lammps"),
                estimate(_scene(tmp_path, L=L, extra='[atomistic]\nmin_style = "cg"\n'), "lammps"))
            for L in (75.0, 150.0)}
    n = {L: 3 * (L * 1.0 / AREA_PER_ATOM_NM2 + 2 * L / 0.2) for L in runs}      # carbons and edge hydrogens
    for L, (newton, cg) in runs.items():
        assert cg.size["newton_gb"] == 0
        assert newton.size["newton_gb"] == pytest.approx(budget.NEWTON_BYTES_PER_COORDINATE * n[L] / 1e9, rel=0.01)
        assert newton.memory_gb - cg.memory_gb == pytest.approx(newton.size["newton_gb"], rel=1e-9)
        assert "min_style = 'cg' needs none" in newton.dominates
    assert runs[150.0][0].size["newton_gb"] == pytest.approx(2 * runs[75.0][0].size["newton_gb"], rel=0.01)
    assert 5 * 8 * n[150.0] ** 2 / 1e9 > 4.0 > runs[150.0][0].memory_gb
    check_budget(_scene(tmp_path, L=150.0), "lammps", max_memory_gb=4.0)
