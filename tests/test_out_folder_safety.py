"""A new run into DIR removes only what the previous run there wrote: the plain names its DIR/run.json lists.

Nothing outside DIR is ever touched (each test hashes DIR's parent folder before and after); a run.json that is
not a run's manifest is ignored with a one-line warning and nothing it lists goes; a user's own folder in DIR,
``fields/`` included, stays; ``--out ''`` is refused."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from pathlib import Path

import pytest

from cli_helpers import gnrvdw_cmd, one_line
from gnrvdw.validation.runner import MANIFEST, RUNNING, run
from gnrvdw.validation.scene import scene_from_mapping

SCENE = {"name": "out_safety", "ribbon": {"length_nm": 5.0, "width_nm": 1.0, "orientation": "zigzag"},
         "loading": {"mode": "slide", "end_displacement_nm": 0.03, "step_nm": 0.01},
         "constraints": {"lateral": "fixed", "normal": "fixed"}}


def _run(out: Path) -> dict:
    return run(scene_from_mapping(SCENE), "continuum", out, progress=False, plots=False, error_estimate=False)


def _tree_hash(root: Path, skip: Path | None = None) -> str:
    """Every entry under root (names, file bytes, link targets), the folder ``skip`` left out."""
    h = hashlib.sha256()
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        here = Path(dirpath)
        if skip is not None and (here == skip or skip in here.parents):
            dirnames[:] = []
            continue
        dirnames.sort()
        for name in sorted(dirnames + filenames):
            p = here / name
            if skip is not None and p == skip:
                continue
            h.update(str(p.relative_to(root)).encode() + b"\0")
            if p.is_symlink():
                h.update(b"link:" + os.readlink(p).encode())
            elif p.is_file():
                h.update(p.read_bytes())
    return h.hexdigest()


@pytest.fixture
def parent(tmp_path):
    """DIR's parent with someone else's files beside DIR: a file, a folder and a file in it."""
    (tmp_path / "victim.txt").write_text("keep me\n")
    (tmp_path / "victimdir").mkdir()
    (tmp_path / "victimdir" / "data.txt").write_text("keep me too\n")
    return tmp_path


def _manifest(out: Path) -> dict:
    return json.loads((out / MANIFEST).read_text())


def test_a_rerun_replaces_exactly_the_previous_runs_files(parent):
    out = parent / "out"
    _run(out)
    first = set(_manifest(out)["files"])
    outside = _tree_hash(parent, skip=out)
    _run(out)
    assert set(_manifest(out)["files"]) == first
    assert {p.name for p in out.iterdir()} == first and not (out / RUNNING).exists()
    assert _tree_hash(parent, skip=out) == outside


@pytest.mark.parametrize("bad", ["../victim.txt", "ABSOLUTE", "", ".", "..", "victimdir/data.txt",
                                 "../victimdir", RUNNING])
def test_a_listed_name_that_is_not_a_plain_name_in_dir_makes_run_json_invalid(parent, bad, capsys):
    out = parent / "out"
    _run(out)
    m = _manifest(out)
    name = str(parent / "victim.txt") if bad == "ABSOLUTE" else bad
    (out / MANIFEST).write_text(json.dumps({**m, "files": m["files"] + [name]}))
    outside = _tree_hash(parent, skip=out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != MANIFEST}
    capsys.readouterr()
    _run(out)
    err = capsys.readouterr().err
    assert _tree_hash(parent, skip=out) == outside
    warning = [ln for ln in err.splitlines() if "ignoring" in ln]
    assert len(warning) == 1 and "nothing it lists is removed" in warning[0]
    # nothing the invalid manifest lists went: the previous files are as they were, the new run's are in .running
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != MANIFEST} == before
    assert (out / RUNNING / "result.json").is_file()


@pytest.mark.parametrize("text", ['{"files": "result.json"}', "[1, 2]", "not json", '{"files": [3]}'])
def test_a_run_json_that_is_not_a_manifest_is_ignored_with_one_line(parent, text, capsys):
    out = parent / "out"
    _run(out)
    (out / MANIFEST).write_text(text)
    outside = _tree_hash(parent, skip=out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != MANIFEST}
    capsys.readouterr()
    _run(out)
    assert sum("ignoring" in ln for ln in capsys.readouterr().err.splitlines()) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != MANIFEST} == before
    assert _tree_hash(parent, skip=out) == outside


def test_a_users_own_folders_are_never_removed(parent, capsys):
    out = parent / "out"
    (out / "fields").mkdir(parents=True)
    (out / "fields" / "mine.txt").write_text("the user's\n")
    (out / "notes").mkdir()
    (out / "notes" / "n.txt").write_text("the user's too\n")
    outside = _tree_hash(parent, skip=out)
    res = _run(out)
    assert (out / "fields" / "mine.txt").read_text() == "the user's\n" and sorted(os.listdir(out / "fields")) == ["mine.txt"]
    assert (out / "notes" / "n.txt").read_text() == "the user's too\n"
    assert json.loads((out / "result.json").read_text())["metrics"] == res["metrics"]
    files = _manifest(out)["files"]
    assert "fields" not in files and "notes" not in files
    assert (out / RUNNING / "fields").is_dir()     # the run's own fields folder, beside the user's
    assert any("kept fields" in ln for ln in capsys.readouterr().err.splitlines())
    assert _tree_hash(parent, skip=out) == outside
    # the next run still leaves the user's folder alone
    _run(out)
    assert sorted(os.listdir(out / "fields")) == ["mine.txt"] and (out / "notes" / "n.txt").is_file()


def test_a_listed_symlink_goes_as_a_link_and_what_it_points_to_stays(parent):
    out = parent / "out"
    _run(out)
    (out / "link").symlink_to(parent / "victimdir", target_is_directory=True)
    m = _manifest(out)
    (out / MANIFEST).write_text(json.dumps({**m, "files": m["files"] + ["link"]}))
    outside = _tree_hash(parent, skip=out)
    _run(out)
    assert not os.path.lexists(out / "link")
    assert _tree_hash(parent, skip=out) == outside


def test_a_run_json_through_a_symlink_is_ignored(parent, capsys):
    out = parent / "out"
    _run(out)
    elsewhere = parent / "victimdir" / "run.json"
    elsewhere.write_text(json.dumps({"files": ["../victim.txt"]}))
    (out / MANIFEST).unlink()
    (out / MANIFEST).symlink_to(elsewhere)
    outside = _tree_hash(parent, skip=out)
    capsys.readouterr()
    _run(out)
    assert sum("ignoring" in ln for ln in capsys.readouterr().err.splitlines()) == 1
    assert _tree_hash(parent, skip=out) == outside


@pytest.mark.slow
def test_out_empty_is_refused_with_exit_2_and_one_line(parent):
    scene = parent / "s.toml"
    scene.write_text('name = "s"\n[ribbon]\nlength_nm = 5.0\nwidth_nm = 1.0\norientation = "zigzag"\n'
                     '[loading]\nmode = "slide"\nend_displacement_nm = 0.03\nstep_nm = 0.01\n')
    before = _tree_hash(parent)
    p = subprocess.run(gnrvdw_cmd() + ["run", str(scene), "--out", "", "--no-progress"], capture_output=True,
                       text=True, timeout=300, cwd=parent)
    assert p.returncode == 2 and "--out ''" in one_line(p.stderr)
    assert _tree_hash(parent) == before
    with pytest.raises(ValueError, match="--out ''"):
        run(scene_from_mapping(SCENE), "continuum", "", progress=False, plots=False, error_estimate=False)
    assert _tree_hash(parent) == before
