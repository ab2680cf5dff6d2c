"""A stacking-fault energy given as Fourier coefficients (the form ACFDT-RPA GSFEs are published in) as the interface.

A TOML file (docs/gsfe.md)::

    convention = "zhou2015"     # or "stars"
    energy_unit = "meV"         # eV, meV, mJ_per_m2
    per_atom_of = "layer"       # layer, bilayer, cell (the 2-atom primitive cell of one layer); not for mJ_per_m2
    [[spacing]]
    spacing_A = 3.4
    c = [c0, c1, c2, c3, c4, c5]          # zhou2015: the six coefficients as published
    E_AB = -45.0                # optional: the AB energy at this spacing (per atom of one layer, energy_unit)
    error = 0.1                 # optional: the error of every sampled energy

``zhou2015``: GSFE(u, v) = c0 + c1 [cos 2pi u + cos 2pi v + cos 2pi(u + v)] + c2 [cos 2pi(u + 2v) + cos 2pi(u - v)
+ cos 2pi(2u + v)] + c3 [cos 4pi u + cos 4pi v + cos 4pi(u + v)] + c4 [sin 2pi u + sin 2pi v - sin 2pi(u + v)]
+ c5 [sin 4pi(u + v) - sin 4pi u - sin 4pi v], (u, v) the shift from AB in units of the lattice vectors
a1 = (sqrt3 a, 0), a2 = (sqrt3 a / 2, 3a / 2) (the first three stars; the sines carry the C3v phase of an AB origin,
and vanish for an AA origin).  ``stars``: ``U = [U_1, .., U_n]``, the amplitudes of
continuum.potential's f_k (E - E_AB = sum_k U_k f_k).  Either is sampled on a registry grid and projected onto the
f_k; a series that is not symmetric about AA in this frame (another origin or orientation) is refused by the
projection's misfit, after trying the inverted orientation (u, v) -> (-u, -v) (AA at (1/3, 1/3) or (2/3, 2/3)).

With three or more spacings, each with E_AB, the samples are fitted as a table (:func:`~.shellfit.fit_landscape`).
With one spacing (a GSFE at the relaxed spacing), :func:`params_with_registry` puts the shell amplitudes at that
spacing into a base interface, keeping its normal part and the z-shape of each shell.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum import potential as cpot
from gnrvdw.units import EV_IN_MEV, NM_PER_ANGSTROM

from .errors import FitError
from .shellfit import LandscapeData, registry_functions, registry_grid_A

CONVENTIONS = ("zhou2015", "stars")
ENERGY_UNITS = ("eV", "meV", "mJ_per_m2")
PER_ATOM = {"layer": 1.0, "bilayer": 2.0, "cell": 0.5}
#: largest projection misfit, relative to the series' range, of a series symmetric about AA in our frame
SYMMETRY_TOLERANCE = 1e-6
SAMPLE_GRID = 12
_TOP_KEYS = ("convention", "energy_unit", "per_atom_of", "spacing")
_SPACING_KEYS = ("spacing_A", "c", "U", "E_AB", "error")


def zhou2015_series(c, u, v):
    """The six-term GSFE series of the module docstring at fractional shifts (u, v) from the series' origin."""
    t = 2.0 * math.pi
    return (c[0] + c[1] * (np.cos(t * u) + np.cos(t * v) + np.cos(t * (u + v)))
            + c[2] * (np.cos(t * (u + 2 * v)) + np.cos(t * (u - v)) + np.cos(t * (2 * u + v)))
            + c[3] * (np.cos(2 * t * u) + np.cos(2 * t * v) + np.cos(2 * t * (u + v)))
            + c[4] * (np.sin(t * u) + np.sin(t * v) - np.sin(t * (u + v)))
            + c[5] * (np.sin(2 * t * (u + v)) - np.sin(2 * t * u) - np.sin(2 * t * v)))


