"""Property: every scene file either runs or is refused cleanly, and a refusal never costs an earlier result.

Hypothesis writes scene TOML files -- tiny valid scenes, then up to three mutations each: wrong types, unknown
keys and tables, out-of-range, non-finite and extreme numbers, bad enums, missing keys and tables, a table
replaced by a value, broken TOML, and ``[interface]`` / ``[material]`` ``file =`` references to bad parameter
files -- and runs ``validation.cli.main(["run", scene, "--out", d])`` in-process.  Each must

* exit 0 (it ran), or exit 2 with exactly one line on stderr (refused);
* never raise through ``main`` (a traceback), never exit 1 (a run of a scene that was accepted failed);
* on a refusal, leave the result already in ``d`` (a valid tiny run's) byte for byte as it was.

Accepted runs are kept tiny by the generator (short ribbons, end displacements of a few hundredths of a nm).
Values that make an *accepted* scene expensive (a huge length, a mesh or step far below the length, interface
parameters that shrink lambda_x) are not generated here: today nothing bounds them (no memory or time
estimate yet), so such a scene would run for minutes or exhaust memory instead of being refused; the pending
test below generates them too.  Each example runs under a time and an address-space limit so that a
regression shows as a failure, not a hung CI job.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import json
import math
import resource
import shutil
import signal
import string
import uuid
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st

from gnrvdw.validation.cli import main

MODES = ("peel", "peel-fixed", "slide", "slide-lifted")
ORIENTATIONS = ("zigzag", "armchair", "chiral")
FIDELITIES = ("auto", "rod", "rod-planar", "rod-inplane", "chain", "plate")

#: every key the scene format knows, per table (plus "file" for the parameter tables)
KNOWN = {
    "": ("version", "name"),
    "ribbon": ("length_nm", "width_nm", "orientation", "chiral_angle_deg"),
    "loading": ("mode", "end_displacement_nm", "step_nm", "lift_nm"),
    "constraints": ("lateral", "normal"),
    "material": ("youngs_2d_N_per_m", "poisson", "bending_eV", "file"),
    "interface": ("epsilon0_meV", "epsilon1_meV", "beta", "z0_nm", "bond_nm", "curvature0_meV",
                  "anharmonicity0_meV", "epsilon1_s16_meV", "harmonics", "shell_s4_meV", "shell_s10_meV",
                  "shell_s16_meV", "file"),
    "continuum": ("fidelity", "mesh_nm", "grip_rotation", "grip_nm", "checkpoint_every"),
    "atomistic": ("intralayer", "intralayer_file", "interlayer_file", "hydrogen_interlayer", "cutoff_nm", "taper",
                  "edges", "grip_nm", "spacing_nm", "min_style", "min_fallback", "ftol_eV_per_nm",
                  "max_iterations", "max_evaluations", "line_search", "net_ftol_nN", "predictor",
                  "adaptive_steps", "adaptive_max_step_nm", "adaptive_force_tol_nN", "dump_every",
                  "restart_every", "slip_threshold_eV", "substrate_margin_nm", "bin_nm", "max_step_nm",
                  "start_steps", "start_step_nm", "start_ftol_eV_per_nm"),
    "output": ("fields_every",),
}

#: keys whose value sets the cost of an accepted continuum run (nodes x steps); see the module docstring
COST_KEYS = {("ribbon", "length_nm"), ("ribbon", "width_nm"), ("loading", "end_displacement_nm"),
             ("loading", "step_nm"), ("loading", "lift_nm"), ("continuum", "mesh_nm"), ("interface", "bond_nm"),
             ("interface", "epsilon1_meV"), ("interface", "epsilon0_meV"), ("interface", "z0_nm"),
             ("interface", "beta"), ("interface", "harmonics"), ("interface", "epsilon1_s16_meV"),
             ("interface", "curvature0_meV"), ("interface", "anharmonicity0_meV"), ("material", "youngs_2d_N_per_m"),
             ("material", "bending_eV"), ("material", "poisson")}

#: keys whose valid-typed but out-of-range values the engine refuses only inside its run, after the output folder
#: was emptied (continuum grip_nm >= length_nm: continuum.ribbon.Case); the pending test generates them
LATE_CHECKED_KEYS = {("continuum", "grip_nm")}

TIME_LIMIT_S = 20
EXTRA_ADDRESS_SPACE = 3 << 30


# ------------------------------------------------------------------ TOML text

def _string(text: str) -> str:
    """A TOML basic string: JSON's escapes are TOML's, except that JSON writes characters beyond the BMP as
    surrogate pairs (not allowed in TOML) and leaves DEL unescaped (TOML wants it escaped)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(k: str) -> str:
    return k if k and all(c in string.ascii_letters + string.digits + "_-" for c in k) else _string(k)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (datetime.datetime, datetime.date)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(scene: dict) -> str:
    top = [f"{_key(k)} = {_value(v)}" for k, v in scene.items() if not isinstance(v, dict)]
    tables = [f"[{_key(k)}]\n" + "".join(f"{_key(kk)} = {_value(vv)}\n" for kk, vv in v.items())
              for k, v in scene.items() if isinstance(v, dict)]
    return "\n".join(top) + "\n\n" + "\n".join(tables)


