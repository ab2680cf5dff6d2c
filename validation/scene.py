"""The scene file (TOML, version 1): the contract between engines, the CLI and the reports.

``load_scene(path)`` reads and validates a scene and returns a :class:`Scene`
with every default filled in.  Unknown tables or keys, wrong types, missing
required keys and out-of-range values raise :class:`SceneError` with a one-line
message naming the key and what is allowed.  The format is documented in
``docs/scene.md``.

Engine tables (``[continuum]``, ``[atomistic]``) are validated by their parsers
here (``ENGINE_TABLES``); each engine adapter's ``parse_options`` is its table's parser.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

from ase import Atoms
from ase.io import read as read_structure

from gnrvdw.atomistic.errors import AtomisticSetupError
from gnrvdw.atomistic.quasistatic.options import LINE_SEARCHES, PREDICTORS, SLIP_STYLES, STYLES, Minimiser
from gnrvdw.continuum import InterfaceParams, MaterialParams, ParameterError, load_parameter_file
from gnrvdw.continuum.loading import MODES as LOADING_MODES
from gnrvdw.continuum.case import FIDELITIES, GRIP_ROTATIONS, PLATE_EDGES
from gnrvdw.atomistic.structure import place_ribbon
from gnrvdw.constants import BOND_NM

ORIENTATIONS = ("zigzag", "armchair", "chiral")
MODES = tuple(LOADING_MODES)
CONSTRAINT_VALUES = ("free", "fixed")
#: the smallest load step (nm), 1e-5 of the 0.142 nm C-C bond: the equilibria are converged to force tolerances
#: that leave position errors of about this size, so a smaller step resolves nothing and only multiplies the steps
MIN_STEP_NM = 1e-6


class SceneError(ValueError):
    """A scene file is malformed or asks for something outside what is allowed."""


def _number(table: str, key: str, value: Any, *, positive=True, allow_zero=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"[{table}] {key} = {value!r}: must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(f"[{table}] {key} = {value!r}: must be finite")
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        raise SceneError(f"[{table}] {key} = {value!r}: must be {'>= 0' if allow_zero else '> 0'}")
    return value


def _choice(table: str, key: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise SceneError(f"[{table}] {key} = {value!r}: allowed {', '.join(map(repr, allowed))}")
    return value


def _keys(table: str, data: Mapping[str, Any], allowed: tuple[str, ...], required: tuple[str, ...] = ()):
    where = f"[{table}]" if table else "top level"
    for key in data:
        if key not in allowed:
            raise SceneError(f"{where}: unknown key {key!r}; allowed: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            raise SceneError(f"{where}: missing required key {key!r}")


@dataclass(frozen=True)
class Ribbon:
    length_nm: float
    width_nm: float
    orientation: str
    chiral_angle_deg: float | None = None
    #: a user's own ribbon: the structure file's absolute path, or a description of the ase.Atoms given
    structure: str | None = None
    #: the ase.Atoms of that ribbon (the atomistic engine builds on it)
    atoms: Any = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "length_nm", _number("ribbon", "length_nm", self.length_nm))
        object.__setattr__(self, "width_nm", _number("ribbon", "width_nm", self.width_nm))
        _choice("ribbon", "orientation", self.orientation, ORIENTATIONS)
        if self.orientation == "chiral":
            if self.chiral_angle_deg is None:
                raise SceneError("[ribbon] chiral_angle_deg is required when orientation = 'chiral'")
            angle = _number("ribbon", "chiral_angle_deg", self.chiral_angle_deg, positive=False)
            if not 0.0 <= angle <= 180.0:
                raise SceneError(f"[ribbon] chiral_angle_deg = {angle!r}: must be in [0, 180]")
            object.__setattr__(self, "chiral_angle_deg", angle)
        elif self.chiral_angle_deg is not None:
            raise SceneError(f"[ribbon] chiral_angle_deg is only allowed with orientation = 'chiral' "
                             f"(orientation is {self.orientation!r})")

    @property
    def angle_deg(self) -> float:
        """Angle of the ribbon axis from the zigzag (x) axis: 0 zigzag, 90 armchair."""
        return {"zigzag": 0.0, "armchair": 90.0}.get(self.orientation, self.chiral_angle_deg)


@dataclass(frozen=True)
class Loading:
    mode: str
    end_displacement_nm: float | None = None
    step_nm: float | None = None
    lift_nm: float | None = None

    def __post_init__(self):
        _choice("loading", "mode", self.mode, MODES)
        m = LOADING_MODES[self.mode]
        end = self.end_displacement_nm if self.end_displacement_nm is not None else m.default_end_nm
        step_given = self.step_nm
        step = self.step_nm if self.step_nm is not None else m.default_step_nm
        object.__setattr__(self, "end_displacement_nm", _number("loading", "end_displacement_nm", end))
        object.__setattr__(self, "step_nm", _number("loading", "step_nm", step))
        floor = f"{MIN_STEP_NM:g} nm, the size the equilibria are converged to (a smaller step resolves nothing)"
        if self.end_displacement_nm < MIN_STEP_NM:
            raise SceneError(f"[loading] end_displacement_nm = {self.end_displacement_nm!r}: must cover at least one "
                             f"load step, so must be >= the smallest step_nm, {floor}")
        if self.step_nm < MIN_STEP_NM:
            raise SceneError(f"[loading] step_nm = {self.step_nm!r}: must be >= {floor}")
        if self.step_nm > self.end_displacement_nm and step_given is None:
            raise SceneError(f"[loading] end_displacement_nm = {self.end_displacement_nm!r}: must cover at least one "
                             f"load step (step_nm, {self.step_nm!r} by default in mode {self.mode!r}; give a smaller "
                             "step_nm)")
        if self.step_nm > self.end_displacement_nm:
            raise SceneError(f"[loading] step_nm = {self.step_nm!r}: must be <= end_displacement_nm "
                             f"({self.end_displacement_nm!r})")
        if m.lift_phase:
            lift = self.lift_nm if self.lift_nm is not None else 2.0
            object.__setattr__(self, "lift_nm", _number("loading", "lift_nm", lift))
        elif self.lift_nm is not None:
            raise SceneError(f"[loading] lift_nm is only allowed with mode = "
                             f"{' or '.join(repr(k) for k, v in LOADING_MODES.items() if v.lift_phase)} "
                             f"(mode is {self.mode!r})")
        else:
            object.__setattr__(self, "lift_nm", 0.0)

    @property
    def controlled(self) -> str:
        """The force component under displacement control: 'normal' for peel modes, 'axial' for slides."""
        return LOADING_MODES[self.mode].controlled

    @property
    def n_steps(self) -> int:
        return int(math.ceil(self.end_displacement_nm / self.step_nm - 1e-9))


@dataclass(frozen=True)
class Constraints:
    lateral: str = "free"
    normal: str = "free"

    def __post_init__(self):
        _choice("constraints", "lateral", self.lateral, CONSTRAINT_VALUES)
        _choice("constraints", "normal", self.normal, CONSTRAINT_VALUES)


@dataclass(frozen=True)
class Output:
    fields_every: int = 10

    def __post_init__(self):
        v = self.fields_every
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise SceneError(f"[output] fields_every = {v!r}: must be an integer >= 1")


def axial_period_nm(angle_deg: float, bond_nm: float) -> float:
    """The lattice period along a ribbon axis at ``angle_deg`` from zigzag: sqrt(3) a (zigzag), 3 a (armchair);
    sqrt(3) a, the lattice constant, for a chiral axis (its own period is longer, often far longer)."""
    armchair = abs(((angle_deg - 30.0) + 30.0) % 60.0 - 30.0) < 1e-9
    return (3.0 if armchair else math.sqrt(3.0)) * bond_nm


def _check_sense(scene: "Scene") -> None:
    """Values that are valid numbers but describe no ribbon (see docs/scene.md, "Bounds"); big ones are the
    memory and time estimate's business (validation.budget)."""
    r, a = scene.ribbon, scene.interface.bond_nm
    if r.width_nm < 2.0 * a:
        # two rows of atoms (2 a) is the narrowest ribbon the atomistic builder can cut, and below one row the
        # continuum's interface integral across the width averages the registry over less than an atom
        raise SceneError(f"[ribbon] width_nm = {r.width_nm!r}: narrower than two rows of atoms (2 a = "
                         f"{2 * a:.3g} nm): no ribbon; must be >= {2 * a:.3g}")
    period = axial_period_nm(r.angle_deg, a)
    if r.length_nm < period:
        # shorter than one lattice period the ribbon is a few atoms: the continuum's energy per area and the
        # curve's period (the paper's soliton/slip picture) both lose their meaning
        raise SceneError(f"[ribbon] length_nm = {r.length_nm!r}: shorter than one lattice period along the axis "
                         f"({period:.3g} nm for {r.orientation}): no ribbon; must be >= {period:.3g}")