def _energy_scale(unit: str, per: str | None, bond_A: float) -> float:
    """meV per atom of one layer per unit of the file."""
    if unit not in ENERGY_UNITS:
        raise FitError(f"energy_unit = {unit!r}: allowed: {', '.join(ENERGY_UNITS)}")
    if unit == "mJ_per_m2":
        area_m2 = 3.0 * math.sqrt(3.0) / 4.0 * bond_A**2 * 1e-20
        return 1e-3 * area_m2 / 1.602176634e-19 * EV_IN_MEV
    if per not in PER_ATOM:
        raise FitError(f"per_atom_of = {per!r}: allowed: {', '.join(PER_ATOM)}")
    return (EV_IN_MEV if unit == "eV" else 1.0) * PER_ATOM[per]


def project_on_shells(delta_meV, u_A, bond_A: float, n_shells: int) -> tuple[np.ndarray, float]:
    """(U_1..U_n, misfit) of E - E_AB sampled at shifts u from AB: least squares on [1, f_1..f_n]."""
    F = np.column_stack([np.ones(len(u_A)), registry_functions(u_A[:, 0], u_A[:, 1], n_shells, bond_A)])
    c, *_ = np.linalg.lstsq(F, delta_meV, rcond=None)
    return c[1:], float(np.abs(F @ c - delta_meV).max())


def _registry_of_block(block, where, convention, scale, u, frac, bond_A):
    """(U_1..U_n (meV), number of shells) of one [[spacing]] block."""
    if convention == "stars":
        U = block.get("U")
        if not isinstance(U, list) or not U or not all(isinstance(x, (int, float)) for x in U):
            raise FitError(f"{where}: U must be a list of numbers (the shell amplitudes U_1..U_n)")
        return scale * np.asarray(U, float), len(U)
    c = block.get("c")
    if not isinstance(c, list) or len(c) != 6 or not all(isinstance(x, (int, float)) for x in c):
        raise FitError(f"{where}: c must be a list of the 6 numbers c0..c5")
    best = None
    for uu, vv in ((frac[:, 0], frac[:, 1]), (-frac[:, 0], -frac[:, 1])):
        e = scale * zhou2015_series(c, uu, vv)
        U, misfit = project_on_shells(e - e[0], u, bond_A, 3)
        if best is None or misfit < best[1]:
            best = (U, misfit, float(np.ptp(e)))
    if best[1] > SYMMETRY_TOLERANCE * max(best[2], 1e-30):
        raise FitError(f"{where}: the series is not symmetric about AA in the frame of docs/gsfe.md (projection "
                       f"misfit {best[1]:.3g} meV); check the origin (AB at u = v = 0) and the c4, c5 signs")
    return best[0], 3