# ------------------------------------------------------------------ strategies
# (wild_costs / any_fidelity = True: the pending test in tests/test_hard_cases_pending.py, which also generates
# what fails today)

@st.composite
def tiny_scene(draw, any_fidelity: bool = False) -> dict:
    """A scene whose run takes at most about a second; valid unless any_fidelity pairs a fidelity with a mode it
    cannot run (chain / rod-inplane / plate with a peel: refused by the engine after the recorder has emptied the
    output folder today, see tests/test_hard_cases_pending.py)."""
    mode = draw(st.sampled_from(MODES))
    orientation = draw(st.sampled_from(ORIENTATIONS))
    peel = mode in ("peel", "peel-fixed")
    ribbon = {"length_nm": draw(st.floats(1.0, 8.0)), "width_nm": draw(st.floats(0.3, 2.0)),
              "orientation": orientation}
    if orientation == "chiral":
        ribbon["chiral_angle_deg"] = draw(st.floats(0.0, 180.0))
    end = draw(st.floats(0.01, 0.08)) if peel else draw(st.floats(0.005, 0.04))
    loading = {"mode": mode, "end_displacement_nm": end, "step_nm": end / draw(st.integers(1, 6))}
    if mode == "slide-lifted":
        loading["lift_nm"] = draw(st.floats(0.05, 0.3))
    scene = {"name": draw(st.sampled_from(["", "s", "a scene", "ünï"])), "ribbon": ribbon, "loading": loading}
    if draw(st.booleans()):
        c = {}
        if draw(st.booleans()):
            c["lateral"] = draw(st.sampled_from(["free", "fixed"]))
        if mode == "slide" and draw(st.booleans()):
            c["normal"] = draw(st.sampled_from(["free", "fixed"]))
        scene["constraints"] = c
    if draw(st.booleans()):
        fits = FIDELITIES if (any_fidelity or mode == "slide") else ("auto", "rod", "rod-planar")
        if not any_fidelity and draw(st.integers(0, 4)):
            fits = tuple(f for f in fits if f != "plate")       # the plate is the slowest: one scene in five
        scene["continuum"] = {"fidelity": draw(st.sampled_from(fits)), "checkpoint_every": draw(st.integers(1, 5))}
    if draw(st.booleans()):
        scene["output"] = {"fields_every": draw(st.integers(1, 20))}
    return scene


WILD_NUMBERS = st.one_of(
    st.integers(-10**20, 10**20), st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-30.0, 30.0).map(lambda e: 10.0 ** e), st.floats(-30.0, 30.0).map(lambda e: -(10.0 ** e)),
    st.sampled_from([0, 0.0, -0.0, -1, 1e-300, 5e-324, 1e300, 2**63 - 1, -2**63, 1e-9]))
WILD = st.one_of(
    WILD_NUMBERS, st.booleans(), st.text(max_size=12), st.sampled_from(["auto", "free", "fixed", "zigzag", "peel",
                                                                        "", "nan", "1.0"]),
    st.lists(st.integers(-3, 3) | st.floats(-2, 2), max_size=3), st.dictionaries(st.text(max_size=4),
                                                                                  st.integers(), max_size=2),
    st.datetimes(min_value=datetime.datetime(1900, 1, 1), max_value=datetime.datetime(2100, 1, 1)))