def _structure_atoms(ref: Any, base: Path) -> tuple[Atoms, str]:
    """([ribbon] structure's ase.Atoms, what to_dict records of it: the file's absolute path, or a description)."""
    if isinstance(ref, Atoms):
        digest = hashlib.sha256(ref.positions.tobytes() + "".join(ref.get_chemical_symbols()).encode()).hexdigest()
        return ref.copy(), f"ase.Atoms {ref.get_chemical_formula()} sha256:{digest[:16]}"
    if not isinstance(ref, (str, Path)):
        raise SceneError(f"[ribbon] structure = {ref!r}: must be the path of a structure file (extxyz or any "
                         "format ase.io.read reads) or an ase.Atoms")
    path = Path(ref) if Path(ref).is_absolute() else base / ref
    if not path.is_file():
        raise SceneError(f"[ribbon] structure = {str(ref)!r}: no such file ({path}; a relative path is from the "
                         "scene file's folder)")
    try:
        atoms = read_structure(path)
    except Exception as exc:    # ase.io.read raises many types (format guess, parse errors, I/O): all are refusals
        raise SceneError(f"[ribbon] structure = {str(ref)!r}: ase.io.read cannot read it "
                         f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    if not isinstance(atoms, Atoms):
        raise SceneError(f"[ribbon] structure = {str(ref)!r}: must hold one structure (ase.io.read gave "
                         f"{type(atoms).__name__})")
    return atoms, str(path.resolve())


def _structure_ribbon(ribbon: dict, base: Path) -> dict:
    """The [ribbon] table of a user's own ribbon with length_nm, width_nm and orientation filled in from its
    structure (atomistic.structure.place_ribbon): given ones must agree, the lengths within a bond length."""
    ref = ribbon.pop("structure")
    atoms, record = _structure_atoms(ref, base)
    angle = None
    if "orientation" in ribbon:
        angle = Ribbon(1.0, 1.0, ribbon["orientation"], ribbon.get("chiral_angle_deg")).angle_deg
    shown = record if not isinstance(ref, Atoms) else record.split(" sha256")[0]
    try:
        placed = place_ribbon(atoms, angle)
    except AtomisticSetupError as exc:
        raise SceneError(f"[ribbon] structure = {shown!r}: {exc}") from None
    for key, value in (("length_nm", placed.length_nm), ("width_nm", placed.width_nm)):
        if key in ribbon:
            given = _number("ribbon", key, ribbon[key])
            if abs(given - value) > BOND_NM:
                raise SceneError(f"[ribbon] {key} = {given!r}: the structure's is {value:.4g} nm; must agree "
                                 f"within a bond length ({BOND_NM} nm) or be left out")
        else:
            ribbon[key] = value
    if "orientation" not in ribbon:
        a = placed.angle_deg
        ribbon["orientation"] = {0.0: "zigzag", 90.0: "armchair"}.get(a, "chiral")
        if ribbon["orientation"] == "chiral":
            ribbon["chiral_angle_deg"] = a
    return {**ribbon, "structure": record, "atoms": atoms}


@dataclass(frozen=True)
class Scene:
    ribbon: Ribbon
    loading: Loading
    constraints: Constraints = field(default_factory=Constraints)
    material: MaterialParams = field(default_factory=MaterialParams)
    interface: InterfaceParams = field(default_factory=InterfaceParams)
    continuum: dict = field(default_factory=dict)
    atomistic: dict = field(default_factory=dict)
    output: Output = field(default_factory=Output)
    name: str = ""
    source_path: Path | None = None

    def __post_init__(self):
        _check_sense(self)
        m = LOADING_MODES[self.loading.mode]
        if self.constraints.normal not in m.allowed_normal:
            raise SceneError(f"[constraints] normal = {self.constraints.normal!r} cannot be combined with mode = "
                             f"{self.loading.mode!r} (it lifts the ribbon off the substrate); allowed: "
                             f"{', '.join(map(repr, m.allowed_normal))}")

    def to_dict(self) -> dict:
        """The scene with every default filled in (what result.json stores under "scene")."""
        ribbon = {f.name: getattr(self.ribbon, f.name) for f in fields(Ribbon) if f.name != "atoms"}
        for key in ("chiral_angle_deg", "structure"):
            if ribbon[key] is None:
                del ribbon[key]
        loading = asdict(self.loading)
        if not LOADING_MODES[self.loading.mode].lift_phase:
            del loading["lift_nm"]
        return {
            "version": 1, "name": self.name, "ribbon": ribbon, "loading": loading,
            "constraints": asdict(self.constraints), "material": self.material.to_mapping(),
            "interface": self.interface.to_mapping(), "continuum": dict(self.continuum),
            "atomistic": dict(self.atomistic), "output": asdict(self.output),
        }

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        """Read and check a scene file (``docs/scene.md``); a :class:`SceneError` with one line if it is bad."""
        return load_scene(path)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Scene":
        """Check a scene given as the mapping a scene file parses to (tables as dicts)."""
        if not isinstance(data, Mapping):
            raise SceneError(f"scene = {data!r}: must be a mapping of tables")
        return scene_from_mapping(data)

    @classmethod
    def from_keywords(cls, *, name: str = "", continuum: Mapping | None = None, atomistic: Mapping | None = None,
                      material: Mapping | None = None, interface: Mapping | None = None, **keys: Any) -> "Scene":
        """A scene from the keys of its tables, each under its own name (``length_nm=5, mode="slide", ...``).

        The keys of ``[ribbon]``, ``[loading]``, ``[constraints]`` and ``[output]`` go flat (no two tables share a
        key); the engine and parameter tables are mappings.  ``Scene.from_keywords(length_nm=5, width_nm=1,
        orientation="zigzag", mode="slide", end_displacement_nm=0.3)`` is the scene file with those keys.
        """
        data: dict[str, Any] = {"name": name} if name else {}
        for key, value in keys.items():
            table = _TABLE_OF_KEY.get(key)
            if table is None:
                raise SceneError(f"unknown scene key {key!r}; allowed: {', '.join(_TABLE_OF_KEY)}, name, "
                                 "continuum, atomistic, material, interface")
            data.setdefault(table, {})[key] = value
        for table, value in (("continuum", continuum), ("atomistic", atomistic), ("material", material),
                             ("interface", interface)):
            if value is not None:
                data[table] = dict(value)
        data.setdefault("ribbon", {})
        data.setdefault("loading", {})
        return scene_from_mapping(data)


_TOP_KEYS = ("version", "name", "ribbon", "loading", "constraints", "material", "interface",
             "continuum", "atomistic", "output")
#: the keys of the tables the scene itself checks (the engines check theirs); no two tables share a key
_TABLE_KEYS = {"ribbon": ("length_nm", "width_nm", "orientation", "chiral_angle_deg", "structure"),
               "loading": ("mode", "end_displacement_nm", "step_nm", "lift_nm"),
               "constraints": ("lateral", "normal"), "output": ("fields_every",)}
_TABLE_OF_KEY = {key: table for table, keys in _TABLE_KEYS.items() for key in keys}


def _table(data: Mapping[str, Any], key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise SceneError(f"{key!r} must be a table [{key}], got {value!r}")
    return dict(value)


def _param_table(table: dict, cls, name: str, base: Path):
    """A [material]/[interface] table: inline keys, or ``file = "x.toml"`` (overridable inline)."""
    try:
        if "file" in table:
            ref = table.pop("file")
            if not isinstance(ref, str):
                raise SceneError(f"[{name}] file = {ref!r}: must be a path string")
            path = (base / ref) if not Path(ref).is_absolute() else Path(ref)
            try:
                loaded = load_parameter_file(path)[0 if name == "interface" else 1]
            except OSError as exc:  # a file that exists but cannot be read (permissions, /proc/self/mem, I/O error)
                raise SceneError(f"[{name}] file = {ref!r}: cannot be read ({exc.strerror or exc})") from None
            if loaded is None:
                raise SceneError(f"[{name}] file = {ref!r}: that file has no [{name}] table")
            merged = {**loaded.to_mapping(), **table}
            _keys(name, table, tuple(loaded.to_mapping()))
            return cls.from_mapping(merged)
        return cls.from_mapping(table)
    except ParameterError as exc:
        raise SceneError(str(exc)) from None



# --- the engine tables -------------------------------------------------------------------------------------------
# Each engine owns a table of the scene ([continuum], [atomistic]); its keys, defaults and checks are declared here,
# in the scene contract, so that a scene is validated without importing the engines (which import the scene).

#: [continuum] edges: "none" keeps the paper's edge-free ribbon (Sec. 2), "fitted" adds the bundled edge fit of the
#: scene's interface, "auto" adds it where its estimated effect on the metrics matters (docs/scene.md)
EDGE_CHOICES = ("auto", "none", "fitted")
CONTINUUM_DEFAULTS = {"fidelity": "auto", "mesh_nm": "auto", "grip_rotation": "auto", "grip_nm": 0.0, "plate_edge": "rigid",
                      "edges": "none", "checkpoint_every": 20}


def continuum_options(table: dict) -> dict:
    """The [continuum] table with defaults filled in; SceneError on unknown keys or bad values."""
    table = dict(table or {})
    for key in table:
        if key not in CONTINUUM_DEFAULTS:
            raise SceneError(f"[continuum] unknown key {key!r}; allowed: {', '.join(CONTINUUM_DEFAULTS)}")
    out = {**CONTINUUM_DEFAULTS, **table}
    if out["fidelity"] not in FIDELITIES:
        raise SceneError(f"[continuum] fidelity = {out['fidelity']!r}: allowed {', '.join(map(repr, FIDELITIES))}")
    if out["grip_rotation"] not in GRIP_ROTATIONS:
        raise SceneError(f"[continuum] grip_rotation = {out['grip_rotation']!r}: allowed "
                         f"{', '.join(map(repr, GRIP_ROTATIONS))}")
    if out["plate_edge"] not in PLATE_EDGES:
        raise SceneError(f"[continuum] plate_edge = {out['plate_edge']!r}: allowed "
                         f"{', '.join(map(repr, PLATE_EDGES))}")
    if out["edges"] not in EDGE_CHOICES:
        raise SceneError(f"[continuum] edges = {out['edges']!r}: allowed {', '.join(map(repr, EDGE_CHOICES))}")
    m = out["mesh_nm"]
    if m != "auto":
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m <= 0:
            raise SceneError(f"[continuum] mesh_nm = {m!r}: must be 'auto' or a number > 0")
        out["mesh_nm"] = float(m)
    g = out["grip_nm"]
    if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or g < 0:
        raise SceneError(f"[continuum] grip_nm = {g!r}: must be a number >= 0 (0 = a point grip)")
    out["grip_nm"] = float(g)
    c = out["checkpoint_every"]
    if isinstance(c, bool) or not isinstance(c, int) or c < 1:
        raise SceneError(f"[continuum] checkpoint_every = {c!r}: must be an integer >= 1")
    return out


ATOMISTIC_DEFAULTS = {
    "intralayer": "rebo", "intralayer_file": "", "interlayer_file": "CC.KC-full", "hydrogen_interlayer": False,
    "cutoff_nm": 1.6, "substrate": "atoms", "dc_normals": True,
    "taper": True, "edges": "hydrogen", "grip_nm": 0.5, "spacing_nm": 0.0,
    "min_style": Minimiser.style, "min_fallback": "fire", "slip_min_style": Minimiser.slip_style, "ftol_eV_per_nm": 0.01,
    "max_iterations": 20000, "max_evaluations": 200000, "dump_every": 1, "restart_every": 10,
    "slip_threshold_eV": 0.01, "substrate_margin_nm": 0.2, "bin_nm": 0.0, "max_step_nm": 0.05,
    "line_search": "quadratic", "net_ftol_nN": 0.002, "predictor": "quadratic", "adaptive_steps": False,
    "adaptive_max_step_nm": 0.02, "adaptive_force_tol_nN": 0.2,
    "start_steps": 6, "start_step_nm": 0.0025, "start_ftol_eV_per_nm": 0.001, "saddle_exit": False,
}
_ATOMISTIC_CHOICES = {"intralayer": ("rebo", "airebo", "tersoff"), "edges": ("bare", "hydrogen"), "substrate": ("atoms", "dc"),
            "min_style": STYLES, "slip_min_style": SLIP_STYLES, "min_fallback": ("fire", "cg", "sd", "none"),
            "line_search": LINE_SEARCHES, "predictor": PREDICTORS}
_ATOMISTIC_INTS = ("max_iterations", "max_evaluations", "dump_every", "restart_every", "start_steps")
_ATOMISTIC_INTS_ZERO_OK = ("start_steps",)
_ATOMISTIC_ZERO_OK = ("spacing_nm", "bin_nm", "substrate_margin_nm", "slip_threshold_eV", "start_step_nm", "start_ftol_eV_per_nm",
            "net_ftol_nN")


def atomistic_options(table: dict) -> dict:
    """The [atomistic] table with defaults filled; one-line SceneError on a bad key or value."""
    out = dict(ATOMISTIC_DEFAULTS)
    for key, value in dict(table).items():
        if key not in ATOMISTIC_DEFAULTS:
            raise SceneError(f"[atomistic] unknown key {key!r}; allowed: {', '.join(ATOMISTIC_DEFAULTS)}")
        default = ATOMISTIC_DEFAULTS[key]
        if key in _ATOMISTIC_CHOICES:
            if value not in _ATOMISTIC_CHOICES[key]:
                raise SceneError(f"[atomistic] {key} = {value!r}: allowed {', '.join(map(repr, _ATOMISTIC_CHOICES[key]))}")
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise SceneError(f"[atomistic] {key} = {value!r}: must be true or false")
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise SceneError(f"[atomistic] {key} = {value!r}: must be a string (a potential file name or path)")
        elif key in _ATOMISTIC_INTS:
            low = 0 if key in _ATOMISTIC_INTS_ZERO_OK else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise SceneError(f"[atomistic] {key} = {value!r}: must be an integer >= {low}")
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SceneError(f"[atomistic] {key} = {value!r}: must be a number")
            if value < 0 or (value == 0 and key not in _ATOMISTIC_ZERO_OK):
                raise SceneError(f"[atomistic] {key} = {value!r}: must be {'>= 0' if key in _ATOMISTIC_ZERO_OK else '> 0'}")
            value = float(value)
        out[key] = value
    if not 0.5 <= out["cutoff_nm"] <= 5.0:
        raise SceneError(f"[atomistic] cutoff_nm = {out['cutoff_nm']!r}: must be in [0.5, 5] nm")
    return out


#: scene table -> its parser, in the order the tables are validated
ENGINE_TABLES = {"continuum": continuum_options, "atomistic": atomistic_options}


def scene_from_mapping(data: Mapping[str, Any], source_path: Path | None = None) -> Scene:
    """Validate a parsed scene mapping; engine tables go through their parsers (ENGINE_TABLES)."""
    _keys("", data, _TOP_KEYS, required=("ribbon", "loading"))
    if data.get("version", 1) != 1:
        raise SceneError(f"version = {data['version']!r}: only version 1 is supported")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise SceneError(f"name = {name!r}: must be a string")
    base = source_path.parent if source_path else Path.cwd()

    ribbon = _table(data, "ribbon")
    _keys("ribbon", ribbon, _TABLE_KEYS["ribbon"],
          required=() if "structure" in ribbon else ("length_nm", "width_nm", "orientation"))
    if "structure" in ribbon:
        ribbon = _structure_ribbon(ribbon, base)
    loading = _table(data, "loading")
    _keys("loading", loading, _TABLE_KEYS["loading"], required=("mode",))
    constraints = _table(data, "constraints")
    _keys("constraints", constraints, _TABLE_KEYS["constraints"])
    output = _table(data, "output")
    _keys("output", output, _TABLE_KEYS["output"])

    scene = Scene(
        ribbon=Ribbon(**ribbon), loading=Loading(**loading), constraints=Constraints(**constraints),
        material=_param_table(_table(data, "material"), MaterialParams, "material", base),
        interface=_param_table(_table(data, "interface"), InterfaceParams, "interface", base),
        **{table: parse(_table(data, table)) for table, parse in ENGINE_TABLES.items()},
        output=Output(**output), name=name or (source_path.stem if source_path else "scene"),
        source_path=source_path,
    )
    return scene


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise SceneError(f"cannot write {value!r} to a scene file")


def dumps_scene(mapping: Mapping[str, Any]) -> str:
    """A scene mapping (as ``Scene.to_dict()`` gives, engine tables included) as scene-file TOML text."""
    top = [f"{k} = {_toml_value(v)}" for k, v in mapping.items() if not isinstance(v, dict)]
    tables = [f"[{k}]\n" + "".join(f"{kk} = {_toml_value(vv)}\n" for kk, vv in v.items())
              for k, v in mapping.items() if isinstance(v, dict) and v]
    return "\n".join(top) + "\n\n" + "\n".join(tables)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file (see docs/scene.md)."""
    path = Path(path)
    problem = _not_readable(path)
    if problem is not None:
        raise SceneError(f"scene file {str(path)!r}{problem}")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"scene file {str(path)!r} is not valid TOML: {exc}") from None
    except OSError as exc:  # exists but cannot be read (permissions, an I/O error): refused input, not a crash
        raise SceneError(f"scene file {str(path)!r} cannot be read ({exc.strerror or exc})") from None
    return scene_from_mapping(data, source_path=path.resolve())


def _not_readable(path: Path) -> str | None:
    """Why ``path`` is not a scene file to read (the tail of a one-line message), or None when it is a regular file.
    A directory, a FIFO (reading it would wait for a writer) or a device (/dev/zero never ends) is refused by name."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            return f" is a symlink to {os.readlink(path)!r}, which does not exist"
        return " does not exist"
    except OSError as exc:      # a name too long, a symlink loop, a file where a folder should be, no permission
        return f": {exc.strerror}"
    if stat.S_ISDIR(st.st_mode):
        return " is a directory, not a scene file"
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode) or \
            stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a file"
        return f" is not a regular file ({kind}); give a .toml file"
    return None
