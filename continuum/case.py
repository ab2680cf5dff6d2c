"""What a scene asks of the continuum: the loading case, and the words each of its choices may take.

Both models read it (:mod:`continuum.ribbon.plan`, :mod:`continuum.plate`), and :mod:`continuum.plan` decides
between them; it imports neither.  Internal units nm.  A :class:`Case` checks every field when it is made: a
wrong type or value is a one-line ParameterError naming the field and what is allowed, before any work.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

from .errors import ParameterError
from .loading import MODES as LOADING_MODES
from .parameters import InterfaceParams, MaterialParams

MODES = tuple(LOADING_MODES)
FIDELITIES = ("auto", "rod", "rod-planar", "rod-inplane", "chain", "plate")
GRIP_ROTATIONS = ("auto", "clamped", "free")
#: the plate's grip edge (continuum.plate.model.PlateSpec.edge): "rigid" = displaced as a whole, "axial" = only the
#: axial displacement prescribed there (the paper does not say which; see docs/plate/README.md)
PLATE_EDGES = ("rigid", "axial")
CONSTRAINTS = ("free", "fixed")


def _is_number(value) -> bool:
    """A real number (int, float, numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _number(where: str, key: str, value, lower: float | None = None, *, allow_lower: bool = False) -> None:
    """One-line ParameterError unless ``value`` is a finite number (above ``lower``, or at it with ``allow_lower``)."""
    if not _is_number(value) or not math.isfinite(value):
        raise ParameterError(f"[{where}] {key} = {value!r}: must be a finite number")
    if lower is not None and (value < lower or (value == lower and not allow_lower)):
        raise ParameterError(f"[{where}] {key} = {value!r}: must be {'>=' if allow_lower else '>'} {lower:g}")


def _choice(where: str, key: str, value, allowed: tuple[str, ...]) -> None:
    if not (isinstance(value, str) and value in allowed):
        raise ParameterError(f"[{where}] {key} = {value!r}: allowed {', '.join(map(repr, allowed))}")


@dataclass(frozen=True)
class Case:
    """A loading case for the continuum (what a scene asks for), internal units nm.

    The scene table each field comes from prefixes its error messages: ``[ribbon]`` length_nm, width_nm (> 0),
    angle_deg (from zigzag, any finite number); ``[loading]`` mode (MODES), end_displacement_nm (> 0), lift_nm
    (>= 0); ``[constraints]`` lateral, normal ('free', 'fixed'); ``[continuum]`` material, interface (parameter
    objects), fidelity (FIDELITIES), mesh_nm ('auto' or > 0), grip_rotation (GRIP_ROTATIONS), grip_nm (>= 0 and
    < length_nm), plate_edge (PLATE_EDGES), edges (an EdgeParams or None).
    """

    length_nm: float
    width_nm: float
    angle_deg: float = 0.0
    mode: str = "slide"
    end_displacement_nm: float = 0.6
    lift_nm: float = 0.0
    lateral: str = "free"
    normal: str = "free"
    material: MaterialParams = field(default_factory=MaterialParams)
    interface: InterfaceParams = field(default_factory=InterfaceParams)
    fidelity: str = "auto"
    mesh_nm: float | str = "auto"
    grip_rotation: str = "auto"  # in-plane rotation of the pulled end: see ribbon.plan.grip_clamps_rotation_for
    grip_nm: float = 0.0  # rigid flat grip segment at the pulled end (RibbonSpec.grip_nm); 0 = a point grip
    plate_edge: str = "rigid"  # the plate's pulled edge (PlateSpec.edge); the rod ignores it
    #: the rod's edge term (a continuum.ribbon.edges.EdgeParams) or None, the paper's edge-free ribbon; the rod
    #: starts at the rest registry the edges give it (ribbon.plan.build_rod); the plate has none
    edges: object | None = None

    def __post_init__(self):
        # the geometry first: grip_nm is checked against length_nm, which must then be valid itself
        _number("ribbon", "length_nm", self.length_nm, 0.0)
        _number("ribbon", "width_nm", self.width_nm, 0.0)
        _number("ribbon", "angle_deg", self.angle_deg)
        if not (isinstance(self.mode, str) and self.mode in MODES):
            raise ParameterError(f"[loading] mode = {self.mode!r}: allowed {', '.join(MODES)}")
        _number("loading", "end_displacement_nm", self.end_displacement_nm, 0.0)
        _number("loading", "lift_nm", self.lift_nm, 0.0, allow_lower=True)
        for k in ("lateral", "normal"):
            _choice("constraints", k, getattr(self, k), CONSTRAINTS)
        if not isinstance(self.material, MaterialParams):
            raise ParameterError(f"[continuum] material = {self.material!r}: must be a MaterialParams")
        if not isinstance(self.interface, InterfaceParams):
            raise ParameterError(f"[continuum] interface = {self.interface!r}: must be an InterfaceParams")
        if not (isinstance(self.fidelity, str) and self.fidelity in FIDELITIES):
            raise ParameterError(f"[continuum] fidelity = {self.fidelity!r}: allowed {', '.join(FIDELITIES)}")
        if self.mesh_nm != "auto" and not (_is_number(self.mesh_nm) and math.isfinite(self.mesh_nm)
                                           and self.mesh_nm > 0):
            raise ParameterError(f"[continuum] mesh_nm = {self.mesh_nm!r}: must be 'auto' or a finite number > 0")
        _choice("continuum", "grip_rotation", self.grip_rotation, GRIP_ROTATIONS)
        _choice("continuum", "plate_edge", self.plate_edge, PLATE_EDGES)
        if not (_is_number(self.grip_nm) and 0.0 <= self.grip_nm < self.length_nm):
            raise ParameterError(f"[continuum] grip_nm = {self.grip_nm!r}: must be >= 0 and < length_nm "
                                 f"({self.length_nm:g})")


__all__ = ["Case", "MODES", "FIDELITIES", "GRIP_ROTATIONS", "PLATE_EDGES", "CONSTRAINTS"]