def read_fourier_coefficients(path: str | Path, bond_A: float = 1.42) -> list[dict]:
    """The [[spacing]] blocks as [{spacing_A, U (meV per atom of one layer), E_AB (meV or None), error (or None)}]."""
    path = Path(path)
    if not path.is_file():
        raise FitError(f"coefficient file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise FitError(f"coefficient file {str(path)!r} is not valid TOML: {exc}") from None
    for k in data:
        if k not in _TOP_KEYS:
            raise FitError(f"{path}: unknown key {k!r}; allowed: {', '.join(_TOP_KEYS)}")
    convention = data.get("convention", "stars")
    if convention not in CONVENTIONS:
        raise FitError(f"{path}: convention = {convention!r}: allowed: {', '.join(CONVENTIONS)}")
    scale = _energy_scale(data.get("energy_unit", "meV"), data.get("per_atom_of", "layer"), bond_A)
    blocks = data.get("spacing")
    if not isinstance(blocks, list) or not blocks:
        raise FitError(f"{path}: needs at least one [[spacing]] table")
    u = registry_grid_A(SAMPLE_GRID, bond_A)
    frac = np.linalg.solve(np.array([[math.sqrt(3.0) * bond_A, 0.5 * math.sqrt(3.0) * bond_A],
                                     [0.0, 1.5 * bond_A]]), u.T).T
    out = []
    for i, b in enumerate(blocks, start=1):
        where = f"{path} [[spacing]] {i}"
        for k in b:
            if k not in _SPACING_KEYS:
                raise FitError(f"{where}: unknown key {k!r}; allowed: {', '.join(_SPACING_KEYS)}")
        z = b.get("spacing_A")
        if isinstance(z, bool) or not isinstance(z, (int, float)) or not 2.0 < z < 10.0:
            raise FitError(f"{where}: spacing_A = {z!r}: must be a number of Angstrom between 2 and 10")
        U, _ = _registry_of_block(b, where, convention, scale, u, frac, bond_A)
        e_ab, err = b.get("E_AB"), b.get("error")
        for key, v in (("E_AB", e_ab), ("error", err)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise FitError(f"{where}: {key} = {v!r}: must be a number")
        if err is not None and not err > 0:
            raise FitError(f"{where}: error = {err!r}: must be > 0")
        out.append({"spacing_A": float(z), "U": U, "E_AB": None if e_ab is None else scale * e_ab,
                    "error": None if err is None else scale * err})
    return out


def landscape_from_coefficients(blocks: list[dict], bond_A: float = 1.42, offset: bool = False) -> LandscapeData:
    """The blocks sampled on the registry grid at each spacing (E_AB + sum_k U_k f_k), for fit_landscape."""
    if len(blocks) < 3 or any(b["E_AB"] is None for b in blocks):
        raise FitError(f"{len(blocks)} spacing(s), E_AB given at {sum(b['E_AB'] is not None for b in blocks)}: a fit "
                       f"of the z-forms needs 3 or more spacings each with E_AB (one spacing: params_with_registry)")
    errs = [b["error"] for b in blocks]
    if any(e is None for e in errs) and not all(e is None for e in errs):
        raise FitError("error given at some [[spacing]] tables and not at others: give it at all or none")
    u = registry_grid_A(SAMPLE_GRID, bond_A)
    rows = []
    for b in blocks:
        F = registry_functions(u[:, 0], u[:, 1], len(b["U"]), bond_A)
        for (ux, uy), e in zip(u, b["E_AB"] + F @ b["U"]):
            rows.append((ux, uy, b["spacing_A"], e, b["error"]))
    r = list(zip(*rows))
    return LandscapeData(np.array(r[0]), np.array(r[1]), np.array(r[2]), np.array(r[3]),
                         None if errs[0] is None else np.array(r[4], float), offset=offset, bond_A=bond_A)


def params_with_registry(base: InterfaceParams, block: dict) -> InterfaceParams:
    """``base`` with its shells set so that their amplitudes at the block's spacing are the block's U_1..U_n.

    The normal part (eps0, z0, curvature0, anharmonicity0) and each shell's z-shape stay the base's; the result has
    exactly n shells (the series defines the registry: the base's shells beyond n are dropped), and shells beyond
    the base's take the z-shape of its first shell."""
    U = np.asarray(block["U"], float)
    n = len(U)
    zeta = NM_PER_ANGSTROM * block["spacing_A"] - base.z0_nm
    amp = EV_IN_MEV * base.cell_area_nm2 * np.atleast_1d(cpot.shell_amplitudes(zeta, base))
    c1 = np.array([-base.epsilon1_meV, base.beta * base.epsilon1_meV, base.epsilon1_s16_meV])
    if abs(amp[0]) < 1e-12:
        raise FitError("the base interface has no first-shell amplitude at this spacing: cannot rescale it")
    shells = []
    for k in range(1, n):
        if k < base.harmonics and abs(amp[k]) > 1e-12:
            ck = np.array([base.shell_s4_meV[k - 1], base.shell_s10_meV[k - 1], base.shell_s16_meV[k - 1]])
            shells.append(ck * U[k] / amp[k])
        else:
            shells.append(c1 * U[k] / amp[0])
    r1 = U[0] / amp[0]
    return base.replace(epsilon1_meV=base.epsilon1_meV * r1, epsilon1_s16_meV=base.epsilon1_s16_meV * r1,
                        harmonics=n, shell_s4_meV=tuple(float(c[0]) for c in shells),
                        shell_s10_meV=tuple(float(c[1]) for c in shells),
                        shell_s16_meV=tuple(float(c[2]) for c in shells))
