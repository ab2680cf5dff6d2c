"""Geometry: a graphene nanoribbon lying flat on a rigid graphene substrate.

Frame (the paper's, Sec. 2.1 and Fig. 1): x along a zigzag direction of the
substrate lattice, y along an armchair direction, z normal; the substrate is the
plane z = 0.  With bond length a the substrate lattice is spanned by
a1 = (sqrt(3) a, 0) and a2 = (sqrt(3) a / 2, 3 a / 2) with basis sites (0, 0) and
(0, a) -- so the C-C bonds along y make the zigzag chains run along x.  ASE's
``graphene_nanoribbon`` would put the ribbon in the x-z plane along z; we build
the lattice ourselves so that this module owns (and its tests check) the frame.

Stacking convention (shared with the continuum's Eq. (3)): in the substrate frame the
displacement u is measured from AB and the AA stacking is at u = (0, +a), so the ribbon
layer of the AB start is the substrate lattice shifted by (0, -a) from AA; the other
Bernal minimum BA is the shift (0, +a).  A +y pull of an armchair ribbon then passes
AB -> AA (a) -> BA (2a) -> SP (2.5a) -> AB (3a), the sequence of the paper's Fig. 6.  In
both minima half of the ribbon's atoms sit over substrate atoms and half over hexagon
centres.  The start stacking of a ribbon whose axis is at theta from x is AB when
sin(3 theta) <= 1e-9 and BA otherwise (``gnrvdw.stacking.start_stacking``): the landscape is C3v, not
C6, so a 60 degree rotation of the axis maps AB to BA -- with this rule the armchair
axes 30, 90 and 150 deg all reach AA a distance a along +axial, and the zigzag axes 0, 60
and 120 deg see the same (mirror-symmetric) path.  The continuum implements the same
rule by evaluating its landscape at theta + 180 deg where sin(3 theta) > 0.  AA
(shift 0) is available for tests.

The ribbon frame (LAMMPS runs in it, see :func:`ribbon_rotation`): axial e_s at
``angle_deg`` from x (0 zigzag, 90 armchair), lateral e_t = e_z x e_s, normal z.
Reference axial coordinate s runs from 0 at the tail to ~L at the pulled end.

Units: nm at the public edges (``*_nm``); ASE and LAMMPS files are in Angstrom.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ase import Atoms
from ase.io import write
from scipy.spatial import cKDTree

from gnrvdw.constants import BOND_NM, CH_BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM
from gnrvdw.stacking import start_stacking

import gnrvdw.atomistic.lattice as lattice
from .errors import AtomisticSetupError

#: Equilibrium spacing of an infinite AB bilayer with CC.KC-full, cutoff 1.6 nm, taper on (the defaults),
#: rigid layers at a = 0.142 nm: the minimum of E(d), found by
#: ``quasistatic.spacing.kc_equilibrium_spacing_nm()`` (a test recomputes it).  The KC parameter
#: z0 = 0.334 nm is not the minimum: the exp-repulsion plus the -A (r/z0)^-6 tail
#: summed over the plane put it a little higher.
KC_AB_SPACING_NM = 0.337770
#: The same minimum for every (interlayer file, cutoff nm, taper) whose value is kept here (a test recomputes
#: each); other options are scanned on first use.
KC_AB_SPACINGS_NM = {("CC.KC-full", 1.6, True): KC_AB_SPACING_NM, ("CH_taper.KC", 1.6, True): 0.339370}
#: the stackings a ribbon can start in (their shifts from AA: :data:`atomistic.lattice.STACKING_SHIFTS_BONDS`)
RIBBON_STACKINGS = ("AA", "AB", "BA")
MOL_RIBBON, MOL_SUBSTRATE = 1, 2
#: LAMMPS atom types: ribbon C, ribbon H, substrate C (always all three so pair_coeff maps are fixed)
TYPE_C, TYPE_H, TYPE_SUB = 1, 2, 3
MASSES = {TYPE_C: 12.011, TYPE_H: 1.008, TYPE_SUB: 12.011}


def ribbon_rotation(angle_deg: float) -> np.ndarray:
    """(3, 3) rotation R with rows (e_s, e_t, e_z): r_ribbon = R @ r_paper."""
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def honeycomb(xlo: float, xhi: float, ylo: float, yhi: float, bond: float, shift_y: float = 0.0) -> np.ndarray:
    """(n, 2) sites of this module's substrate lattice (an atom at the origin, zigzag along x), shifted by
    (0, shift_y), with xlo <= x < xhi, ylo <= y < yhi (Angstrom, or any unit of ``bond``).

    The substrate lattice is :mod:`atomistic.lattice`'s reference lattice (a hexagon centre at the origin)
    translated by the AB shift (0, -a); box edges that are whole cells from the origin give an exactly
    periodic sheet.
    """
    return lattice.rect_points_A(xlo, xhi, ylo, yhi, bond, (0.0, shift_y - bond))


def _prune_dangling(xy: np.ndarray, bond: float) -> np.ndarray:
    """Drop atoms with fewer than two C neighbours, repeatedly (cut edges leave such 'Klein' atoms)."""
    keep = np.ones(len(xy), bool)
    while True:
        idx = np.flatnonzero(keep)
        tree = cKDTree(xy[idx])
        counts = np.array([len(n) - 1 for n in tree.query_ball_point(xy[idx], 1.1 * bond)])
        bad = counts < 2
        if not bad.any():
            return keep
        keep[idx[bad]] = False


def _edge_hydrogens(xy: np.ndarray, bond: float, ch: float) -> tuple[np.ndarray, np.ndarray]:
    """((m, 2) H positions, (m,) index of each one's carbon): one H on every two-coordinated C, along the
    outward bisector."""
    tree = cKDTree(xy)
    out, parent = [], []
    for i, nbrs in enumerate(tree.query_ball_point(xy, 1.1 * bond)):
        nbrs = [j for j in nbrs if j != i]
        if len(nbrs) == 2:
            d = 2 * xy[i] - xy[nbrs[0]] - xy[nbrs[1]]
            out.append(xy[i] + ch * d / np.linalg.norm(d))
            parent.append(i)
    return np.array(out).reshape(-1, 2), np.array(parent, dtype=int)


def _ribbon_sites(L, w, es, et, R, a, c=0.0) -> np.ndarray:
    """(n, 2) sites of the AA-stacked ribbon layer in the window -L/2 <= s < L/2, c - w/2 <= t < c + w/2
    around the hexagon centre (0, -a), dangling atoms pruned.

    Why a hexagon centre: a 60 degree rotation about it maps the lattice onto itself, so the ribbons cut at
    theta and theta +- 60 deg are congruent -- with :func:`start_stacking` the 30 and 90 deg (armchair)
    ribbons are the same ribbon on the same landscape, not two ribbons with different edges.
    """
    off = 1e-3 * a  # keeps lattice sites off the window edges (no ties)
    h = np.array([0.0, -a])
    corners = h + np.array([[s, t] for s in (-L / 2, L / 2) for t in (c - w / 2, c + w / 2)]) @ R
    sites = honeycomb(corners[:, 0].min() - 2 * a, corners[:, 0].max() + 2 * a, corners[:, 1].min() - 2 * a,
                      corners[:, 1].max() + 2 * a, a)
    s_, t_ = (sites - h) @ es, (sites - h) @ et
    rib = sites[(s_ >= -L / 2 + off) & (s_ < L / 2 + off) & (t_ >= c - w / 2 + off) & (t_ < c + w / 2 + off)]
    if len(rib) == 0:
        return rib
    return rib[_prune_dangling(rib, a)]


@dataclass(frozen=True)
class System:
    """Ribbon + substrate, positions in the paper frame.

    positions_nm: (n, 3); symbols: (n,) 'C'/'H'; mol_id: (n,) 1 ribbon, 2 substrate;
    s_nm: (n,) reference axial coordinate (0 = tail C, NaN on the substrate);
    ribbon, substrate, grip, tail, midline: (n,) bool masks; periodic_nm: in-plane box lengths
    (paper frame) of a periodic substrate, or None for the trimmed one.
    """

    positions_nm: np.ndarray
    symbols: np.ndarray
    mol_id: np.ndarray
    s_nm: np.ndarray
    grip: np.ndarray
    tail: np.ndarray
    angle_deg: float
    spacing_nm: float
    bond_nm: float
    length_nm: float
    width_nm: float
    edges: str
    registry: str
    travel_nm: tuple[float, float, float]
    periodic_nm: tuple[float, float] | None = None
    info: dict = field(default_factory=dict)
    midline: np.ndarray | None = None      # (n,) bool: the carbons whose lateral motion 'lateral = fixed' holds

    @property
    def ribbon(self) -> np.ndarray:
        return self.mol_id == MOL_RIBBON

    @property
    def substrate(self) -> np.ndarray:
        return self.mol_id == MOL_SUBSTRATE

    @property
    def types(self) -> np.ndarray:
        t = np.full(len(self.symbols), TYPE_SUB)
        t[self.ribbon & (self.symbols == "C")] = TYPE_C
        t[self.ribbon & (self.symbols == "H")] = TYPE_H
        return t

    def ribbon_frame_nm(self) -> np.ndarray:
        """(n, 3) positions in the ribbon frame (axial, lateral, normal)."""
        return self.positions_nm @ ribbon_rotation(self.angle_deg).T

    def groups(self) -> dict:
        """1-based atom IDs (as in the data file) of the ribbon, substrate, grip and tail groups."""
        ids = np.arange(1, len(self.symbols) + 1)
        masks = [("ribbon", self.ribbon), ("substrate", self.substrate), ("grip", self.grip), ("tail", self.tail)]
        if self.midline is not None:
            masks.append(("midline", self.midline))
        return {name: ids[mask].tolist() for name, mask in masks}

    def summary(self) -> dict:
        r = self.ribbon
        return {"n_atoms": int(len(self.symbols)), "n_ribbon": int(r.sum()),
                "n_ribbon_C": int((r & (self.symbols == "C")).sum()), "n_ribbon_H": int((r & (self.symbols == "H")).sum()),
                "n_substrate": int(self.substrate.sum()), "n_grip": int(self.grip.sum()), "n_tail": int(self.tail.sum()),
                "n_midline": int(self.midline.sum()) if self.midline is not None else 0,
                "angle_deg": self.angle_deg, "spacing_nm": self.spacing_nm, "bond_nm": self.bond_nm,
                "length_nm": self.length_nm, "width_nm": self.width_nm, "edges": self.edges,
                "registry": self.registry, "periodic_nm": self.periodic_nm, **self.info}


def substrate_sites(rib_all: np.ndarray, R: np.ndarray, a: float, grow_s: float, grow_t: float, angle_deg: float,
                     periodic: bool) -> tuple[np.ndarray, tuple[float, float] | None]:
    """(substrate sites (n, 2) Angstrom, paper frame; the periodic box nm or None) for the ribbon's atoms rib_all:
    the lattice under the ribbon's footprint grown by grow_s / grow_t (Angstrom) along s / t, or with periodic a
    whole, even number of cells in each direction that leaves that much room between ribbon images."""
    es, et = R[0], R[1]
    rs, rt = rib_all @ es, rib_all @ et
    if periodic:
        if angle_deg % 90.0 != 0.0:
            raise AtomisticSetupError(f"a periodic substrate needs a zigzag or armchair ribbon, not angle {angle_deg}")
        cx, cy = math.sqrt(3.0) * a, 3.0 * a
        # paper-frame extents of the ribbon + room for the cutoff on each side; whole, even cell counts
        span_x = np.ptp(rib_all[:, 0]) + 2 * max(grow_s, grow_t)
        span_y = np.ptp(rib_all[:, 1]) + 2 * max(grow_s, grow_t)
        nx, ny = 2 * math.ceil(span_x / cx / 2), 2 * math.ceil(span_y / cy / 2)
        Lx, Ly = nx * cx, ny * cy
        sub = honeycomb(-Lx / 2, Lx / 2, -Ly / 2, Ly / 2, a, 0.0)
        if np.abs(rib_all[:, 0]).max() >= Lx / 2 or np.abs(rib_all[:, 1]).max() >= Ly / 2:
            raise AtomisticSetupError("the ribbon does not fit the periodic box")  # cannot happen
        return sub, (Lx / ANGSTROM_PER_NM, Ly / ANGSTROM_PER_NM)
    lo_s, hi_s, lo_t, hi_t = rs.min() - grow_s, rs.max() + grow_s, rt.min() - grow_t, rt.max() + grow_t
    box = np.array([[s, t] for s in (lo_s, hi_s) for t in (lo_t, hi_t)]) @ R
    sub = honeycomb(box[:, 0].min() - a, box[:, 0].max() + a, box[:, 1].min() - a, box[:, 1].max() + a, a, 0.0)
    ss, st = sub @ es, sub @ et
    return sub[(ss >= lo_s) & (ss <= hi_s) & (st >= lo_t) & (st <= hi_t)], None


def build_system(length_nm: float, width_nm: float, angle_deg: float = 0.0, *, edges: str = "bare",
                 spacing_nm: float = KC_AB_SPACING_NM, bond_nm: float = BOND_NM, grip_nm: float = 0.5,
                 cutoff_nm: float = 1.6, travel_nm: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 margin_nm: float = 0.2, registry: str = "auto", periodic: bool = False) -> System:
    """A ribbon of the given length and width on a substrate (see the module docstring).

    The ribbon is the set of ribbon-layer sites in the window 0 <= s < L, |t| <= b/2
    (ribbon frame), minus atoms left with fewer than two neighbours; its measured
    extent is therefore within one lattice row of L and b.  The substrate covers the
    ribbon's footprint grown by ``cutoff_nm + margin_nm`` plus ``travel_nm`` (axial,
    lateral) on every side -- every substrate atom the KC cutoff can reach over the
    planned travel.  ``periodic=True`` (zigzag/armchair only) instead fills an
    in-plane periodic box that leaves that much room between ribbon images.
    """
    for name, v in (("length_nm", length_nm), ("width_nm", width_nm), ("bond_nm", bond_nm),
                    ("spacing_nm", spacing_nm), ("grip_nm", grip_nm), ("cutoff_nm", cutoff_nm)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise AtomisticSetupError(f"{name} = {v!r}: must be a finite number > 0")
    if edges not in ("bare", "hydrogen"):
        raise AtomisticSetupError(f"edges = {edges!r}: allowed 'bare', 'hydrogen'")
    if registry not in ("auto", *RIBBON_STACKINGS):
        raise AtomisticSetupError(f"registry = {registry!r}: allowed 'auto', 'AB', 'BA', 'AA'")
    if registry == "auto":
        registry = start_stacking(angle_deg)
    a = bond_nm * ANGSTROM_PER_NM
    L, b = length_nm * ANGSTROM_PER_NM, width_nm * ANGSTROM_PER_NM
    if b < 2.0 * a:
        raise AtomisticSetupError(f"width_nm = {width_nm!r}: must be >= {2 * bond_nm:.3f} nm (two C rows)")
    if grip_nm * 2 > length_nm:
        raise AtomisticSetupError(f"grip_nm = {grip_nm!r}: must be <= half the ribbon length ({length_nm / 2:g} nm)")
    R = ribbon_rotation(angle_deg)[:2, :2]
    es, et = R[0], R[1]

    # --- ribbon: a window in (s, t) of the AA lattice (the same atoms for every stacking), then shifted by
    # the stacking's (0, y) offset (module docstring).  The window's width is tuned so that
    # N_C * A_atom / L (the width a continuum sheet of the same atom count and the nominal length has)
    # is nearest to b: a plain |t| <= b/2 cut loses up to a row on each edge.  The width is quantised by
    # rows, so the built ribbon's own effective width (recorded below) differs from b by up to half a row.
    A_atom = 3.0 * math.sqrt(3.0) / 4.0 * a * a
    best = None
    for c in (0.0, 0.5 * a, a, 1.5 * a):      # the window centre: one row step is at most 1.5 a
        for k in range(-24, 25):
            rib_k = _ribbon_sites(L, b + k * 0.05 * a, es, et, R, a, c)
            err = abs(len(rib_k) * A_atom / L - b)
            if best is None or err < best[0] - 1e-9:
                best = (err, rib_k)
    rib = best[1] + np.array(lattice.stacking_shift_A(registry, a))
    if len(rib) < 4:
        raise AtomisticSetupError(f"ribbon {length_nm} x {width_nm} nm at {angle_deg} deg has no connected atoms")
    hyd, h_parent = (_edge_hydrogens(rib, a, CH_BOND_NM * ANGSTROM_PER_NM) if edges == "hydrogen"
                     else (np.zeros((0, 2)), np.zeros(0, dtype=int)))

    grow_s = (cutoff_nm + margin_nm + travel_nm[0]) * ANGSTROM_PER_NM
    grow_t = (cutoff_nm + margin_nm + travel_nm[1]) * ANGSTROM_PER_NM
    sub, periodic_nm = substrate_sites(np.vstack([rib, hyd]), R, a, grow_s, grow_t, angle_deg, periodic)
    return assemble_system(rib, hyd, h_parent, sub, angle_deg=angle_deg, spacing_nm=spacing_nm, bond_nm=bond_nm,
                           length_nm=length_nm, width_nm=width_nm, edges=edges, registry=registry,
                           travel_nm=travel_nm, grip_nm=grip_nm, periodic_nm=periodic_nm)


def assemble_system(rib: np.ndarray, hyd: np.ndarray, h_parent: np.ndarray, sub: np.ndarray, *, angle_deg: float,
                    spacing_nm: float, bond_nm: float, length_nm: float, width_nm: float, edges: str, registry: str,
                    travel_nm, grip_nm: float, periodic_nm=None, dz_A: np.ndarray | None = None) -> System:
    """The System of ribbon carbons rib (n_c, 2), hydrogens hyd (n_h, 2) with their carbons' indices h_parent,
    and substrate sites sub (paper frame, Angstrom): the ribbon at spacing_nm above the substrate (plus dz_A, one
    value a ribbon atom, where a supplied ribbon is not exactly flat), its grip, tail, midline and the lengths
    its carbons represent."""
    a = bond_nm * ANGSTROM_PER_NM
    R = ribbon_rotation(angle_deg)[:2, :2]
    es, et = R[0], R[1]
    A_atom = 3.0 * math.sqrt(3.0) / 4.0 * a * a
    z = spacing_nm * ANGSTROM_PER_NM
    z_rib = np.full(len(rib) + len(hyd), z) if dz_A is None else z + np.asarray(dz_A, float)
    pos = np.vstack([np.column_stack([np.vstack([rib, hyd]), z_rib]),
                     np.column_stack([sub, np.zeros(len(sub))])]) / ANGSTROM_PER_NM
    symbols = np.array(["C"] * len(rib) + ["H"] * len(hyd) + ["C"] * len(sub))
    mol = np.array([MOL_RIBBON] * (len(rib) + len(hyd)) + [MOL_SUBSTRATE] * len(sub))
    s_all = pos[:, :2] @ es
    sC = s_all[: len(rib)]
    s_ref = np.where(mol == MOL_RIBBON, s_all - sC.min(), np.nan)
    smax = sC.max() - sC.min()
    # grip / tail: the carbons within grip_nm of the last / first carbon (1e-6 nm of slack so that a row
    # lying on the boundary does not depend on round-off), and the H atoms of those carbons -- an H follows
    # its carbon, even where a tilted edge bisector puts it across the boundary (chiral ribbons)
    n_c = len(rib)
    idx_h = n_c + np.arange(len(hyd))
    grip, tail = np.zeros(len(pos), bool), np.zeros(len(pos), bool)
    grip[:n_c] = sC - sC.min() >= smax - grip_nm - 1e-6
    tail[:n_c] = sC - sC.min() <= grip_nm + 1e-6
    grip[idx_h], tail[idx_h] = grip[h_parent], tail[h_parent]
    t_all = pos[:len(rib), :2] @ et
    # The midline: one lateral line of carbons next to the ribbon's lateral centre, the carbons with
    # 0 <= t - t_c <= 0.45 a (zigzag: one sub-row of the central chain; armchair: one dimer line).  Holding
    # only their lateral motion fixes the ribbon's lateral rigid motion and in-plane bending, as the
    # continuum's lateral constraint fixes its centreline, and leaves the Poisson contraction and REBO's
    # internal relaxation free: a free-standing ribbon between rigid ends keeps its uniaxial stiffness
    # (zigzag 260.7 N/m free, 260.7 midline held, 283 both sub-rows of the central chain, 348 every atom
    # held; armchair 236.4, 236.7, 242.4, 262.4).
    t_c = 0.5 * (t_all.min() + t_all.max())
    t_rib = np.full(len(pos), np.nan)
    t_rib[:len(rib)] = t_all
    with np.errstate(invalid="ignore"):
        midline = (t_rib >= t_c - 1e-9 * a) & (t_rib <= t_c + 0.45 * a / ANGSTROM_PER_NM)
        if not midline[:n_c].any():
            # an even number of zigzag chains puts the centre between two chains, more than 0.45 a from either
            # sub-row: hold the carbons of the lateral line nearest to the centre instead
            t_near = t_rib[:n_c][np.argmin(np.abs(t_rib[:n_c] - t_c))]
            midline = np.abs(t_rib - t_near) <= 1e-6 * a / ANGSTROM_PER_NM
    # The length the carbons represent: their axial extent plus one mean spacing of their distinct axial
    # positions (each atom owns half a gap on either side).  Zigzag: sqrt(3) a / 2 = 0.123 nm (uniform);
    # armchair: 3a / 4 = 0.107 nm (gaps a and a/2 alternate; where the window cuts the period the true end
    # gap is a or a/2, so this is good to ~a/8 of L); chiral: the positions are dense and the spacing ~L/N_C.
    # The effective width N_C A0 / L_built (A0 = 3 sqrt(3) a^2 / 4, one carbon's area) is the width of the
    # continuum sheet with the same carbon count over the same length: what a matched continuum run uses.
    levels = np.unique(np.round(sC - sC.min(), 9))
    spacing = float(np.diff(levels).mean()) if len(levels) > 1 else 0.0
    sg = s_ref[grip & (symbols == "C")]
    info = {"extent_s_nm": float(smax), "extent_t_nm": float(np.ptp(t_all)),
            "axial_spacing_nm": spacing, "built_length_nm": float(smax + spacing),
            "effective_width_nm": float(len(rib) * A_atom / ANGSTROM_PER_NM ** 2 / (smax + spacing)),
            "grip_length_nm": float(np.ptp(sg) + spacing)}
    return System(positions_nm=pos, symbols=symbols, mol_id=mol, s_nm=s_ref, grip=grip, tail=tail,
                  angle_deg=float(angle_deg), spacing_nm=float(spacing_nm), bond_nm=float(bond_nm),
                  length_nm=float(length_nm), width_nm=float(width_nm), edges=edges, registry=registry,
                  travel_nm=tuple(float(v) for v in travel_nm), periodic_nm=periodic_nm, info=info, midline=midline)


def registry_distances_nm(system: System) -> np.ndarray:
    """(n_ribbon_C,) in-plane distance from each ribbon C to its nearest substrate atom.

    AB: half ~0 (over an atom), half ~a (over a hexagon centre, which is a from its six atoms).
    """
    sub = system.positions_nm[system.substrate, :2]
    ribC = system.positions_nm[system.ribbon & (system.symbols == "C"), :2]
    return cKDTree(sub).query(ribC)[0]


def shift_ribbon(system: System, delta_nm) -> System:
    """A copy with the ribbon translated by delta_nm (3,), paper frame (rigid scans in tests)."""
    pos = system.positions_nm.copy()
    pos[system.ribbon] += np.asarray(delta_nm, float)
    return System(**{**system.__dict__, "positions_nm": pos})


# --- writers ---------------------------------------------------------------------------

def lammps_box_A(system: System) -> tuple[np.ndarray, str]:
    """((3, 2) box bounds in Angstrom, ribbon frame; boundary string) for the data file.

    Non-periodic boxes are fixed ('f'): atoms leaving them are lost and LAMMPS stops,
    which is what we want for a ribbon that flies off.  The box leaves room for the
    planned travel (axial, lateral, normal) plus 1 nm.
    """
    x = system.ribbon_frame_nm() * ANGSTROM_PER_NM
    pad = 1.0 * ANGSTROM_PER_NM
    ta, tl, tn = (v * ANGSTROM_PER_NM for v in system.travel_nm)
    lo = x.min(axis=0) - np.array([ta + pad, tl + pad, pad])
    hi = x.max(axis=0) + np.array([ta + pad, tl + pad, tn + pad])
    if system.periodic_nm is None:
        return np.column_stack([lo, hi]), "f f f"
    Lx, Ly = (v * ANGSTROM_PER_NM for v in system.periodic_nm)
    if system.angle_deg % 180.0 == 0.0:
        sx, sy = (Lx, Ly)
    else:
        sx, sy = (Ly, Lx)
    bounds = np.array([[-sx / 2, sx / 2], [-sy / 2, sy / 2], [lo[2], hi[2]]])
    return bounds, "p p f"


def write_lammps_data(system: System, path: str | Path) -> Path:
    """LAMMPS data file, atom_style full, in the ribbon frame (Angstrom): what the runs read.

    Columns: id mol type q x y z.  Types 1 ribbon C, 2 ribbon H, 3 substrate C;
    molecule 1 ribbon, 2 substrate (kolmogorov/crespi/full acts between molecules).
    """
    path = Path(path)
    x = system.ribbon_frame_nm() * ANGSTROM_PER_NM
    bounds, boundary = lammps_box_A(system)
    if system.periodic_nm is not None:
        # wrap the in-plane coordinates into the box (a rotated periodic sheet may start outside)
        for d in range(2):
            span = bounds[d, 1] - bounds[d, 0]
            x[:, d] = bounds[d, 0] + np.mod(x[:, d] - bounds[d, 0], span)
    types = system.types
    lines = [f"gnrvdw GNR on graphene, ribbon frame (x axial at {system.angle_deg:g} deg from zigzag), "
             f"boundary {boundary}, Angstrom", "",
             f"{len(x)} atoms", "3 atom types", "",
             f"{bounds[0, 0]:.10f} {bounds[0, 1]:.10f} xlo xhi",
             f"{bounds[1, 0]:.10f} {bounds[1, 1]:.10f} ylo yhi",
             f"{bounds[2, 0]:.10f} {bounds[2, 1]:.10f} zlo zhi", "", "Masses", ""]
    lines += [f"{t} {m}" for t, m in MASSES.items()]
    lines += ["", "Atoms # full", ""]
    lines += [f"{i + 1} {system.mol_id[i]} {types[i]} 0.0 {x[i, 0]:.10f} {x[i, 1]:.10f} {x[i, 2]:.10f}"
              for i in range(len(x))]
    path.write_text("\n".join(lines) + "\n")
    return path


def to_ase(system: System):
    """An ase.Atoms in the paper frame (Angstrom) with per-atom arrays mol_id, ribbon, grip, tail, s_nm."""
    atoms = Atoms(symbols=list(system.symbols), positions=system.positions_nm * ANGSTROM_PER_NM)
    if system.periodic_nm is not None:
        atoms.cell = [system.periodic_nm[0] * ANGSTROM_PER_NM, system.periodic_nm[1] * ANGSTROM_PER_NM, 0.0]
        atoms.pbc = [True, True, False]
    atoms.new_array("mol_id", system.mol_id.astype(int))
    for name in ("grip", "tail"):
        atoms.new_array(name, getattr(system, name).astype(int))
    atoms.new_array("ribbon", system.ribbon.astype(int))
    atoms.new_array("s_nm", np.nan_to_num(system.s_nm, nan=-1.0))
    atoms.info.update({"frame": "paper: x zigzag, y armchair, z normal (Angstrom)",
                       **{k: v for k, v in system.summary().items() if v is not None}})
    return atoms


def write_extxyz(system: System, path: str | Path) -> Path:
    path = Path(path)
    write(path, to_ase(system), format="extxyz")
    return path


def write_groups(system: System, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps({**system.groups(), "summary": system.summary()}) + "\n")
    return path
