"""Parameter objects: the interlayer potential (Eqs 1-9) and the ribbon's elasticity.

Both are small immutable dataclasses whose field names are the TOML keys of the
``[interface]`` and ``[material]`` tables (units in the names).  They check their
input in ``__post_init__`` and expose the derived quantities in internal units
(nm, eV).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

from gnrvdw.constants import BOND_NM
from gnrvdw.units import MEV_IN_EV, eV_per_nm2_from_N_per_m

from .errors import ParameterError


def _check_number(table: str, key: str, value: Any, *, positive: bool = True, lo=None, hi=None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"[{table}] {key} = {value!r}: must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"[{table}] {key} = {value!r}: must be finite")
    if positive and value <= 0:
        raise ParameterError(f"[{table}] {key} = {value!r}: must be > 0")
    if lo is not None and value <= lo:
        raise ParameterError(f"[{table}] {key} = {value!r}: must be > {lo}")
    if hi is not None and value >= hi:
        raise ParameterError(f"[{table}] {key} = {value!r}: must be < {hi}")
    return value


_SHELL_KEYS = ("shell_s4_meV", "shell_s10_meV", "shell_s16_meV")


@dataclass(frozen=True)
class Plausible:
    """The range a dimensioned parameter can take for any real 2D vdW interface / graphene-like sheet.

    A value outside it is almost always a unit mistake; ``low`` / ``high`` name the likely one.
    """

    lo: float
    hi: float
    unit: str
    low: str    # hint for a value below lo
    high: str   # hint for a value above hi


_ABOVE_ADHESION = "above the adhesion scale itself (eps0 <= 500 meV): ueV written into a *_meV key?"

#: Plausibility ranges of the parameter-file keys (checked on input: ``from_mapping``, so parameter files,
#: scene tables and ``gnrvdw analytic --params`` alike; a program may still build any value it likes).
#: Each range admits the paper's values and the bundled fits (fitting/fits) with a wide margin.
PLAUSIBLE: dict[str, Plausible] = {
    # adhesion per atom: graphite/hBN/MoS2 bilayers bind with 0.1-0.4 J/m^2, 15-60 meV per atom of area A0
    # (paper 41.1, the KC fits 36.7-49.7); 1 meV (0.006 J/m^2) to 500 meV (3 J/m^2, beyond any vdW contact)
    "epsilon0_meV": Plausible(1.0, 500.0, "meV",
                              "eV written into a *_meV key is 1000x too small (41.1 meV = 0.0411 eV); "
                              "or Gamma0 in J/m^2 instead of eps0 per atom",
                              "above any vdW adhesion (3 J/m^2): a covalent bond energy, or ueV?"),
    # corrugation per atom: 0 is the superlubric limit (Sec. 5.3.1); paper 0.133, the KC fits 0.53-0.96; with
    # beta ~ 4-30, 100 meV would make AA - AB ~ 9 (beta - 1) eps1 several eV per atom, far beyond any vdW pair
    "epsilon1_meV": Plausible(0.0, 100.0, "meV", "",
                              "ueV written into a *_meV key is 1000x too big (0.133 meV = 133 ueV), or eps0's value?"),
    # z0: interlayer spacing of vdW stacks, 0.30-0.34 nm (graphite, hBN) up to ~0.65 nm (MoS2 layer pitch)
    "z0_nm": Plausible(0.2, 1.0, "nm", "metres? (0.334 nm = 3.34e-10 m)",
                       "Angstrom written into a *_nm key is 10x too big (3.34 A = 0.334 nm)"),
    # bond length of a honeycomb sheet: C-C 0.142 nm, B-N 0.145, up to ~0.19 nm for TMD-like lattices
    "bond_nm": Plausible(0.1, 0.3, "nm", "metres? (0.142 nm = 1.42e-10 m)",
                         "Angstrom written into a *_nm key is 10x too big (1.42 A = 0.142 nm)"),
    # beta: exponent ratio of Eq (4), paper 28.7, KC fits 3.9-7.3; > 1 is required separately
    "beta": Plausible(1.0, 200.0, "", "", "the ratio of Eq (4)'s decay rates is 4-30 for graphite"),
    # the beyond-paper corrections (fits: -2.9..3.6 meV; shells |c| < 0.2 meV): bounded by the adhesion scale
    **{key: Plausible(-100.0, 100.0, "meV", "", _ABOVE_ADHESION)
       for key in ("curvature0_meV", "anharmonicity0_meV", "epsilon1_s16_meV") + _SHELL_KEYS},
    # 2D Young's modulus Et = E t: graphene 340, REBO 243, hBN ~270, MoS2 ~180 N/m
    "youngs_2d_N_per_m": Plausible(20.0, 800.0, "N/m",
                                   "a 3D modulus in TPa? Et = E x thickness (1 TPa x 0.335 nm = 335 N/m)",
                                   "a 3D modulus in GPa (1000 GPa x 0.335 nm = 335 N/m), or eV/nm^2 "
                                   "(345 N/m = 2153 eV/nm^2)?"),
    # bending modulus D: graphene 1.4-1.5 eV, hBN ~0.9, MoS2 ~10 eV
    "bending_eV": Plausible(0.1, 50.0, "eV", "joules? (1.5 eV = 2.4e-19 J)",
                            "meV written into an *_eV key is 1000x too big (1.5 eV = 1500 meV), or kT at 300 K "
                            "(1.5 eV = 58 kT)?"),
}


def _plausible(table: str, key: str, value: float, index: int | None = None) -> None:
    r = PLAUSIBLE.get(key)
    if r is None or r.lo <= value <= r.hi:
        return
    hint = r.low if value < r.lo else r.high
    name = key if index is None else f"{key}[{index}]"
    raise ParameterError(f"[{table}] {name} = {value!r}: outside the plausible range {r.lo:g} to {r.hi:g}"
                         f"{' ' + r.unit if r.unit else ''} "
                         f"{'of a 2D vdW interface' if table == 'interface' else 'of a 2D sheet'}"
                         + (f"; {hint}" if hint else ""))


class _TomlTable:
    """Mixin: build from a TOML table, rejecting unknown keys and implausible values (``PLAUSIBLE``)."""

    TABLE = ""

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]):
        allowed = [f.name for f in fields(cls)]
        for key in mapping:
            if key not in allowed:
                raise ParameterError(
                    f"[{cls.TABLE}] unknown key {key!r}; allowed: {', '.join(allowed)}")
        obj = cls(**dict(mapping))
        for key, value in obj.to_mapping().items():
            if isinstance(value, (list, tuple)):
                for i, v in enumerate(value):
                    _plausible(cls.TABLE, key, v, i)
            else:
                _plausible(cls.TABLE, key, value)
        return obj

    def to_mapping(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)


#: Largest number of reciprocal-lattice shells the interface may carry (shell 19 has |G| = sqrt48 G1).
MAX_HARMONICS = 19


def _check_array(key: str, value: Any, n: int) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ParameterError(f"[interface] {key} = {value!r}: must be an array of {n} numbers (harmonics - 1)")
    if len(value) != n:
        raise ParameterError(f"[interface] {key} has {len(value)} values: must have harmonics - 1 = {n}")
    return tuple(_check_number("interface", f"{key}[{i}]", v, positive=False) for i, v in enumerate(value))


@dataclass(frozen=True)
class InterfaceParams(_TomlTable):
    """Periodic interlayer potential, Eqs (1)-(4) and its higher Fourier shells; defaults are the paper's.

    epsilon0_meV, epsilon1_meV : energies per atom (meV)
    beta                        : dimensionless exponent ratio of Eq (4)
    z0_nm                       : equilibrium separation (nm)
    bond_nm                     : C-C bond length a (nm); sets A0 and G1

    Beyond the paper (all zero / 1 by default, which is exactly the paper's model), per atom, s = z0/(z0 + uz):

    curvature0_meV   : U0 gains curvature0 s^4 (1 - s^6)^2 / A0: zero value and slope at z0, so Gamma0 and z0
                       keep their meaning, while the normal stiffness becomes (40 eps0 + 72 curvature0) / (A0 z0^2).
                       Eq (2)'s 4-10 form fixes k_z z0^2 / Gamma0 = 40; KC-full gives 47 (16 A taper), 42 (no
                       taper), CH_taper.KC 36, so a fit near z0 needs this third term.
    anharmonicity0_meV : U0 gains anharmonicity0 s^4 (1 - s^6)^3 / A0: zero value, slope and curvature at z0; it
                       shapes U0 away from z0 (over z0 +- 0.3 A it cuts the misfit of KC-full's AB curve from 1.5 to
                       0.14 meV per atom).
    epsilon1_s16_meV : U1 gains epsilon1_s16 s^16 / A0 (the same third power as the higher shells).
    harmonics        : number n of reciprocal-lattice shells (stars) in the registry (1 = Eq 3 only).
    shell_s4_meV, shell_s10_meV, shell_s16_meV : arrays of n - 1 numbers, the coefficients of s^4, s^10, s^16 in
                       U_k(uz) A0 for the shells k = 2..n (ordered by |G|: sqrt3, 2, sqrt7, 3, sqrt12 ... G1);
                       see :mod:`continuum.potential` for f_k.
    """

    TABLE = "interface"

    epsilon0_meV: float = 41.1
    epsilon1_meV: float = 0.133
    beta: float = 28.7
    z0_nm: float = 0.334
    bond_nm: float = BOND_NM
    curvature0_meV: float = 0.0
    anharmonicity0_meV: float = 0.0
    epsilon1_s16_meV: float = 0.0
    harmonics: int = 1
    shell_s4_meV: tuple[float, ...] = ()
    shell_s10_meV: tuple[float, ...] = ()
    shell_s16_meV: tuple[float, ...] = ()

    def __post_init__(self):
        for name in ("epsilon0_meV", "beta", "z0_nm", "bond_nm"):
            object.__setattr__(self, name, _check_number("interface", name, getattr(self, name)))
        # eps1 = 0 is the superlubric limit the paper discusses (a flat landscape: F -> 0, theta_c -> 90 deg,
        # F_z^peak -> Gamma0 b, Sec. 5.3.1); a negative eps1 would turn AB into the corrugation's maximum
        eps1 = _check_number("interface", "epsilon1_meV", self.epsilon1_meV, positive=False)
        if eps1 < 0:
            raise ParameterError(f"[interface] epsilon1_meV = {eps1!r}: must be >= 0 (0: no corrugation)")
        object.__setattr__(self, "epsilon1_meV", eps1)
        for name in ("curvature0_meV", "anharmonicity0_meV", "epsilon1_s16_meV"):
            object.__setattr__(self, name, _check_number("interface", name, getattr(self, name), positive=False))
        n = self.harmonics
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_HARMONICS:
            raise ParameterError(f"[interface] harmonics = {n!r}: must be an integer from 1 to {MAX_HARMONICS}")
        for key in _SHELL_KEYS:
            value = getattr(self, key)
            if n == 1 and value in ((), []):
                object.__setattr__(self, key, ())
                continue
            object.__setattr__(self, key, _check_array(key, value, n - 1))
        if self.beta <= 1.0:
            # (beta - 1) eps1 is the corrugation amplitude U1e (Sec. 3.2): beta <= 1
            # turns AB stacking into a maximum and the model loses its meaning.
            raise ParameterError(f"[interface] beta = {self.beta!r}: must be > 1")
        if self.epsilon0_meV + 1.8 * self.curvature0_meV <= 0:
            raise ParameterError(f"[interface] curvature0_meV = {self.curvature0_meV!r}: the normal stiffness "
                                 f"40 eps0 + 72 curvature0 must be > 0 (AB a minimum in z)")

    @property
    def is_paper_form(self) -> bool:
        """True when U has the paper's form (Eqs 2-4): one shell, 4-10 powers only; the closed forms apply."""
        return (self.harmonics == 1 and self.curvature0_meV == 0.0 and self.anharmonicity0_meV == 0.0
                and self.epsilon1_s16_meV == 0.0)

    def to_mapping(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        for key in _SHELL_KEYS:
            out[key] = list(out[key])
        return out

    # --- derived, internal units (nm, eV) ----------------------------------
    @property
    def cell_area_nm2(self) -> float:
        """A0 = 3 sqrt(3) a^2 / 4, the area per atom (Eq 2)."""
        return 3.0 * math.sqrt(3.0) / 4.0 * self.bond_nm**2

    @property
    def G1_per_nm(self) -> float:
        """G1 = 4 pi / (3 a), Eq (3)."""
        return 4.0 * math.pi / (3.0 * self.bond_nm)

    @property
    def gamma0_eV_per_nm2(self) -> float:
        """Adhesion energy of AB stacking, Gamma0 = eps0 / A0."""
        return self.epsilon0_meV * MEV_IN_EV / self.cell_area_nm2

    @property
    def u1e_eV_per_nm2(self) -> float:
        """First-shell corrugation amplitude at contact, U1e = U1(0) = ((beta - 1) eps1 + eps1_s16) / A0."""
        return ((self.beta - 1.0) * self.epsilon1_meV + self.epsilon1_s16_meV) * MEV_IN_EV / self.cell_area_nm2


@dataclass(frozen=True)
class MaterialParams(_TomlTable):
    """Linear-elastic ribbon: 2D Young's modulus, Poisson's ratio, bending modulus (Sec. 4)."""

    TABLE = "material"

    youngs_2d_N_per_m: float = 345.0
    poisson: float = 0.16
    bending_eV: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "youngs_2d_N_per_m",
                           _check_number("material", "youngs_2d_N_per_m", self.youngs_2d_N_per_m))
        if isinstance(self.poisson, (int, float)) and not isinstance(self.poisson, bool) and self.poisson >= 1.0:
            raise ParameterError(f"[material] poisson = {self.poisson!r}: must be > -1 and < 0.5; a fraction, "
                                 f"not a percentage (0.16, not 16)")
        object.__setattr__(self, "poisson",
                           _check_number("material", "poisson", self.poisson, positive=False, lo=-1.0, hi=0.5))
        object.__setattr__(self, "bending_eV", _check_number("material", "bending_eV", self.bending_eV))

    @property
    def youngs_2d_eV_per_nm2(self) -> float:
        return eV_per_nm2_from_N_per_m(self.youngs_2d_N_per_m)