#: parameter files: wrong units (eV in *_meV, Angstrom in *_nm), wrong types and keys, garbage, a missing table
PARAM_FILES = [
    ("interface", '[interface]\nepsilon0_meV = 0.0411\nepsilon1_meV = 0.000133\n'),     # eV written as meV
    ("interface", '[interface]\nz0_nm = 3.34\nbond_nm = 1.42\n'),                        # Angstrom written as nm
    ("interface", '[interface]\nepsilon0_meV = "41.1"\n'),
    ("interface", '[interface]\nepsilon0 = 41.1\n'),
    ("interface", '[material]\nyoungs_2d_N_per_m = 345.0\n'),                            # no [interface] table
    ("interface", 'not = [valid toml\n'),
    ("interface", '[interface]\nharmonics = 3\nshell_s4_meV = [1.0]\n'),
    ("interface", ''),
    ("material", '[material]\npoisson = 0.7\n'),
    ("material", '[material]\nbending_eV = -1.5\n'),
    ("material", '\x00\xff'),
]


#: accepted today (no plausibility range yet) and then the run fails: the pending test uses them
IMPLAUSIBLE_PARAM_FILES = [
    ("material", '[material]\nyoungs_2d_N_per_m = 1.0e12\n'),   # peel-fixed: 'no stable equilibrium found', exit 1
]


@st.composite
def mutation(draw, wild_costs: bool):
    kind = draw(st.sampled_from(["set", "set", "set", "delete", "drop_table", "table_to_value", "unknown_key",
                                 "unknown_table", "param_file", "missing_param_file", "broken"]))
    if wild_costs and draw(st.booleans()):
        table, key = draw(st.sampled_from(sorted(COST_KEYS)))
    else:
        table = draw(st.sampled_from(list(KNOWN)))
        key = draw(st.sampled_from(KNOWN[table]))
    if kind == "set":
        value = draw(WILD)
        if (table, key) in COST_KEYS | LATE_CHECKED_KEYS and not wild_costs:
            # a cost key gets a wrong type or a value the format refuses (<= 0, non-finite), never a valid huge one
            value = draw(st.one_of(st.sampled_from([0, 0.0, -1.0, -1e300, math.inf, -math.inf, math.nan, True]),
                                   st.text(max_size=6), st.lists(st.integers(), max_size=2),
                                   st.floats(max_value=0.0, allow_nan=False)))
        return (kind, table, key, value)
    if kind == "param_file":
        return (kind, *draw(st.sampled_from(PARAM_FILES + (IMPLAUSIBLE_PARAM_FILES if wild_costs else []))))
    if kind == "broken":
        return (kind, draw(st.sampled_from(["[ribbon\n", "length_nm = = 1\n", "= 3\n", "[ribbon]\n[ribbon]\n",
                                            "\x00", "a = 1\na = 2\n", "[[loading]]\n"])), None)
    return (kind, table, key, draw(st.text(min_size=1, max_size=8)))


def apply(scene: dict, mut, scene_dir: Path) -> tuple[dict, str | None]:
    """The mutated scene dict, or (scene, raw text) for broken TOML."""
    kind, a, b, *rest = mut
    scene = _copy(scene)
    if kind == "set":
        value = rest[0]
        if a == "":
            scene[b] = value
        else:
            t = scene.setdefault(a, {})
            if isinstance(t, dict):
                t[b] = value
    elif kind == "delete":
        t = scene.get(a) if a else scene
        if isinstance(t, dict):
            t.pop(b, None)
    elif kind == "drop_table" and a:
        scene.pop(a, None)
    elif kind == "table_to_value" and a:
        scene[a] = rest[0]
    elif kind == "unknown_key":
        t = scene.setdefault(a, {}) if a else scene
        if isinstance(t, dict):
            t["x_" + rest[0]] = 1.0
    elif kind == "unknown_table":
        scene["t_" + rest[0]] = {"k": 1}
    elif kind == "param_file":
        name = f"p_{uuid.uuid4().hex[:8]}.toml"
        (scene_dir / name).write_bytes(b.encode("utf-8", "surrogateescape") if isinstance(b, str) else b)
        scene[a] = {"file": name}
    elif kind == "missing_param_file":
        scene[a if a in ("interface", "material") else "interface"] = {"file": "does_not_exist.toml"}
    elif kind == "broken":
        return scene, a
    return scene, None


def _copy(x):
    if isinstance(x, dict):
        return {k: _copy(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_copy(v) for v in x]
    return x


# ------------------------------------------------------------------ the harness

class _TooSlow(BaseException):
    """Raised by the alarm: not an Exception, so main's handlers cannot swallow it."""


@contextlib.contextmanager
def _limits():
    def on_alarm(signum, frame):
        raise _TooSlow()
    old = signal.signal(signal.SIGALRM, on_alarm)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as fh:
        vsize = int(fh.read().split()[0]) * resource.getpagesize()
    cap = vsize + EXTRA_ADDRESS_SPACE
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))
    signal.alarm(TIME_LIMIT_S)
    try:
        yield
    finally:
        signal.alarm(0)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        signal.signal(signal.SIGALRM, old)


