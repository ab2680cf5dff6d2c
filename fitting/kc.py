"""Kolmogorov-Crespi (KC) parameters and the KC pair energy for flat layers (Eqs A1-A2).

Units at this edge are LAMMPS ``metal`` units as in the KC files and the
paper's Appendix: lengths in Angstrom, energies in meV (the names say so).
Conversion to the package's nm/eV happens where parameters reach
:mod:`continuum` (see :mod:`fitting.interface`).

A LAMMPS KC file has one line per element pair::

    I J  z0  C0  C2  C4  C  delta  lambda  A  S  rcut

(energies C0, C2, C4, C, A in meV, all scaled by S; ``rcut`` is the
*intralayer* radius used only to find the 3 neighbours that define the normals,
not an interaction cutoff).  Only the C-C row is used here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from gnrvdw.atomistic import potential_file

from .errors import FitError

_FIELDS = ("z0", "C0", "C2", "C4", "C", "delta", "lambda", "A", "S", "rcut")


@dataclass(frozen=True)
class KCParams:
    """One KC parameter row (energies already multiplied by S).

    z0_A, delta_A, rcut_normal_A : Angstrom; lambda_per_A : 1/Angstrom;
    C0_meV, C2_meV, C4_meV, C_meV, A_meV : meV.
    """

    z0_A: float
    C0_meV: float
    C2_meV: float
    C4_meV: float
    C_meV: float
    delta_A: float
    lambda_per_A: float
    A_meV: float
    rcut_normal_A: float = 2.0
    source: str = ""

    def __post_init__(self):
        for f in fields(self):
            if f.name == "source":
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise FitError(f"KC parameter {f.name} = {v!r}: must be a finite number")
            object.__setattr__(self, f.name, float(v))
        for name in ("z0_A", "delta_A", "lambda_per_A", "A_meV", "rcut_normal_A"):
            if getattr(self, name) <= 0:
                raise FitError(f"KC parameter {name} = {getattr(self, name)!r}: must be > 0")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The parameters quoted in the paper's Appendix (Kolmogorov & Crespi 2005), = CC.KC-full.
PAPER_KC = KCParams(z0_A=3.34, C0_meV=15.71, C2_meV=12.29, C4_meV=4.933, C_meV=3.030,
                    delta_A=0.578, lambda_per_A=3.629, A_meV=10.238, rcut_normal_A=2.0,
                    source="paper Appendix")


def _resolve(name: str | Path) -> Path:
    path = Path(name)
    if path.is_file():
        return path.resolve()
    try:   # a name (not a path) needs LAMMPS's potentials directory, so the wheel
        return potential_file(str(name))
    except FileNotFoundError:
        raise FitError(f"KC file {str(name)!r} not found (give a path or a name such as "
                       "'CC.KC-full' or 'CH_taper.KC' from the LAMMPS potentials directory)") from None
    except ImportError as exc:
        raise FitError(f"KC file {str(name)!r} is not a path and LAMMPS's potentials "
                       f"directory is unavailable ({exc})") from None


def read_kc_file(name: str | Path, pair: tuple[str, str] = ("C", "C")) -> KCParams:
    """Read the ``pair`` row of a LAMMPS-format KC file (a path or a potentials-dir name).

    Raises FitError (one line) for a missing file, a line with the wrong number
    of fields or a non-numeric value, a duplicate or missing ``pair`` row.
    """
    path = _resolve(name)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise FitError(f"KC file {str(path)!r} cannot be read: {exc}") from None
    found = None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.split()
        if len(tok) != 12:
            raise FitError(f"KC file {str(path)!r} line {lineno}: {len(tok)} fields, expected 12 "
                           "(I J z0 C0 C2 C4 C delta lambda A S rcut)")
        try:
            values = [float(t) for t in tok[2:]]
        except ValueError:
            raise FitError(f"KC file {str(path)!r} line {lineno}: non-numeric value in {line!r}") from None
        if (tok[0], tok[1]) != tuple(pair):
            continue
        if found is not None:
            raise FitError(f"KC file {str(path)!r} line {lineno}: duplicate {pair[0]} {pair[1]} row")
        found = dict(zip(_FIELDS, values))
    if found is None:
        raise FitError(f"KC file {str(path)!r} has no {pair[0]} {pair[1]} row")
    S = found["S"]
    if not S > 0:
        raise FitError(f"KC file {str(path)!r}: S = {S!r} must be > 0")
    return KCParams(z0_A=found["z0"], C0_meV=S * found["C0"], C2_meV=S * found["C2"],
                    C4_meV=S * found["C4"], C_meV=S * found["C"], delta_A=found["delta"],
                    lambda_per_A=found["lambda"], A_meV=S * found["A"],
                    rcut_normal_A=found["rcut"], source=str(path))


# --- Eqs A1-A2 ----------------------------------------------------------------

def f_rho(rho_sq_A2, p: KCParams):
    """Eq A2: f(rho) = exp(-(rho/delta)^2) [C0 + C2 (rho/delta)^2 + C4 (rho/delta)^4] (meV).

    Takes rho^2 (Angstrom^2), any shape."""
    t = np.asarray(rho_sq_A2, dtype=float) / p.delta_A**2
    return np.exp(-t) * (p.C0_meV + t * (p.C2_meV + t * p.C4_meV))


def kc_repulsive_meV(r_A, rho_ij_sq_A2, rho_ji_sq_A2, p: KCParams):
    """The exponential part of Eq A1, exp(-lambda (r - z0)) [C + f(rho_ij) + f(rho_ji)] (meV)."""
    r = np.asarray(r_A, dtype=float)
    return np.exp(-p.lambda_per_A * (r - p.z0_A)) * (p.C_meV + f_rho(rho_ij_sq_A2, p) + f_rho(rho_ji_sq_A2, p))


def kc_attractive_meV(r_A, p: KCParams):
    """The -A (r/z0)^-6 part of Eq A1 (meV)."""
    r = np.asarray(r_A, dtype=float)
    return -p.A_meV * (p.z0_A / r) ** 6
