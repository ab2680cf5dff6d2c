"""Hard cases of refused, failed and expensive input, and of the runner's promises under them:

* np = 2: the same curve as np = 1, the summary line printed and curve.png written (rank 0 writes, the others
  wait for it);
* the force = dE/ddelta at vanishing corrugation (epsilon1 = 1e-6 meV; epsilon1 = 0 itself: tests/test_superlubric.py);
* a mesh too coarse for the peel front: refused before anything runs;
* a refused or failed run keeps the previous result (the runner writes beside it and checks before it touches
  the output folder);
* length_nm = 1e9 and the other inputs of KNOWN_BAD refused from a memory and time estimate, quickly, in one
  line; implausible parameter files refused;
* the scene-file property (tests/test_scene_properties.py) over every fidelity-mode pair and valid but huge
  values.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
# the generator and the harness of the scene-file property (tests/ is on sys.path: pytest's rootdir import mode)
from test_scene_properties import (IMPLAUSIBLE_PARAM_FILES, check_one, mutation, previous_result,  # noqa: F401
                                   tiny_scene)

from cli_helpers import TINY_LAMMPS_SLIDE, gnrvdw_cmd as _gnrvdw, one_line as _one_line, repo_env as _env
from cli_helpers import write_scene as _scene
from gnrvdw.units import EV_PER_NM_IN_NN as NN

ROOT = Path(__file__).resolve().parents[1]



def _run(args, timeout=300, **kw):
    return subprocess.run(_gnrvdw() + args, capture_output=True, text=True, timeout=timeout, env=_env(), **kw)


LSLIDE = TINY_LAMMPS_SLIDE.replace("end_displacement_nm = 0.1", "end_displacement_nm = 0.04")


@pytest.mark.lammps
@pytest.mark.slow
def test_np1_vs_np2_same_curve_summary_line_and_plot(tmp_path):
    """mpirun -np 2 gnrvdw run --engine lammps: LAMMPS's domain decomposition changes only the round-off and
    the minimiser's path along soft modes.  Expected: the same curve within the minimiser tolerance (the net
    residual force of both runs); and the run reports like np = 1: rank 0 prints the summary line and writes
    curve.png.  Fails today: under np = 2 nothing is printed and no curve.png is written."""
    mpirun = Path(sys.executable).parent / "mpirun"
    if not mpirun.exists():
        pytest.skip("no mpirun next to the interpreter")
    scene = _scene(tmp_path, "slide", LSLIDE)
    one, two = tmp_path / "np1", tmp_path / "np2"
    p1 = _run(["run", str(scene), "--engine", "lammps", "--out", str(one), "--no-progress"])
    assert p1.returncode == 0, p1.stderr
    p2 = subprocess.run([str(mpirun), "-np", "2", sys.executable, "-m", "gnrvdw.validation.cli", "run", str(scene),
                         "--engine", "lammps", "--out", str(two), "--no-progress"],
                        capture_output=True, text=True, timeout=300, env=_env())
    assert p2.returncode == 0, p2.stderr[-2000:]
    r1, r2 = (json.loads((d / "result.json").read_text()) for d in (one, two))
    assert r2["model"]["nprocs"] == 2
    tol = max(1e-3, r1["model"]["minimiser"]["max_net_residual_force_nN"]
              + r2["model"]["minimiser"]["max_net_residual_force_nN"])
    dF = np.abs(np.subtract(r1["curve"]["force_nN"]["axial"], r2["curve"]["force_nN"]["axial"])).max()
    print(f"\n[hard] np=1 vs np=2: max |dF| {dF:.2e} nN (tolerance {tol:.2e})")
    assert dF <= tol
    summary = [ln for ln in p2.stdout.splitlines() if "result.json" in ln]
    assert len(summary) == 1 and "tiny_slide" in summary[0], p2.stdout
    assert (two / "curve.png").exists() and (two / "curve.png").stat().st_size > 1000


SUPERLUBRIC = """
name = "superlubric"
[ribbon]
length_nm = 10.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.3
step_nm = 0.0025
[interface]
epsilon1_meV = {eps1}
"""


@pytest.mark.slow
def test_force_is_dE_ddelta_at_vanishing_corrugation(tmp_path):
    """epsilon1 = 1e-6 meV: the force must stay the derivative of the energy however weak the corrugation.
    Expected: |F - dE/ddelta| (midpoint of each step vs the energy difference) < 1 % of the force range.
    Fails today: 0.8x the range (7.1e-5 nN against a range of 8.7e-5 nN): most steps take no Newton iteration,
    the solver's tolerances being absolute."""
    scene = _scene(tmp_path, "s", SUPERLUBRIC.format(eps1="1e-6"))
    p = _run(["run", str(scene), "--out", str(tmp_path / "o"), "--no-progress"])
    assert p.returncode == 0, p.stderr
    c = json.loads((tmp_path / "o" / "result.json").read_text())["curve"]
    d, F, E = (np.array(x) for x in (c["end_displacement_nm"], c["force_nN"]["axial"], c["energy_eV"]))
    dEdd = np.diff(E) / np.diff(d) * NN
    mismatch = np.abs(0.5 * (F[1:] + F[:-1]) - dEdd).max()
    assert mismatch < 0.01 * (F.max() - F.min())


