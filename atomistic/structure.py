"""ase.Atoms as the atomistic structure: the builder's System as Atoms and back, and a user's own ribbon.

The Atoms are in the paper frame (:mod:`atomistic.builder`'s docstring), in Angstrom as ASE has it.  Per-atom
arrays: ``layer`` (0 substrate, 1 ribbon), ``ribbon``, ``grip``, ``tail``, ``midline`` (bool) and ``s_nm`` (the
reference axial coordinate, NaN on the substrate).  ``info``: ``stacking`` (the start registry), ``n_carbon`` (the
ribbon's carbons), the geometry keys (:data:`GEOMETRY_KEYS`) and the builder's measured lengths (extent_s_nm,
built_length_nm, effective_width_nm, grip_length_nm, ...).  :func:`to_atoms` and :func:`system_from_atoms` convert
without loss, so that the LAMMPS side keeps working on :class:`~atomistic.builder.System`.

A user's own ribbon (``build({"structure": atoms, ...})``): the C and H atoms of a flat ribbon, in any in-plane
orientation and position.  Its lattice is turned onto the substrate's (its C-C bonds along the substrate's bonds,
about the frame's origin, so that a ribbon already aligned keeps its place); its axis is its longest in-plane
direction, or ``angle_deg`` where that agrees within :data:`AXIS_TOLERANCE_DEG`; the end at +x in the user's
frame is the pulled one.  The substrate under it is the builder's, and the start registry is read from where the
ribbon sits: AB, BA, AA or SP where every carbon is within :data:`REGISTRY_TOLERANCE_BONDS` bonds of that
stacking's sites, else ``"other"``; info ``registry_offset_nm`` is the rigid in-plane offset of the ribbon's lattice
from the AB ribbon layer (shift the ribbon by minus it for AB) and ``registry_spread_nm`` how far single carbons
stray from that rigid offset (0 for a ribbon on the substrate's lattice, more for a strained or other lattice).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np
from ase import Atoms
from scipy.spatial import cKDTree

from gnrvdw.constants import BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM

import gnrvdw.atomistic.lattice as lattice
from .builder import (KC_AB_SPACING_NM, MOL_RIBBON, MOL_SUBSTRATE, System, assemble_system, build_system,
                      ribbon_rotation, substrate_sites)
from .errors import AtomisticSetupError

FRAME = "paper: x zigzag, y armchair, z normal (Angstrom)"
#: the geometry keys of info, one a System attribute
GEOMETRY_KEYS = ("angle_deg", "spacing_nm", "bond_nm", "length_nm", "width_nm", "edges", "travel_nm", "periodic_nm")
_RESERVED_INFO = ("frame", "stacking", "n_carbon", *GEOMETRY_KEYS)
#: a supplied ribbon's atoms must lie in one plane z = const to this (nm)
FLAT_TOLERANCE_NM = 0.01
#: the largest angle between a supplied ribbon's longest direction and the axis it is pulled along
AXIS_TOLERANCE_DEG = 5.0
#: a carbon this close (in bonds) to a stacking's sites sits in that stacking
REGISTRY_TOLERANCE_BONDS = 0.1
ELEMENTS = ("C", "H")
_BUILD_KEYS = ("length_nm", "width_nm", "angle_deg", "edges", "spacing_nm", "bond_nm", "grip_nm", "cutoff_nm",
               "travel_nm", "margin_nm", "registry", "periodic")


def to_atoms(system: System) -> Atoms:
    """The System as an ase.Atoms (paper frame, Angstrom) with the arrays and info of the module docstring."""
    atoms = Atoms(symbols=list(system.symbols), positions=system.positions_nm * ANGSTROM_PER_NM)
    if system.periodic_nm is not None:
        atoms.cell = [system.periodic_nm[0] * ANGSTROM_PER_NM, system.periodic_nm[1] * ANGSTROM_PER_NM, 0.0]
        atoms.pbc = [True, True, False]
    atoms.new_array("layer", system.ribbon.astype(int))
    atoms.new_array("ribbon", system.ribbon.astype(bool))
    atoms.new_array("grip", system.grip.astype(bool))
    atoms.new_array("tail", system.tail.astype(bool))
    atoms.new_array("s_nm", np.asarray(system.s_nm, float).copy())
    if system.midline is not None:
        atoms.new_array("midline", system.midline.astype(bool))
    atoms.info.update({"frame": FRAME, "stacking": system.registry,
                       "n_carbon": int((system.ribbon & (system.symbols == "C")).sum()),
                       "angle_deg": system.angle_deg, "spacing_nm": system.spacing_nm, "bond_nm": system.bond_nm,
                       "length_nm": system.length_nm, "width_nm": system.width_nm, "edges": system.edges,
                       "travel_nm": [float(v) for v in system.travel_nm]})
    if system.periodic_nm is not None:
        atoms.info["periodic_nm"] = [float(v) for v in system.periodic_nm]
    atoms.info.update(system.info)
    return atoms


def _plain(value):
    """A value read from an Atoms' info as plain Python (numpy scalars and arrays from an extxyz file)."""
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def system_from_atoms(atoms: Atoms) -> System:
    """The System of Atoms made by :func:`to_atoms` (or read back from its extxyz file)."""
    missing = [k for k in ("layer", "grip", "tail", "s_nm") if k not in atoms.arrays]
    missing += [k for k in ("stacking", *GEOMETRY_KEYS[:-1]) if k not in atoms.info]
    if missing:
        raise AtomisticSetupError(f"atoms lack {', '.join(missing)}: not a structure of gnrvdw.atomistic.build")
    info, arrays = atoms.info, atoms.arrays
    periodic = info.get("periodic_nm")
    return System(positions_nm=atoms.positions / ANGSTROM_PER_NM, symbols=np.array(atoms.get_chemical_symbols()),
                  mol_id=np.where(np.asarray(arrays["layer"]) == 1, MOL_RIBBON, MOL_SUBSTRATE),
                  s_nm=np.asarray(arrays["s_nm"], float).copy(), grip=np.asarray(arrays["grip"], bool).copy(),
                  tail=np.asarray(arrays["tail"], bool).copy(), angle_deg=float(info["angle_deg"]),
                  spacing_nm=float(info["spacing_nm"]), bond_nm=float(info["bond_nm"]),
                  length_nm=float(info["length_nm"]), width_nm=float(info["width_nm"]), edges=str(info["edges"]),
                  registry=str(info["stacking"]), travel_nm=tuple(float(v) for v in info["travel_nm"]),
                  periodic_nm=None if periodic is None else tuple(float(v) for v in periodic),
                  info={k: _plain(v) for k, v in info.items() if k not in _RESERVED_INFO},
                  midline=np.asarray(arrays["midline"], bool).copy() if "midline" in arrays else None)


