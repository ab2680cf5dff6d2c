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

from .errors import ParameterError
from .units import MEV_IN_EV, eV_per_nm2_from_N_per_m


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


class _TomlTable:
    """Mixin: build from a TOML table, rejecting unknown keys."""

    TABLE = ""

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]):
        allowed = [f.name for f in fields(cls)]
        for key in mapping:
            if key not in allowed:
                raise ParameterError(
                    f"[{cls.TABLE}] unknown key {key!r}; allowed: {', '.join(allowed)}")
        return cls(**dict(mapping))

    def to_mapping(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class InterfaceParams(_TomlTable):
    """Periodic interlayer potential, Eqs (1)-(4); defaults are the paper's.

    epsilon0_meV, epsilon1_meV : energies per atom (meV)
    beta                        : dimensionless exponent ratio of Eq (4)
    z0_nm                       : equilibrium separation (nm)
    bond_nm                     : C-C bond length a (nm); sets A0 and G1
    """

    TABLE = "interface"

    epsilon0_meV: float = 41.1
    epsilon1_meV: float = 0.133
    beta: float = 28.7
    z0_nm: float = 0.334
    bond_nm: float = 0.142

    def __post_init__(self):
        for f in fields(self):
            value = _check_number("interface", f.name, getattr(self, f.name))
            object.__setattr__(self, f.name, value)
        if self.beta <= 1.0:
            # (beta - 1) eps1 is the corrugation amplitude U1e (Sec. 3.2): beta <= 1
            # turns AB stacking into a maximum and the model loses its meaning.
            raise ParameterError(f"[interface] beta = {self.beta!r}: must be > 1")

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
        """Corrugation amplitude at contact, U1e = U1(0) = (beta - 1) eps1 / A0."""
        return (self.beta - 1.0) * self.epsilon1_meV * MEV_IN_EV / self.cell_area_nm2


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
        object.__setattr__(self, "poisson",
                           _check_number("material", "poisson", self.poisson, positive=False, lo=-1.0, hi=0.5))
        object.__setattr__(self, "bending_eV", _check_number("material", "bending_eV", self.bending_eV))

    @property
    def youngs_2d_eV_per_nm2(self) -> float:
        return eV_per_nm2_from_N_per_m(self.youngs_2d_N_per_m)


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
        lines += [f"{k} = {v!r}" for k, v in obj.to_mapping().items()]
        lines.append("")
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