@pytest.mark.slow
def test_a_mesh_too_coarse_for_the_peel_front_is_refined_or_refused(tmp_path):
    """mesh_nm = 1.5 on a peel: lambda_z = 0.32 nm is not resolved (the front spans one element).  Expected:
    refused with one line naming mesh_nm (exit 2), or refined with a note in model.why and the auto mesh's
    peak (2 %).  Fails today: it runs and reports a peak 71 % too high (0.86 nN against 0.50)."""
    text = """
        name = "coarse_peel"
        [ribbon]
        length_nm = 7.0
        width_nm = 1.0
        orientation = "zigzag"
        [loading]
        mode = "peel"
        end_displacement_nm = 1.0
        step_nm = 0.01
        """
    fine = _scene(tmp_path, "fine", text)
    coarse = _scene(tmp_path, "coarse", text + "[continuum]\nmesh_nm = 1.5\n")
    assert _run(["run", str(fine), "--out", str(tmp_path / "f"), "--no-progress"]).returncode == 0
    p = _run(["run", str(coarse), "--out", str(tmp_path / "c"), "--no-progress"])
    if p.returncode == 2:
        assert "mesh_nm" in _one_line(p.stderr)
        return
    assert p.returncode == 0
    rf, rc = (json.loads((tmp_path / d / "result.json").read_text()) for d in ("f", "c"))
    assert "mesh" in rc["model"]["why"] and rc["model"]["mesh_nm"] < 1.5
    assert rc["metrics"]["peak_force_nN"] == pytest.approx(rf["metrics"]["peak_force_nN"], rel=0.02)


@pytest.mark.lammps
def test_a_run_that_fails_before_its_first_step_keeps_the_previous_result(tmp_path):
    """A tiny LAMMPS run, then the same --out with max_iterations = 1 (fails at step 0, exit 1).  Expected:
    the earlier result.json, curve.csv, curve.png, progress.jsonl unchanged (a new run replaces the old one only
    once it has its first step).  Fails today: the recorder empties the folder before the engine starts."""
    good = _scene(tmp_path, "good", LSLIDE)
    out = tmp_path / "out"
    assert _run(["run", str(good), "--engine", "lammps", "--out", str(out), "--no-progress"]).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    bad = _scene(tmp_path, "bad", LSLIDE.replace("start_steps = 0", "start_steps = 0\nmax_iterations = 1"))
    p = _run(["run", str(bad), "--engine", "lammps", "--out", str(out), "--no-progress"])
    assert p.returncode == 1
    _one_line(p.stderr)
    assert {q.name: q.read_bytes() for q in out.iterdir() if q.is_file()} == before


def _limit_memory():  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


