"""Fitted parameters, cached by content: the continuum's interface and material fitted to the potentials an MD
run uses, and the analytic substrate field of the atomistic-dc fidelity.

Each entry's key holds the potential file's name and content hash, the fit's settings and a hash of the code that
fits (``validation.provenance.source_hash``), so a changed file, setting or fitting code makes a new entry.  The
cache lives in ``$GNRVDW_CACHE`` (default ``~/.cache/gnrvdw``); the fits kept in ``gnrvdw.fitting.bundled``
seed it when their settings match, so the default scenes need no refit.  Both the comparison
(``validation.compare``) and the LAMMPS engine (its substrate field) read it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
from pathlib import Path

from gnrvdw.atomistic.elastic_runs import intralayer as fitted_potential
from gnrvdw.continuum import InterfaceParams, MaterialParams, load_parameter_file
from gnrvdw.files import atomic_write_bytes, atomic_write_text
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.fitting.dc import AtomMonolayer, make_variant, substrate_field_mapping
from gnrvdw.fitting.elastic import fit_elastic
from gnrvdw.fitting.interface.driver import fit_interface
from gnrvdw.fitting.kc import read_kc_file

from .provenance import source_hash


def cache_dir() -> Path:
    return Path(os.environ.get("GNRVDW_CACHE", Path.home() / ".cache" / "gnrvdw"))


def _sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def _seed(cached: Path, bundled: Path) -> None:
    """Put a bundled fitting/fits parameter file into the cache entry (atomically), noting where it came from."""
    cached.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(cached, Path(bundled).read_bytes())
    (cached.parent / "source.txt").write_text(f"copied from {bundled}\n")


def _bundled_interface(kc_name: str, settings: dict) -> Path | None:
    """A fitting/fits interface fit made with these settings (variant lammps, same cutoff and taper), or None."""
    for fit in sorted(BUNDLED_FITS.glob("interface_*/fit.json")):
        try:
            d = json.loads(fit.read_text())
        except (OSError, ValueError):
            continue
        vs = d.get("variant_settings") or {}
        if (d.get("variant") == "lammps" and Path(str(d.get("kc_file", ""))).name == kc_name
                and math.isclose(float(vs.get("rcut_A", -1)), settings["rcut_A"])
                and bool(vs.get("taper")) == settings["taper"] and (fit.parent / "interface.toml").is_file()):
            return fit.parent / "interface.toml"
    return None


def fitted_interface(kc_file: Path, cutoff_nm: float, taper: bool, *, progress: bool = False) -> tuple[InterfaceParams, str]:
    """The continuum interface fitted to a KC file as pair kolmogorov/crespi/full runs it; (params, source)."""
    settings = {"rcut_A": 10.0 * cutoff_nm, "taper": bool(taper)}
    code = source_hash(["fitting/interface", "fitting/dc.py", "fitting/kc.py", "continuum/potential.py",
                        "continuum/parameters.py"])
    key = f"interface_{kc_file.name}_{_sha(kc_file)}_rc{settings['rcut_A']:g}_t{int(taper)}_{code}"
    cached = cache_dir() / "fits" / key / "interface.toml"
    if not cached.is_file():
        bundled = _bundled_interface(kc_file.name, settings)
        if bundled is not None:
            _seed(cached, bundled)
        else:
            tmp = cached.parent.with_name(cached.parent.name + ".tmp")
            shutil.rmtree(tmp, ignore_errors=True)
            fit_interface(kc=str(kc_file), variant="lammps", out_dir=tmp, progress=progress,
                          lammps_rcut_A=settings["rcut_A"], lammps_taper=settings["taper"], harmonics="auto")
            shutil.rmtree(cached.parent, ignore_errors=True)
            tmp.rename(cached.parent)
            (cached.parent / "source.txt").write_text(f"gnrvdw fit interface --kc {kc_file} --variant lammps "
                                                      f"--cutoff-nm {cutoff_nm:g} --taper {int(taper)} "
                                                      f"--harmonics auto\n")
    ip = load_parameter_file(cached)[0]
    return ip, f"{cached} ({(cached.parent / 'source.txt').read_text().strip()})"


def fitted_substrate_field(kc_file: Path, cutoff_nm: float, taper: bool) -> tuple[dict, str]:
    """The substrate field of the atomistic-dc fidelity (``fitting.dc.substrate_field_mapping``) for a KC file as
    pair kolmogorov/crespi/full runs it (same cutoff and taper); (the field's mapping, source).

    Cached like the fits (~10 s to compute, ~1.4 MB of JSON: W and its tilt series); no bundled copy seeds it."""
    rcut_A = 10.0 * cutoff_nm
    code = source_hash(["fitting/dc.py", "fitting/kc.py"])
    key = f"substrate_field_{kc_file.name}_{_sha(kc_file)}_rc{rcut_A:g}_t{int(bool(taper))}_{code}"
    cached = cache_dir() / "fits" / key / "substrate_field.json"
    if not cached.is_file():

        W = AtomMonolayer(read_kc_file(kc_file), make_variant("lammps", rcut_A=rcut_A, taper=bool(taper)))
        mapping = substrate_field_mapping(W)
        cached.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(cached, json.dumps(mapping) + "\n")
        (cached.parent / "source.txt").write_text(f"fitting.dc.substrate_field_mapping of {kc_file} "
                                                  f"(lammps variant, rcut {rcut_A:g} A, taper {int(bool(taper))})\n")
    return json.loads(cached.read_text()), f"{cached} ({(cached.parent / 'source.txt').read_text().strip()})"


def fitted_material(intralayer: str, intralayer_file: Path, *, progress: bool = False) -> tuple[MaterialParams, str]:
    """Et, nu, D of the MD ribbon's intralayer potential; (params, source)."""
    key = (f"elastic_{intralayer}_{intralayer_file.name}_{_sha(intralayer_file)}_"
           f"{source_hash(['fitting/elastic.py', 'atomistic/elastic_runs.py'])}")
    cached = cache_dir() / "fits" / key / "material.toml"
    if not cached.is_file():
        bundled = BUNDLED_FITS / f"elastic_{intralayer}" / "material.toml"
        # fitting/fits holds the fit of the file `gnrvdw fit elastic` uses, the style's default one
        if bundled.is_file() and intralayer_file.name == fitted_potential(intralayer).file_name:
            _seed(cached, bundled)
        else:
            cached.parent.mkdir(parents=True, exist_ok=True)
            fit_elastic(intralayer=intralayer, out_dir=cached.parent, progress=progress)
            (cached.parent / "source.txt").write_text(f"gnrvdw fit elastic --intralayer {intralayer}\n")
    mp = load_parameter_file(cached)[1]
    return mp, f"{cached} ({(cached.parent / 'source.txt').read_text().strip()})"
