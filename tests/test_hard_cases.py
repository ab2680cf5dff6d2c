"""The hard-case matrix: the cases where a quasi-static ribbon model (or the machinery around it) is most likely
to be silently wrong, each with the physics it must reproduce.

Every test prints one line ``[hard] case: expected ...; measured ...`` (run with ``-s``) so that the measured
numbers can go into a table.  Continuum cases go through the library (``continuum.ribbon``), the failure and
kill/resume cases through ``gnrvdw run`` in a subprocess, as a user would meet them.  LAMMPS cases are tiny
(L ~ 2 nm, a handful of load steps).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as pot
from gnrvdw.continuum.case import Case
from gnrvdw.continuum.plan import build
from gnrvdw.continuum.solver import SolverOptions, minimize, solve_path
from gnrvdw.validation.runner import RUNNING

from cli_helpers import TINY_LAMMPS_SLIDE, gnrvdw_cmd as _gnrvdw, lammps_run_killed_after, one_line as _one_line, repo_env as _env
from cli_helpers import write_scene as _scene

ROOT = Path(__file__).resolve().parents[1]
A = 0.142                    # bond length a (nm)
FX = cf.F_x_max_eV_per_nm(1.0)         # Eq (22), b = 1 nm (eV/nm)
FY = cf.F_y_max_eV_per_nm(1.0)         # Eq (32)
G0B = cf.F_z_steady_eV_per_nm(1.0)     # Gamma0 b, Eq (15)


def report(case: str, expected: str, measured: str) -> None:
    print(f"\n[hard] {case}: expected {expected}; measured {measured}")


def run(case: Case, step: float):
    model, path, info = build(case)
    states = solve_path(model, path, SolverOptions(step_nm=step))
    d = np.array([path.controlled(s.t) for s in states])
    R = np.array([s.reaction for s in states])
    U = np.array([model.full(s.q, path.end(s.t))[-1] for s in states])   # the pulled end (axial, lateral, normal)
    return model, path, states, d, R, U


def work_and_balance(states, d, F):
    """(work of the grip, stored energy, released energy): trapezoid work of the controlled force."""
    E = np.array([s.energy for s in states])
    W = float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(d)))
    released = float(sum(s.released_eV for s in states[1:] if s.slip))
    return W, float(E[-1] - E[0]), released


# ------------------------------------------------------------------ snap instability, 10 < L < 50 nm

@pytest.mark.parametrize("L", [12.0, 30.0])
def test_snap_instability_between_10_and_50_nm(L):
    """A constrained zigzag ribbon longer than ~lambda_x (4.85 nm) is softer than the interface's negative
    stiffness past the peak, so it cannot follow the load: stick-slip (Sec. 5.2.1).  Expected: exactly one
    slip in the first lattice period, where the grip force drops (here past zero: the ribbon snaps forward
    by a whole period); a peak between the rigid-flake bound tau b L and Eq (22)'s F_x^max (reached for
    L >~ 20 nm, Fig. 5b); and energy balance: work of the grip = stored energy + energy released at the slip."""
    model, path, states, d, R, U = run(Case(L, 1.0, 0.0, "slide", 0.3, lateral="fixed", normal="fixed"), 0.0025)
    F = R[:, 0]
    slips = [k for k, s in enumerate(states) if s.slip]
    assert len(slips) == 1
    k = slips[0]
    # the force drops at the slip, through zero: the ribbon snaps a whole period ahead of the grip.  The last
    # equilibrium before it is past the peak (the softening branch is followed down to its fold)
    assert F[k] < min(F[k - 1], 0.0)
    assert F[:k].max() == pytest.approx(F.max())               # ... from the peak of the stick phase
    assert F.max() <= min(FX, cf.rigid_flake_peak_eV_per_nm(1.0, L)) * 1.001
    if L >= 20:
        assert F.max() == pytest.approx(FX, rel=0.002)         # Eq (22): long-ribbon value
    else:
        assert F.max() > 0.9 * FX
    assert 0.5 * math.sqrt(3) * A < d[k] < math.sqrt(3) * A     # within the first period sqrt(3) a
    W, stored, released = work_and_balance(states, d, F)
    assert released > 0.5 * W                                  # most of the work is released at the snap
    assert W == pytest.approx(stored + released, rel=1e-3)
    report(f"snap L={L:g} nm (constrained zigzag slide)", "1 slip, force drop, W = dE + released",
           f"slip at {d[k]:.4f} nm, F {F[k - 1] / FX:.3f} -> {F[k] / FX:.3f} Fx_max, peak {F.max() / FX:.4f} Fx_max, "
           f"W {W:.4f} eV = dE {stored:.4f} + released {released:.4f} (mismatch {(W - stored - released) / W:.1e})")


# ------------------------------------------------------------------ the armchair bifurcation, both sides

@pytest.mark.slow
def test_armchair_bifurcation_taken_to_both_sides():
    """The unconstrained armchair slide meets a symmetric saddle: the straight path loses stability and the
    ribbon jumps sideways (Sec. 5.2.2, Figs 9-10).  A tiny lateral imperfection decides the side: a ribbon
    at 90 +- 0.01 deg feels a lateral traction of the sign of the misalignment.  The lattice is symmetric under
    x -> -x, which maps the ribbon at 90 + e onto the one at 90 - e with the lateral axis reversed.  Expected:
    mirror-image curves -- the same axial force (to round-off), opposite lateral deflection of the end, equal
    in size; the peak that of the perfect ribbon (0.455 Fy_max with the clamped grip, Fig. 10a's 0.458)."""
    eps = 0.01
    *_, dp, Rp, Up = run(Case(30.0, 1.0, 90.0 + eps, "slide", 0.1), 0.0025)
    *_, dm, Rm, Um = run(Case(30.0, 1.0, 90.0 - eps, "slide", 0.1), 0.0025)
    *_, d0, R0, U0 = run(Case(30.0, 1.0, 90.0, "slide", 0.1), 0.0025)
    assert np.array_equal(dp, dm)
    assert np.abs(Rp[:, 0] - Rm[:, 0]).max() < 1e-8 * FY                # same axial force
    assert np.abs(Up[:, 1] + Um[:, 1]).max() < 1e-9                      # opposite lateral deflection
    assert np.abs(Up[:, 2] - Um[:, 2]).max() < 1e-9                      # same normal one
    jump = 0.5 * math.sqrt(3) * A                                        # Eq (37): lateral steps of sqrt(3) a / 2
    assert Up[:, 1].max() > 0.5 * jump and Um[:, 1].min() < -0.5 * jump  # both sides actually jumped
    assert Up[:, 1].min() > -1e-9 and Um[:, 1].max() < 1e-9
    assert Rp[:, 0].max() == pytest.approx(R0[:, 0].max(), rel=1e-3)
    assert R0[:, 0].max() / FY == pytest.approx(0.458, rel=0.02)
    report("armchair bifurcation, 90 +- 0.01 deg, L = 30", "mirror images: same F_axial, opposite lateral jump",
           f"max |dF_axial| {np.abs(Rp[:, 0] - Rm[:, 0]).max() / FY:.1e} Fy_max, lateral end "
           f"{Up[:, 1].max():+.4f} / {Um[:, 1].min():+.4f} nm (sum {np.abs(Up[:, 1] + Um[:, 1]).max():.1e}), "
           f"peak {Rp[:, 0].max() / FY:.4f} Fy_max")


# ------------------------------------------------------------------ peel of L < 1 nm

def _rigid_bar_peel_peak(L: float, b: float = 1.0) -> float:
    """The L << lambda_z limit of the peel: a rigid (unbendable) straight ribbon on Eq (2)'s normal foundation,
    its end lifted by delta, free to tilt (small rotations): E(delta) = min_phi b int_0^L U0(delta - phi (L - s)) ds.
    Its linear stiffness is k_z b L / 4, the L -> 0 limit of Eq (14).  Returns max dE/ddelta (eV/nm)."""
    from scipy.optimize import minimize_scalar  # noqa: PLC0415
    s = np.linspace(0.0, L, 2001)

    def energy(delta):
        f = lambda phi: b * np.trapezoid(pot.U0(delta - phi * (L - s)), s)  # noqa: E731
        return minimize_scalar(f, bounds=(-1.0, 2.0 * delta / L + 1.0), method="bounded",
                               options={"xatol": 1e-12}).fun
    ds = np.linspace(0.0, 0.2, 401)
    E = np.array([energy(x) for x in ds])
    return float(np.gradient(E, ds).max())


@pytest.mark.slow
def test_peel_of_a_half_nanometre_ribbon():
    """L = 0.5 nm < lambda_z-scale lengths (~1 nm): the ribbon cannot bend over its length, so it peels as a
    tilting rigid flake.  Expected: it runs (stable, no slip); its linear stiffness is Eq (14)'s K_z(L) (0.1 %);
    its peak approaches the rigid-bar limit (tolerance 2 %, the residual bending compliance), well below the
    long ribbon's ~2 Gamma0 b (Fig. 3b)."""
    L = 0.5
    model, path, states, d, R, U = run(Case(L, 1.0, 0.0, "peel", 0.3), 0.0025)
    F = R[:, 2]
    assert all(s.stable for s in states) and not any(s.slip for s in states)
    r = minimize(model, np.zeros(model.n_dofs), np.array([0.0, 0.0, 1e-6]), SolverOptions())
    K = r.reaction[2] / 1e-6
    assert K == pytest.approx(cf.K_z_eV_per_nm2(1.0, L), rel=1e-3)
    bar = _rigid_bar_peel_peak(L)
    assert F.max() == pytest.approx(bar, rel=0.02)
    assert F.max() < 0.6 * 2 * G0B
    report("peel L = 0.5 nm", "K = Eq 14 K_z(L) (0.1 %), peak -> rigid-bar limit (2 %)",
           f"K {K:.3f} vs {cf.K_z_eV_per_nm2(1.0, L):.3f} eV/nm^2, peak {F.max():.4f} vs rigid bar {bar:.4f} eV/nm "
           f"({F.max() / bar - 1:+.2%}), peak / 2 Gamma0 b = {F.max() / (2 * G0B):.3f}")


# ------------------------------------------------------------------ complete peel-off

@pytest.mark.slow
def test_complete_peel_off_costs_the_full_adhesion():
    """Peel a 3 nm ribbon to delta = L + 1 nm: it leaves the substrate and hangs from the grip.  Expected: the
    energy stored is the full adhesion Gamma0 b L less the van der Waals attraction the hanging ribbon still
    feels, b int_{delta-L}^{delta} (U0(z) - U0(0)) dz (Eq 2, 0.1 % of Gamma0 b L here); the force tends to zero
    (that tail attraction, < 1 % of Gamma0 b); the work of the grip = stored energy (+ any release)."""
    L, end = 3.0, 4.0
    model, path, states, d, R, U = run(Case(L, 1.0, 0.0, "peel", end), 0.01)
    F = R[:, 2]
    assert all(s.stable for s in states)
    Q = model.full(states[-1].q, path.end(states[-1].t))
    assert Q[:, 2].min() > 0.9 * (end - L)                                # nothing left on the substrate
    z = np.linspace(end - L, end, 4001)
    # energy of the ribbon hanging vertically from the grip, tail at delta - L, relative to the adhered state
    # (b = 1): Gamma0 b L less the attraction it still feels
    hanging = float(np.trapezoid(pot.U0(z) - pot.U0(0.0), z))
    E_end = states[-1].energy - states[0].energy
    assert E_end == pytest.approx(hanging, rel=1e-4)
    assert E_end == pytest.approx(G0B * L, rel=2e-3)
    assert 0 < F[-1] < 0.01 * G0B
    assert F[-1] == pytest.approx(pot.U0(end) - pot.U0(end - L), rel=0.02)  # d/ddelta of the hanging term
    W, stored, released = work_and_balance(states, d, F)
    assert W == pytest.approx(stored + released, rel=1e-3)
    report("complete peel-off L = 3 nm to 4 nm", "E = Gamma0 b L (less the hanging tail), F -> 0",
           f"E {E_end:.5f} eV vs Gamma0 b L {G0B * L:.5f} ({E_end / (G0B * L) - 1:+.2e}; with the tail term "
           f"{E_end / hanging - 1:+.1e}), F_end {F[-1] / G0B:.2e} Gamma0 b, W - dE - rel "
           f"{(W - stored - released) / W:.1e}")


# ------------------------------------------------------------------ L <= 5 nm rigid-flake slides

FLAKES = [  # angle, lateral, normal, rigid_flake_peak mode, end (covers the first peak)
    (0.0, "fixed", "fixed", "constrained-zigzag", 0.2),
    (90.0, "fixed", "fixed", "constrained-armchair", 0.25),
    (0.0, "free", "fixed", "unconstrained-zigzag", 0.12),
    (90.0, "free", "fixed", "unconstrained-armchair", 0.2),
]


@pytest.mark.parametrize("L", [1.0, 2.0, 5.0])
@pytest.mark.parametrize("angle,lateral,normal,mode,end", FLAKES, ids=[f[3] for f in FLAKES])
def test_short_ribbons_slide_as_rigid_flakes(L, angle, lateral, normal, mode, end):
    """A ribbon much shorter than lambda_x (4.85 nm) barely stretches: it slides as a rigid flake, whose peak is
    tau b L with tau the flake's shear strength on its path (Sec. 5.2): tau_xm (Eq 16) and tau_ym (Eq 31)
    constrained, tau_xm / 2 (Eq 35) and G1 U1e (Eq 38) with the lateral motion free (normal fixed: the flat
    flake the closed forms describe).  Expected: within 2 % for L <= 2 nm and for the zigzag flakes at L = 5;
    at L = 5 nm the armchair ribbon already relaxes (its soliton is shorter), so there the bound is only an
    upper bound (measured 4 % and 10 % below it)."""
    model, path, states, d, R, U = run(Case(L, 1.0, angle, "slide", end, lateral=lateral, normal=normal), 0.0025)
    bound = cf.rigid_flake_peak_eV_per_nm(1.0, L, mode)
    ratio = R[:, 0].max() / bound
    if L <= 2.0 or angle == 0.0:
        assert ratio == pytest.approx(1.0, abs=0.02)
    else:
        assert 0.85 < ratio <= 1.0
    report(f"rigid flake L = {L:g} nm, {mode}", "peak = tau b L within 2 %" if (L <= 2 or angle == 0)
           else "peak <= tau b L", f"peak / tau b L = {ratio:.4f}")


# ------------------------------------------------------------------ the lattice's symmetry: theta vs 60 - theta

@pytest.mark.parametrize("a1,a2,lateral,normal", [(0.0, 60.0, "free", "free"), (20.0, 40.0, "free", "free"),
                                                  (10.0, 50.0, "fixed", "fixed")])
def test_theta_and_60_minus_theta_give_the_same_axial_curve(a1, a2, lateral, normal):
    """The substrate is mirror-symmetric about every armchair direction; the one at 30 deg maps a ribbon at
    theta onto one at 60 - theta with the lateral axis reversed (and 0 onto 60: two zigzag directions).
    Expected: identical axial force curves (to round-off), lateral end displacements of opposite sign, equal
    normal ones."""
    *_, d1, R1, U1 = run(Case(20.0, 1.0, a1, "slide", 0.3, lateral=lateral, normal=normal), 0.0025)
    *_, d2, R2, U2 = run(Case(20.0, 1.0, a2, "slide", 0.3, lateral=lateral, normal=normal), 0.0025)
    assert np.array_equal(d1, d2)
    dF = np.abs(R1[:, 0] - R2[:, 0]).max()
    assert dF < 1e-9 * FX
    assert np.abs(U1[:, 1] + U2[:, 1]).max() < 1e-9
    assert np.abs(U1[:, 2] - U2[:, 2]).max() < 1e-9
    report(f"theta {a1:g} vs {a2:g} deg ({lateral}/{normal})", "same axial curve, mirrored lateral",
           f"max |dF| {dF / FX:.1e} Fx_max, peak {R1[:, 0].max() / FX:.4f} Fx_max, "
           f"max lateral end {np.abs(U1[:, 1]).max():.4f} nm, max |v1 + v2| {np.abs(U1[:, 1] + U2[:, 1]).max():.1e}")


# ------------------------------------------------------------------ L = 1000 nm

@pytest.mark.slow
def test_a_1000_nm_ribbon_slides_at_the_long_ribbon_force():
    """L = 1000 nm >> lambda_x: the constrained zigzag slide is the infinitely long ribbon of Eqs (21)-(22).
    Expected: the curve follows Eq (21) up to the peak (0.1 % of F_x^max) and peaks at F_x^max (0.1 %) at
    delta = sqrt(3) a / 2.  Its time is printed, not asserted (benchmarks measure speed)."""
    t0 = time.perf_counter()
    model, path, states, d, R, U = run(Case(1000.0, 1.0, 0.0, "slide", 0.25, lateral="fixed", normal="fixed"),
                                       0.0025)
    wall = time.perf_counter() - t0
    F = R[:, 0]
    i = int(np.argmax(F))
    assert F[i] == pytest.approx(FX, rel=1e-3)
    assert d[i] == pytest.approx(0.5 * math.sqrt(3) * A, abs=0.005)
    pre = d < 0.11
    dev = np.abs(F[pre] - cf.F_x_eV_per_nm(d[pre], 1.0)).max() / FX
    assert dev < 1e-3
    report("slide L = 1000 nm (constrained zigzag)", "peak = Eq 22 F_x^max, curve = Eq 21",
           f"peak {F[i] / FX:.5f} Fx_max at {d[i]:.4f} nm, max |F - Eq21| {dev:.1e} Fx_max, {model.n_dofs} dofs, "
           f"{len(states)} steps in {wall:.2f} s")


# ------------------------------------------------------------------ through `gnrvdw run`: failures, kill -9

def _progress_lines(out: Path) -> int:
    try:
        return (out / "progress.jsonl").read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _assert_nothing_half_written(out: Path) -> None:
    """Every file the run left is whole: each progress line is JSON, each .npz loads, result.json parses."""
    for line in (out / "progress.jsonl").read_text().splitlines():
        json.loads(line)
    for p in out.rglob("*.npz"):
        with np.load(p) as z:
            for k in z.files:
                z[k]
    if (out / "result.json").exists():
        json.loads((out / "result.json").read_text())


def _kill_and_resume(tmp_path: Path, scene: Path, engine: str, kill_after: int, timeout: float = 300.0):
    """(uninterrupted curve, resumed curve, steps done when killed): run, SIGKILL once `kill_after` steps are in
    progress.jsonl, check what the kill left, --resume, and return both results' curves."""
    full, cut = tmp_path / "full", tmp_path / "cut"
    cmd = _gnrvdw() + ["run", str(scene), "--engine", engine, "--no-progress", "--out"]
    p = subprocess.run(cmd + [str(full)], capture_output=True, text=True, timeout=timeout, env=_env())
    assert p.returncode == 0, p.stderr
    n_full = _progress_lines(full)
    proc = subprocess.Popen(cmd + [str(cut)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())
    running = cut / RUNNING          # a run writes beside the previous one until it has finished
    t0 = time.time()
    while _progress_lines(running) < kill_after and proc.poll() is None and time.time() - t0 < timeout:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    done = _progress_lines(running)
    assert kill_after <= done < n_full and not (cut / "result.json").exists()
    _assert_nothing_half_written(running)
    p = subprocess.run(cmd + [str(cut), "--resume"], capture_output=True, text=True, timeout=timeout, env=_env())
    assert p.returncode == 0, p.stderr
    _assert_nothing_half_written(cut)
    assert not running.exists(), "the resumed run did not replace its staging folder"
    assert not list(cut.rglob("*.tmp")), "a temporary file outlived the resumed run"
    a = json.loads((full / "result.json").read_text())
    b = json.loads((cut / "result.json").read_text())
    return a, b, done, n_full


ROD = """
name = "kill_rod"
[ribbon]
length_nm = 40.0
width_nm = 1.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.5
step_nm = 0.0025
[constraints]
lateral = "fixed"
normal = "fixed"
[continuum]
checkpoint_every = 7
[output]
fields_every = 1
"""

PLATE = """
name = "kill_plate"
[ribbon]
length_nm = 8.0
width_nm = 2.0
orientation = "zigzag"
[loading]
mode = "slide"
end_displacement_nm = 0.3
step_nm = 0.005
[constraints]
lateral = "fixed"
normal = "fixed"
[continuum]
fidelity = "plate"
checkpoint_every = 4
[output]
fields_every = 1
"""


@pytest.mark.parametrize("name,text,kill_after", [("rod", ROD, 60), ("plate", PLATE, 20)])
@pytest.mark.slow
def test_kill_9_and_resume_continuum(tmp_path, name, text, kill_after):
    """SIGKILL a continuum run part-way, then --resume.  Expected: the kill leaves only whole files; the
    resumed run's curve equals the uninterrupted one to round-off (the checkpoint holds the full path state:
    q, the previous q and step of the predictor, the next trial step), including the slips."""
    scene = _scene(tmp_path, name, text)
    a, b, done, n = _kill_and_resume(tmp_path, scene, "continuum", kill_after)
    ca, cb = a["curve"], b["curve"]
    assert cb["end_displacement_nm"] == pytest.approx(ca["end_displacement_nm"], abs=1e-12)
    for comp in ("axial", "lateral", "normal"):
        assert np.allclose(ca["force_nN"][comp], cb["force_nN"][comp], rtol=1e-9, atol=1e-12)
    assert np.allclose(ca["energy_eV"], cb["energy_eV"], rtol=1e-9, atol=1e-12)
    assert ca["slip"] == cb["slip"] and any(ca["slip"])
    dF = np.abs(np.subtract(ca["force_nN"]["axial"], cb["force_nN"]["axial"])).max()
    report(f"kill -9 + resume, continuum {name}", "resumed curve = uninterrupted (round-off)",
           f"killed at {done}/{n} steps, max |dF| {dF:.1e} nN, {sum(ca['slip'])} slips identical")


# ------------------------------------------------------------------ LAMMPS (tiny)

LSLIDE = TINY_LAMMPS_SLIDE


@pytest.mark.lammps
def test_lammps_lost_atoms_is_a_clean_run_failure(tmp_path):
    """A grip jump of 1 nm in one load step (max_step_nm raised to allow it) after two small start steps tears
    the ribbon and flings atoms out of the fixed box: LAMMPS stops with 'Lost atoms'.  Expected: exit 1, one
    line 'gnrvdw: run failed: ...' naming it, the finished steps (0..2) kept in DIR/.running/progress.jsonl with
    their checkpoint (--resume continues there), no result.json.  LAMMPS CG's line search is what flings them out
    (the Newton minimiser's capped moves stop it earlier, at 'too many neighbors', as cleanly)."""
    text = (LSLIDE.replace("end_displacement_nm = 0.1", "end_displacement_nm = 1.0")
            .replace("step_nm = 0.02", "step_nm = 1.0")
            .replace("start_steps = 0", 'start_steps = 2\nmax_step_nm = 2.0\nmin_style = "cg"')
            .replace("restart_every = 2", "restart_every = 1"))
    scene = _scene(tmp_path, "lost", text)
    out = tmp_path / "out"
    p = subprocess.run(_gnrvdw() + ["run", str(scene), "--engine", "lammps", "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode == 1
    line = _one_line(p.stderr)
    assert line.startswith("gnrvdw: run failed:") and "Lost atoms" in line
    steps = [json.loads(s) for s in (out / RUNNING / "progress.jsonl").read_text().splitlines()]
    assert [s["step"] for s in steps] == [0, 1, 2]
    assert [s["end_displacement_nm"] for s in steps] == pytest.approx([0.0, 0.0025, 0.005])
    assert (out / RUNNING / "checkpoint.npz").exists() and not (out / "result.json").exists()
    assert "steps 0..2 are kept" in line and "--resume" in line
    report("LAMMPS lost atoms (1 nm grip jump)", "exit 1, one line, finished steps kept",
           f"exit {p.returncode}, {len(steps)} steps kept, '{line[:90]}...'")


@pytest.mark.lammps
def test_lammps_minimiser_that_cannot_converge_fails_cleanly(tmp_path):
    """max_iterations = 1: no load step can reach ftol.  The engine accepts a step only when the largest
    force on a free ribbon atom is <= ftol (atomistic.quasistatic.options.Minimiser); otherwise it stops with
    LammpsRunError -- it never records an unconverged state as an equilibrium.  Expected: exit 1, one line
    naming the non-convergence and the key to change, no step recorded, no result.json."""
    scene = _scene(tmp_path, "it1", LSLIDE.replace("start_steps = 0", "start_steps = 0\nmax_iterations = 1"))
    out = tmp_path / "out"
    p = subprocess.run(_gnrvdw() + ["run", str(scene), "--engine", "lammps", "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode == 1
    line = _one_line(p.stderr)
    assert line.startswith("gnrvdw: run failed:") and "did not converge" in line and "max_iterations" in line
    assert _progress_lines(out) == 0 and not (out / "result.json").exists()
    report("LAMMPS max_iterations = 1", "clean failure (exit 1), nothing recorded as stable",
           f"exit {p.returncode}, '{line[:100]}...'")


@pytest.mark.lammps
@pytest.mark.slow
def test_kill_9_and_resume_lammps(tmp_path):
    """SIGKILL a LAMMPS run after 3 recorded steps (checkpoint every 2), then --resume.  Expected: whole files
    only; the resumed curve equals the uninterrupted one within the minimiser's tolerance (the grip force is
    uncertain by the net residual force left on the free atoms, recorded per run; the restart is exact, so the
    observed difference is far smaller)."""
    scene = _scene(tmp_path, "slide", LSLIDE)
    a, b, done, n = _kill_and_resume(tmp_path, scene, "lammps", 3)
    ca, cb = a["curve"], b["curve"]
    assert cb["end_displacement_nm"] == pytest.approx(ca["end_displacement_nm"], abs=1e-12)
    tol = max(1e-4, a["model"]["minimiser"]["max_net_residual_force_nN"]
              + b["model"]["minimiser"]["max_net_residual_force_nN"])
    dF = max(np.abs(np.subtract(ca["force_nN"][c], cb["force_nN"][c])).max() for c in ("axial", "lateral", "normal"))
    assert dF <= tol
    assert np.allclose(ca["energy_eV"], cb["energy_eV"], atol=1e-4)
    report("kill -9 + resume, lammps", "resumed curve = uninterrupted within the minimiser tolerance",
           f"killed at {done}/{n} steps, max |dF| {dF:.1e} nN (tolerance {tol:.1e} nN)")


# ------------------------------------------------------------------ a load step as coarse as the engine allows

@pytest.mark.parametrize("case,comp", [(Case(7.0, 1.0, 0.0, "peel", 1.0), 2),
                                       (Case(20.0, 1.0, 0.0, "slide", 0.3, lateral="fixed", normal="fixed"), 0)],
                         ids=["peel", "constrained-slide"])
@pytest.mark.slow
def test_the_coarsest_allowed_step_keeps_the_peak(case, comp):
    """The continuum engine accepts steps up to z0 / 10 (peels) and a / 8 (slides)
    (validation.engines.continuum_engine.max_step_nm).  At that limit the solver still finds the peak: it starts
    a path with step / 16 and halves any step that needs many iterations or releases energy, so a smooth peak
    and a single snap are resolved.  Expected: peak within 0.1 % of a run at step 0.0025 nm, the same slips.
    (The unconstrained armchair slide is not: tests/test_hard_cases_pending.py.)"""
    limit = 0.334 / 10 if case.mode == "peel" else A / 8
    *_, sf, df, Rf, _ = run(case, 0.0025)
    *_, sc, dc, Rc, _ = run(case, limit)
    assert Rc[:, comp].max() == pytest.approx(Rf[:, comp].max(), rel=1e-3)
    assert sum(s.slip for s in sc) == sum(s.slip for s in sf)
    report(f"step at the limit ({limit:.4g} nm), {case.mode}", "peak as with 0.0025 nm steps (0.1 %)",
           f"peak {Rc[:, comp].max() / Rf[:, comp].max() - 1:+.1e} relative, {len(sc)} vs {len(sf)} steps, "
           f"{sum(s.slip for s in sc)} slip(s) in both")


@pytest.mark.lammps
@pytest.mark.slow
def test_lammps_zigzag_at_0_and_60_degrees_slides_alike(tmp_path):
    """The MD side of the lattice symmetry: the ribbons at 0 and 60 deg are cut around a hexagon centre, about
    which a 60 deg turn maps the lattice onto itself, so they are the same atoms up to a lattice vector
    (docs/scene.md, "The built ribbon") over the same substrate registry.  Expected: the same built ribbon, the
    same axial curve within the minimiser's tolerance (net residual force of both runs), the same energy
    (1e-3 eV), and lateral reactions of opposite sign (the lateral axis is mirrored).  The lateral reactions
    only agree in size to ~15 %: the grip-force rule converges the controlled direction only."""
    results = []
    for angle in (0.0, 60.0):
        text = (LSLIDE.replace('orientation = "armchair"', f'orientation = "chiral"\nchiral_angle_deg = {angle}')
                .replace("length_nm = 2.2", "length_nm = 2.0").replace("end_displacement_nm = 0.1",
                                                                       "end_displacement_nm = 0.06"))
        scene = _scene(tmp_path, f"z{angle:g}", text)
        out = tmp_path / f"o{angle:g}"
        p = subprocess.run(_gnrvdw() + ["run", str(scene), "--engine", "lammps", "--out", str(out), "--no-progress"],
                           capture_output=True, text=True, timeout=300, env=_env())
        assert p.returncode == 0, p.stderr
        results.append(json.loads((out / "result.json").read_text()))
    a, b = results
    assert a["model"]["ribbon"] == b["model"]["ribbon"]
    tol = (a["model"]["minimiser"]["max_net_residual_force_nN"] + b["model"]["minimiser"]["max_net_residual_force_nN"])
    fa, fb = (np.array(r["curve"]["force_nN"]["axial"]) for r in results)
    assert np.abs(fa - fb).max() <= tol
    assert np.allclose(a["curve"]["energy_eV"], b["curve"]["energy_eV"], atol=1e-3)
    la, lb = (np.array(r["curve"]["force_nN"]["lateral"][1:]) for r in results)
    assert np.all(la * lb < 0)
    report("LAMMPS zigzag 0 vs 60 deg, L = 2 nm", "same axial curve (minimiser tolerance), mirrored lateral",
           f"max |dF_axial| {np.abs(fa - fb).max():.1e} nN (tolerance {tol:.1e}), peak {fa.max():.4f} nN, "
           f"lateral {la[-1]:+.3f} / {lb[-1]:+.3f} nN")


@pytest.mark.slow
def test_a_coarse_step_on_the_armchair_bifurcation_is_refined():
    """Unconstrained armchair slide (L = 30 nm): its peak is the bifurcation of the straight path and each lateral
    jump (Sec. 5.2.2) a fold the load grid has to land near.  At step a/8 the library's solve is 2.4 % low with 9
    slips instead of 5; the engine refines the step to a/28 (said in model.why) and gives the fine step's curve:
    peak within 0.5 % of a run at 0.0025 nm and the same number of slips."""
    from gnrvdw.validation.runner import run_in_memory  # noqa: PLC0415
    from gnrvdw.validation.scene import scene_from_mapping  # noqa: PLC0415

    def go(step):
        return run_in_memory(scene_from_mapping({
            "name": "armchair", "ribbon": {"length_nm": 30.0, "width_nm": 1.0, "orientation": "armchair"},
            "loading": {"mode": "slide", "end_displacement_nm": 0.3, "step_nm": step}}))
    fine, coarse = go(0.0025), go(0.142 / 8)
    assert "refined from step_nm = 0.01775" in coarse["model"]["why"]
    assert coarse["metrics"]["peak_force_nN"] == pytest.approx(fine["metrics"]["peak_force_nN"], rel=0.005)
    assert sum(coarse["curve"]["slip"]) == sum(fine["curve"]["slip"])
    print(f"\n[hard] armchair bifurcation: peak {coarse['metrics']['peak_force_nN']:.4f} vs fine "
          f"{fine['metrics']['peak_force_nN']:.4f} nN, slips {sum(coarse['curve']['slip'])}")


@pytest.mark.lammps
def test_kill_9_and_resume_atomistic_dc(tmp_path):
    """The atomistic-dc fidelity (the ribbon in the analytic substrate field) goes through the same runner:
    SIGKILL after 4 recorded steps (checkpoint every 2), --resume.  Expected: it resumes from the checkpoint and
    the curve equals the uninterrupted one (the restart is exact)."""
    scene = _scene(tmp_path, "dc", LSLIDE.replace("start_steps = 0", 'start_steps = 0\nsubstrate = "dc"'))
    full, cut = tmp_path / "full", tmp_path / "cut"
    cmd = _gnrvdw() + ["run", str(scene), "--engine", "lammps", "--no-progress", "--out"]
    assert subprocess.run(cmd + [str(full)], capture_output=True, timeout=300, env=_env()).returncode == 0
    p = lammps_run_killed_after(scene, cut, 3, checkpoint_interval_s=0)
    assert p.returncode == -signal.SIGKILL, p.stderr[-2000:]
    p = subprocess.run(cmd + [str(cut), "--resume"], capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode == 0 and "resuming" in p.stderr, p.stderr
    a = json.loads((full / "result.json").read_text())
    b = json.loads((cut / "result.json").read_text())
    assert b["model"]["resumed_from_steps"] == [3] and "atomistic-dc" in b["model"]["fidelity"]
    assert np.allclose(a["curve"]["force_nN"]["axial"], b["curve"]["force_nN"]["axial"], atol=1e-9)