_OPTIONAL_KEYS = ("curvature0_meV", "anharmonicity0_meV", "epsilon1_s16_meV", "harmonics") + _SHELL_KEYS


def load_parameter_file(path: str | Path) -> tuple[InterfaceParams | None, MaterialParams | None]:
    """Read a TOML file with an ``[interface]`` and/or a ``[material]`` table.

    Returns the parameter objects for the tables present (None for an absent
    one).  Raises ParameterError with a one-line message on a missing file,
    malformed TOML, an unknown table or key, or a bad value.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"parameter file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"parameter file {str(path)!r} is not valid TOML: {exc}") from None
    allowed = ("interface", "material")
    for key, value in data.items():
        if key not in allowed:
            raise ParameterError(f"{str(path)!r}: unknown table or key {key!r}; allowed tables: interface, material")
        if not isinstance(value, dict):
            raise ParameterError(f"{str(path)!r}: {key!r} must be a table [{key}]")
    if not data:
        raise ParameterError(f"parameter file {str(path)!r} has neither an [interface] nor a [material] table")
    interface = InterfaceParams.from_mapping(data["interface"]) if "interface" in data else None
    material = MaterialParams.from_mapping(data["material"]) if "material" in data else None
    return interface, material


def write_parameter_file(path: str | Path, interface: InterfaceParams | None = None,
                         material: MaterialParams | None = None, comment: str = "") -> None:
    """Write the tables ``load_parameter_file`` reads, atomically (temp file + rename)."""
    lines = [f"# {line}" for line in comment.splitlines()]
    for obj in (interface, material):
        if obj is None:
            continue
        lines.append(f"[{obj.TABLE}]")
        defaults = type(obj)().to_mapping()
        for k, v in obj.to_mapping().items():
            if k in _OPTIONAL_KEYS and v == defaults[k]:
                continue  # a paper-form file stays as it was: the beyond-paper keys only when used
            lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]" if isinstance(v, list) else f"{k} = {v!r}")
        lines.append("")
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
