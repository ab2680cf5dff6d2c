"""The source hash of a run's code reads the installed package, not the checkout: the same hash from the
packages laid out as a wheel installs them (gnrvdw/continuum/..., no checkout around them)."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

from gnrvdw.validation.provenance import SOURCES, source_hash

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("continuum", "atomistic", "fitting", "validation", "examples")


def test_the_source_hash_is_the_same_from_an_installed_layout(tmp_path):
    site = tmp_path / "site"
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(ROOT / "gnrvdw", site / "gnrvdw", ignore=ignore)
    for folder in FOLDERS:
        shutil.copytree(ROOT / folder, site / "gnrvdw" / folder, ignore=ignore)
    script = ("import json, gnrvdw.validation.provenance as p; "
              "print(json.dumps({'file': p.__file__, 'hashes': {k: p.source_hash(v) for k, v in p.SOURCES.items()}}))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"}, timeout=120, check=True)
    got = json.loads(out.stdout)
    assert Path(got["file"]).is_relative_to(site)
    assert got["hashes"] == {k: source_hash(v) for k, v in SOURCES.items()}