# --- a user's own ribbon -------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PlacedRibbon:
    """A supplied ribbon turned onto the substrate's lattice (paper frame, Angstrom in plane)."""

    xy_A: np.ndarray          # (n, 2) its atoms, carbons first
    dz_A: np.ndarray          # (n,) each atom's height above the ribbon's mean plane
    symbols: np.ndarray       # (n,) 'C' / 'H'
    angle_deg: float          # its axis, from the substrate's zigzag direction
    rotation_deg: float       # the in-plane rotation that turned it onto the substrate's lattice
    bond_nm: float            # its own C-C bond (the median nearest-neighbour distance)
    length_nm: float          # the length its carbons represent (axial extent + one axial spacing)
    width_nm: float           # N_C A0 / length_nm, A0 one carbon's area at its own bond
    axis_mismatch_deg: float  # the angle between its longest direction and angle_deg

    @property
    def n_carbon(self) -> int:
        return int((self.symbols == "C").sum())

    @property
    def edges(self) -> str:
        return "hydrogen" if (self.symbols == "H").any() else "bare"


def checked_ribbon(atoms) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, 3) Angstrom, symbols (n,)) of a supplied ribbon, carbons first; AtomisticSetupError (one line)
    if it is not an ase.Atoms of C and H atoms with at least one carbon, in a plane z = const."""
    if not isinstance(atoms, Atoms):
        raise AtomisticSetupError(f"{type(atoms).__name__} given: must be an ase.Atoms (or a file ase.io.read reads)")
    symbols = np.array(atoms.get_chemical_symbols())
    other = sorted(set(symbols.tolist()) - set(ELEMENTS))
    if other:
        raise AtomisticSetupError(f"it holds {', '.join(other)}: allowed elements {', '.join(ELEMENTS)}")
    if not (symbols == "C").any():
        raise AtomisticSetupError("it holds no carbon: a ribbon is C atoms (H only on its edges)")
    pos = np.asarray(atoms.positions, float)
    spread_nm = float(np.ptp(pos[:, 2])) / ANGSTROM_PER_NM
    if spread_nm > FLAT_TOLERANCE_NM:
        raise AtomisticSetupError(f"it is not flat: its atoms span {spread_nm:.3g} nm in z; allowed: one plane "
                                  f"z = const to {FLAT_TOLERANCE_NM} nm (the ribbon in the x-y plane)")
    order = np.argsort(symbols != "C", kind="stable")
    return pos[order], symbols[order]


def _lattice_angle_deg(xy_c: np.ndarray) -> tuple[float, float]:
    """(the direction of the carbons' C-C bonds modulo 60 deg, in (-30, 30]; the median bond, Angstrom)."""
    if len(xy_c) < 2:
        raise AtomisticSetupError("it holds one carbon: no ribbon")
    tree = cKDTree(xy_c)
    bond = float(np.median(tree.query(xy_c, k=2)[0][:, 1]))
    pairs = tree.query_pairs(1.2 * bond, output_type="ndarray")
    v = xy_c[pairs[:, 1]] - xy_c[pairs[:, 0]]
    order = np.exp(6j * np.arctan2(v[:, 1], v[:, 0])).mean()
    if abs(order) < 0.9:
        raise AtomisticSetupError(f"its C-C bonds are not those of one graphene lattice (sixfold order "
                                  f"{abs(order):.2f}, a graphene lattice has 1)")
    return math.degrees(np.angle(order)) / 6.0, bond


def _wrap180(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


def _axis_angle(theta0: float, angle_deg: float | None) -> float:
    """The axis angle of a ribbon whose longest direction is at theta0 once its lattice is aligned: angle_deg when
    given (modulo the lattice's 60 deg), else zigzag (0), armchair (90) or the chiral angle in [0, 60)."""
    if angle_deg is not None:
        return float(angle_deg)
    r = theta0 % 60.0
    if min(r, 60.0 - r) <= AXIS_TOLERANCE_DEG:
        return 0.0
    if abs(r - 30.0) <= AXIS_TOLERANCE_DEG:
        return 90.0
    return r


def place_ribbon(atoms, angle_deg: float | None = None) -> PlacedRibbon:
    """A supplied ribbon checked (:func:`checked_ribbon`) and turned onto the substrate's lattice (module docstring);
    angle_deg: the axis wanted (0 zigzag, 90 armchair), None for the ribbon's own longest direction."""
    pos, symbols = checked_ribbon(atoms)
    xy = pos[:, :2]
    carbon = symbols == "C"
    phi, bond_A = _lattice_angle_deg(xy[carbon])
    # the longest in-plane direction of the carbons, pointing to +x (+y if it is along y)
    c = xy[carbon] - xy[carbon].mean(axis=0)
    w, vec = np.linalg.eigh(c.T @ c)
    e = vec[:, np.argmax(w)]
    if e[0] < -1e-9 or (abs(e[0]) <= 1e-9 and e[1] < 0):
        e = -e
    theta_e = math.degrees(math.atan2(e[1], e[0]))
    # the paper frame's bonds are at 90 deg = 30 (mod 60): the smallest turn onto them, then whole 60 deg turns
    # (lattice symmetries) that bring the longest direction nearest to the axis
    delta0 = _wrap180(30.0 - phi) % 60.0
    delta0 = delta0 - 60.0 if delta0 > 30.0 else delta0
    target = _axis_angle(theta_e + delta0, angle_deg)
    k = min(range(6), key=lambda j: abs(_wrap180(theta_e + delta0 + 60.0 * j - target)))
    delta = delta0 + 60.0 * k
    mismatch = _wrap180(theta_e + delta - target)
    if abs(mismatch) > AXIS_TOLERANCE_DEG:
        raise AtomisticSetupError(f"its longest in-plane direction is {abs(mismatch):.3g} deg from the axis at "
                                  f"{target:g} deg (from its zigzag direction); allowed: within "
                                  f"{AXIS_TOLERANCE_DEG:g} deg")
    cr, sr = math.cos(math.radians(delta)), math.sin(math.radians(delta))
    xy_p = xy @ np.array([[cr, sr], [-sr, cr]])
    es = ribbon_rotation(target)[0, :2]
    s = np.sort(xy_p[carbon] @ es)
    levels = s[np.concatenate([[True], np.diff(s) > 0.05])]     # distinct axial rows, 0.005 nm apart at least
    spacing = float(np.diff(levels).mean()) if len(levels) > 1 else 0.0
    length_A = float(s[-1] - s[0]) + spacing
    if length_A <= 0:
        raise AtomisticSetupError("its carbons have no extent along the axis: no ribbon")
    area_A2 = 3.0 * math.sqrt(3.0) / 4.0 * bond_A ** 2
    return PlacedRibbon(xy_A=xy_p, dz_A=pos[:, 2] - pos[:, 2].mean(), symbols=symbols, angle_deg=float(target),
                        rotation_deg=float(delta), bond_nm=bond_A / ANGSTROM_PER_NM,
                        length_nm=length_A / ANGSTROM_PER_NM,
                        width_nm=int(carbon.sum()) * area_A2 / length_A / ANGSTROM_PER_NM,
                        axis_mismatch_deg=float(mismatch))


def _reduced(t: np.ndarray, a: float) -> np.ndarray:
    """(n, 2) in-plane vectors t (Angstrom) reduced modulo the substrate's Bravais lattice to the shortest."""
    cell = lattice.lattice_vectors_A(a)                 # rows a1, a2
    f = np.linalg.solve(cell.T, np.atleast_2d(t).T).T
    base = (f - np.round(f)) @ cell
    shifts = np.array([[i, j] for i in (-1, 0, 1) for j in (-1, 0, 1)], float) @ cell
    cand = base[:, None, :] + shifts[None, :, :]
    return cand[np.arange(len(base)), np.argmin(np.linalg.norm(cand, axis=2), axis=1)]


def find_registry(xy_c_A: np.ndarray, bond_nm: float = BOND_NM) -> tuple[str, list[float], float]:
    """(the stacking carbons xy_c_A (paper frame, Angstrom, lattice aligned) sit in over the builder's substrate, or
    "other"; the rigid offset of their lattice from the AB ribbon layer, nm, shortest modulo the lattice -- shifting
    the ribbon by minus it puts it in AB; the largest deviation of one carbon from that rigid offset, nm).

    Each carbon's sublattice is read from one of its bonds: the aligned lattice has sites A with neighbours at
    (0, a) and (+-sqrt(3) a / 2, -a / 2) and sites B = A + (0, a); the AB ribbon layer's A sites are at
    (0, -a) + the Bravais lattice (atomistic.builder's docstring)."""
    a = bond_nm * ANGSTROM_PER_NM
    tree = cKDTree(xy_c_A)
    d, j = tree.query(xy_c_A, k=2)
    vy = xy_c_A[j[:, 1], 1] - xy_c_A[:, 1]
    is_a = (vy > 0.75 * a) | ((vy < -0.25 * a) & (vy > -0.75 * a))
    q = xy_c_A - np.where(is_a, 0.0, a)[:, None] * np.array([0.0, 1.0])
    t_each = _reduced(q - np.array([0.0, -a]), a)
    cell = lattice.lattice_vectors_A(a)
    f = np.linalg.solve(cell.T, t_each.T).T
    t = _reduced(np.angle(np.exp(2j * np.pi * f).mean(axis=0)) / (2 * np.pi) @ cell, a)[0]
    spread = float(np.linalg.norm(_reduced(t_each - t, a), axis=1).max())
    found = "other"
    ab = np.array(lattice.stacking_shift_A("AB", a))
    for name in ("AB", "BA", "AA", "SP"):
        gap = _reduced(t - (np.array(lattice.stacking_shift_A(name, a)) - ab), a)[0]
        if np.linalg.norm(gap) + spread <= REGISTRY_TOLERANCE_BONDS * a:
            found = name
            break
    return found, [float(v) for v in t / ANGSTROM_PER_NM], spread / ANGSTROM_PER_NM


def _system_of_structure(spec: Mapping) -> System:
    """The System of a supplied ribbon (spec["structure"], an ase.Atoms) on the builder's substrate."""
    placed = place_ribbon(spec["structure"], spec.get("angle_deg"))
    bond_nm = float(spec.get("bond_nm", BOND_NM))
    grip_nm, cutoff_nm = float(spec.get("grip_nm", 0.5)), float(spec.get("cutoff_nm", 1.6))
    margin_nm = float(spec.get("margin_nm", 0.2))
    travel = tuple(float(v) for v in spec.get("travel_nm", (0.0, 0.0, 0.0)))
    if 2 * grip_nm > placed.length_nm:
        raise AtomisticSetupError(f"grip_nm = {grip_nm!r}: must be <= half the ribbon length "
                                  f"({placed.length_nm / 2:.4g} nm)")
    carbon = placed.symbols == "C"
    rib, hyd = placed.xy_A[carbon], placed.xy_A[~carbon]
    h_parent = cKDTree(rib).query(hyd)[1] if len(hyd) else np.zeros(0, dtype=int)
    registry, offset_nm, max_nm = find_registry(rib, bond_nm)
    a = bond_nm * ANGSTROM_PER_NM
    R = ribbon_rotation(placed.angle_deg)[:2, :2]
    grow_s = (cutoff_nm + margin_nm + travel[0]) * ANGSTROM_PER_NM
    grow_t = (cutoff_nm + margin_nm + travel[1]) * ANGSTROM_PER_NM
    sub, periodic_nm = substrate_sites(placed.xy_A, R, a, grow_s, grow_t, placed.angle_deg,
                                       bool(spec.get("periodic", False)))
    system = assemble_system(rib, hyd, h_parent, sub, angle_deg=placed.angle_deg,
                             spacing_nm=float(spec.get("spacing_nm", KC_AB_SPACING_NM)), bond_nm=bond_nm,
                             length_nm=placed.length_nm, width_nm=placed.width_nm, edges=placed.edges,
                             registry=registry, travel_nm=travel, grip_nm=grip_nm, periodic_nm=periodic_nm,
                             dz_A=placed.dz_A)
    info = {**system.info, "structure": "supplied", "structure_rotation_deg": placed.rotation_deg,
            "structure_bond_nm": placed.bond_nm, "structure_axis_mismatch_deg": placed.axis_mismatch_deg,
            "registry_offset_nm": offset_nm, "registry_spread_nm": max_nm}
    return replace(system, info=info)


def build(spec: Mapping) -> Atoms:
    """The ribbon on its substrate as an ase.Atoms (module docstring).

    spec: :func:`atomistic.builder.build_system`'s keywords (length_nm, width_nm, angle_deg, edges, spacing_nm,
    bond_nm, grip_nm, cutoff_nm, travel_nm, margin_nm, registry, periodic), or ``structure`` (the ase.Atoms of a
    user's ribbon) with the substrate's keywords and, optionally, angle_deg (length, width, edges and registry are
    then the structure's).
    """
    spec = dict(spec)
    unknown = [k for k in spec if k not in (*_BUILD_KEYS, "structure")]
    if unknown:
        raise AtomisticSetupError(f"unknown build key {unknown[0]!r}; allowed: {', '.join(_BUILD_KEYS)}, structure")
    if spec.get("structure") is not None:
        return to_atoms(_system_of_structure(spec))
    if "length_nm" not in spec or "width_nm" not in spec:
        raise AtomisticSetupError("build needs length_nm and width_nm (or a structure)")
    spec.pop("structure", None)
    return to_atoms(build_system(spec.pop("length_nm"), spec.pop("width_nm"), **spec))