@pytest.mark.slow
def test_an_absurd_length_is_refused_quickly_with_an_estimate(tmp_path):
    """length_nm = 1e9 (a metre): the mesh alone would need ~1e9 nodes.  Expected: refused before any work,
    exit 2, one line naming length_nm (and the estimate), well within the timeout, in 3 GiB of address space.
    Fails today: it starts allocating (8 GB in 88 s when unbounded; here a MemoryError traceback, exit 1)."""
    scene = _scene(tmp_path, "huge", """
        name = "huge"
        [ribbon]
        length_nm = 1e9
        width_nm = 1.0
        orientation = "zigzag"
        [loading]
        mode = "slide"
        end_displacement_nm = 0.01
        step_nm = 0.0025
        """)
    p = _run(["run", str(scene), "--out", str(tmp_path / "o"), "--no-progress"], timeout=60,
             preexec_fn=_limit_memory)
    assert p.returncode == 2
    assert "length_nm" in _one_line(p.stderr)


# ------------------------------------------------------------------ scene files that break the property today

_TINY = {"name": "x", "ribbon": {"length_nm": 2.0, "width_nm": 1.0, "orientation": "zigzag"},
         "loading": {"mode": "slide", "end_displacement_nm": 0.01, "step_nm": 0.0025}}

#: found by hypothesis (the generator of tests/test_scene_properties.py with any_fidelity / wild_costs) or by hand;
#: (table, key, value) set on the tiny slide, then what happens today
KNOWN_BAD = [
    # refused (exit 2, one line) but only inside the engine's run, after the recorder emptied --out: the earlier
    # result.json, curve.csv, curve.png, progress and fields are gone (only the new checkpoint is left)
    ("fidelity chain + peel", [("loading", "mode", "peel"), ("continuum", "fidelity", "chain")]),
    ("fidelity rod-inplane + slide-lifted", [("loading", "mode", "slide-lifted"), ("loading", "lift_nm", 0.2),
                                             ("continuum", "fidelity", "rod-inplane")]),
    ("fidelity plate + peel-fixed", [("loading", "mode", "peel-fixed"), ("continuum", "fidelity", "plate")]),
    ("grip_nm >= length_nm", [("continuum", "grip_nm", 5.0)]),
    ("plate over 8 GiB (width 1e6)", [("ribbon", "width_nm", 1e6)]),
    # ... and with a message that names nothing: 'gnrvdw: error: Maximum allowed size exceeded'
    ("length_nm = 1e20", [("ribbon", "length_nm", 1e20)]),
    # MemoryError escapes main: a traceback and exit 1 (here under a 3 GiB cap; without one it allocates for minutes)
    ("length_nm = 1e7", [("ribbon", "length_nm", 1e7)]),
    ("mesh_nm = 1e-9", [("continuum", "mesh_nm", 1e-9)]),
    # accepted (no plausibility range on parameter files yet), then the run fails: exit 1
    # 'no stable equilibrium found at load 0.0039648 nm after 4000 iterations'
    ("youngs_2d_N_per_m = 1e12 in a file, peel-fixed",
     [("loading", "mode", "peel-fixed"), ("loading", "end_displacement_nm", 0.0634), ("loading", "step_nm", 0.0317),
      ("continuum", "fidelity", "rod-planar"), ("material", "file", IMPLAUSIBLE_PARAM_FILES[0][1])]),
]


@pytest.mark.parametrize("what,sets", KNOWN_BAD, ids=[k[0] for k in KNOWN_BAD])
def test_known_bad_scene_runs_or_is_refused_keeping_the_earlier_result(what, sets, previous_result, tmp_path):
    """Each runs (exit 0) or is refused before anything is touched (exit 2, one line, earlier result kept)."""
    muts = [("param_file", t, v) if k == "file" else ("set", t, k, v) for t, k, v in sets]
    check_one(json.loads(json.dumps(_TINY)), muts, previous_result, tmp_path, in_hypothesis=False)


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(scene=tiny_scene(any_fidelity=True), muts=st.lists(mutation(wild_costs=True), max_size=3))
@pytest.mark.slow
def test_every_scene_even_an_expensive_one_runs_or_is_refused(scene, muts, previous_result, tmp_path):
    """The property of tests/test_scene_properties.py over every fidelity-mode pair and over valid but huge
    values of the keys that set a run's cost: needs the memory and time estimate and the checks of the
    engines' own limits before the output folder is touched."""
    check_one(scene, muts, previous_result, tmp_path)