def run_cli(scene_path: Path, out: Path) -> tuple[object, str, str]:
    """(exit status or the exception that escaped main, stdout, stderr)."""
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        try:
            with _limits():
                rc = main(["run", str(scene_path), "--out", str(out), "--no-progress"])
        except _TooSlow:
            rc = f"still running after {TIME_LIMIT_S} s"
        except BaseException as exc:  # noqa: BLE001 - anything escaping main is the finding
            rc = f"{type(exc).__name__}: {exc}"
    return rc, std.getvalue(), err.getvalue()


def snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def previous_result(tmp_path_factory) -> Path:
    """A folder holding the result of a valid tiny run, the 'earlier result' every refusal must keep."""
    base = tmp_path_factory.mktemp("previous")
    scene = base / "ok.toml"
    scene.write_text(to_toml({"name": "previous", "ribbon": {"length_nm": 2.0, "width_nm": 1.0,
                                                               "orientation": "zigzag"},
                              "loading": {"mode": "slide", "end_displacement_nm": 0.01, "step_nm": 0.0025},
                              "output": {"fields_every": 1}}))
    out = base / "out"
    rc, _, err = run_cli(scene, out)
    assert rc == 0, err
    assert (out / "result.json").exists() and (out / "curve.png").exists()
    return out


def check_one(scene: dict, muts, previous: Path, work: Path, *, in_hypothesis: bool = True) -> None:
    """Write the mutated scene, run it into a copy of `previous`, assert the property."""
    say = note if in_hypothesis else print
    case = work / uuid.uuid4().hex[:10]
    case.mkdir()
    raw = None
    for m in muts:
        scene, broken = apply(scene, m, case)
        raw = broken if broken is not None else raw
    text = to_toml(scene) + (raw or "")
    path = case / "scene.toml"
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    out = case / "out"
    shutil.copytree(previous, out)
    before = snapshot(out)
    say(f"scene file:\n{text}")
    rc, stdout, stderr = run_cli(path, out)
    say(f"exit {rc!r}; stderr: {stderr!r}")
    if in_hypothesis:
        event(f"exit {rc if isinstance(rc, int) else 'other'}")
    if in_hypothesis and rc == 2:
        event("refused: " + stderr.split(":")[2].strip()[:30] if stderr.count(":") >= 2 else "refused")
    assert "Traceback" not in stderr
    assert rc in (0, 2), f"exit {rc!r}: {stderr.strip()[-500:]}"
    if rc == 2:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("gnrvdw: error: "), stderr
        assert snapshot(out) == before, "a refused run changed the earlier result"
    else:
        assert (out / "result.json").exists()
    shutil.rmtree(case, ignore_errors=True)


# derandomize: the same examples on every run, so that CI cannot turn red on a lucky draw; a new failure class
# shows up when the generator or the code changes, and the pending test explores at random
@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                                  HealthCheck.function_scoped_fixture])
@given(scene=tiny_scene(), muts=st.lists(mutation(wild_costs=False), max_size=3))
@pytest.mark.slow
def test_every_scene_runs_or_is_refused_in_one_line(scene, muts, previous_result, tmp_path):
    check_one(scene, muts, previous_result, tmp_path)


@pytest.mark.skipif(not Path("/proc/self/mem").exists(), reason="needs Linux's /proc/self/mem")
@pytest.mark.parametrize("where", ["scene", "interface", "material"])
def test_a_file_that_exists_but_cannot_be_read_is_refused(where, previous_result, tmp_path):
    """/proc/self/mem is a regular file whose read fails (EIO): as a scene or a parameter file it is refused in
    one line (exit 2), not a traceback (an OSError escaped load_scene before)."""
    out = tmp_path / "out"
    shutil.copytree(previous_result, out)
    before = snapshot(out)
    scene = tmp_path / "s.toml"
    if where == "scene":
        scene = Path("/proc/self/mem")
    else:
        scene.write_text(to_toml({"ribbon": {"length_nm": 2.0, "width_nm": 1.0, "orientation": "zigzag"},
                                  "loading": {"mode": "slide", "end_displacement_nm": 0.01},
                                  where: {"file": "/proc/self/mem"}}))
    rc, _, err = run_cli(scene, out)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "cannot be read" in err, err
    assert snapshot(out) == before
