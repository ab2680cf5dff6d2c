"""Edge references: the interface energy of a ribbon that is periodic along its axis, so only its two long edges differ
from the bulk.

A zigzag (axis x) or armchair (axis y) ribbon of width b on a rigid periodic substrate, in a box periodic in both
in-plane directions: along the axis the ribbon is a whole number of lattice cells long and joins its own image (no
ends), across it a vacuum gap of cutoff + margin separates it from its image.  The ribbon starts in AB stacking (the
substrate lattice shifted by (0, -a) from AA, :mod:`atomistic.build`'s convention) at a given spacing.  The same box
with the ribbon layer filling the whole lateral period (``width_nm=None``) is the edge-free sheet of the same atoms per
length, the bulk reference.

Potentials as the MD scenes run them (:mod:`atomistic.quasistatic.interactions` ``Interactions`` defaults): REBO (CH.rebo) inside
the ribbon, ``kolmogorov/crespi/full`` (CC.KC-full, 16 A, taper on) between ribbon carbons and substrate, edge H atoms
in REBO only.  The substrate is rigid (no intralayer style, never moved).

:class:`EdgeJob` holds one LAMMPS instance: :meth:`EdgeJob.relax` minimises the ribbon (in-plane and height, the
substrate fixed), :meth:`EdgeJob.kc_energy_eV` gives the interlayer energy with the ribbon rigidly translated from its
current (built or relaxed) shape, :meth:`EdgeJob.ribbon_axial_force_eV_per_A` the axial force the periodic box holds
on the ribbon.  Lengths at the public edges in nm (the LAMMPS side in Angstrom).  Imports no sibling package.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from gnrvdw.constants import CH_BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM as NM

from .builder import MASSES, MOL_RIBBON, MOL_SUBSTRATE, TYPE_C, TYPE_H, TYPE_SUB, honeycomb
from .lammps_loader import potential_file
from .session import LammpsSession, kc_pair_style

SQRT3 = math.sqrt(3.0)
#: default number of axial lattice cells: zigzag sqrt3 a = 0.246 nm, armchair 3 a = 0.426 nm per cell; ~2 nm each,
#: longer than the KC cutoff so that a ribbon atom meets each of its images at most once within it
AXIAL_CELLS = {0: 8, 90: 5}


def _periodic_neighbours(xy, box, r):
    return cKDTree(np.mod(xy, box), boxsize=box).query_ball_point(np.mod(xy, box), r)


def edge_geometry(width_nm: float | None, angle_deg: int, *, bond_nm: float = 0.142, spacing_nm: float = 0.33777,
                  cutoff_nm: float = 1.6, margin_nm: float = 0.4, axial_cells: int | None = None,
                  hydrogen: bool = True, centre_bonds: float = 0.0) -> dict:
    """The periodic ribbon and substrate (Angstrom): dict with positions, types, mol, box, and what the ribbon is.

    width_nm : the lateral window of the ribbon's sites (None: the whole lateral period, an edge-free sheet);
    angle_deg : 0 (zigzag, axis x) or 90 (armchair, axis y); centre_bonds : the window's lateral centre in bonds
    (choosing which sublattice rows the edges cut).  Dangling atoms (fewer than two C neighbours) are pruned; every
    remaining two-coordinated carbon gets one H along its outward bisector when ``hydrogen``.
    """
    if angle_deg not in (0, 90):
        raise ValueError(f"angle_deg = {angle_deg!r}: allowed 0 (zigzag), 90 (armchair)")
    a = bond_nm * NM
    ax = 0 if angle_deg == 0 else 1               # the axis' paper-frame component
    cell = (SQRT3 * a, 3.0 * a)                    # rectangular cell (x, y)
    n_ax = axial_cells or AXIAL_CELLS[angle_deg]
    L_ax = n_ax * cell[ax]
    lat_cell = cell[1 - ax]
    room = 2.0 * (cutoff_nm + margin_nm) * NM
    if width_nm is None:
        n_lat = 2 * math.ceil(2.0 * NM / lat_cell / 2)
    else:
        n_lat = 2 * math.ceil((width_nm * NM + room) / lat_cell / 2)
    box = np.zeros(2)
    box[ax], box[1 - ax] = L_ax, n_lat * lat_cell
    sub = honeycomb(0.0, box[0], 0.0, box[1], a, 0.0)
    rib = np.mod(sub + np.array([0.0, -a]), box)    # AB: the substrate lattice shifted by (0, -a) from AA
    if width_nm is not None:
        t = rib[:, 1 - ax]
        c = 0.5 * box[1 - ax] + centre_bonds * a
        off = 1e-3 * a
        rib = rib[(t >= c - 0.5 * width_nm * NM + off) & (t < c + 0.5 * width_nm * NM + off)]
        keep = np.ones(len(rib), bool)
        while True:                                # prune atoms left with < 2 C neighbours (periodic along the axis)
            idx = np.flatnonzero(keep)
            cnt = np.array([len(n) - 1 for n in _periodic_neighbours(rib[idx], box, 1.1 * a)])
            if (cnt >= 2).all():
                break
            keep[idx[cnt < 2]] = False
        rib = rib[keep]
    hyd = np.zeros((0, 2))
    if hydrogen and width_nm is not None:
        out = []
        for i, nb in enumerate(_periodic_neighbours(rib, box, 1.1 * a)):
            nb = [j for j in nb if j != i]
            if len(nb) == 2:
                d = np.zeros(2)
                for j in nb:
                    dj = rib[j] - rib[i]
                    d -= dj - box * np.round(dj / box)
                out.append(rib[i] + CH_BOND_NM * NM * d / np.linalg.norm(d))
        hyd = np.array(out).reshape(-1, 2)
    z = spacing_nm * NM
    pos = np.vstack([np.column_stack([rib, np.full(len(rib), z)]), np.column_stack([hyd, np.full(len(hyd), z)]),
                     np.column_stack([sub, np.zeros(len(sub))])])
    types = np.array([TYPE_C] * len(rib) + [TYPE_H] * len(hyd) + [TYPE_SUB] * len(sub))
    mol = np.where(types == TYPE_SUB, MOL_SUBSTRATE, MOL_RIBBON)
    a0 = 3.0 * SQRT3 / 4.0 * a * a
    return {"positions_A": pos, "types": types, "mol": mol, "box_A": box, "axis": ax, "axial_length_A": L_ax,
            "n_carbon": len(rib), "n_hydrogen": len(hyd), "n_substrate": len(sub),
            "effective_width_nm": len(rib) * a0 / L_ax / NM, "angle_deg": angle_deg, "bond_A": a}


class EdgeJob(LammpsSession):
    """One LAMMPS instance holding an :func:`edge_geometry` (REBO in the ribbon, KC-full to the rigid substrate)."""

    def __init__(self, geom: dict, *, kc_file: str = "CC.KC-full", cutoff_nm: float = 1.6, taper: bool = True,
                 rebo_file: str = "CH.rebo"):
        super().__init__()
        self.geom = geom
        pos, types = geom["positions_A"], geom["types"]
        box = geom["box_A"]
        zmax = float(pos[:, 2].max())
        has_h = geom["n_hydrogen"] > 0
        h = "H" if has_h else "C"
        try:
            self.create_atoms([[0.0, box[0]], [0.0, box[1]], [-10.0, zmax + 20.0]], pos, types,
                              boundary="p p f", atom_style="full", masses=MASSES, extra=["newton on"])
            self.commands([
                f"pair_style hybrid/overlay rebo {kc_pair_style(cutoff_nm * NM, taper)}",
                f"pair_coeff * * rebo {potential_file(rebo_file)} C {h} NULL",
                f"pair_coeff * * kolmogorov/crespi/full {potential_file(kc_file)} C {'NULL' if has_h else 'C'} C",
                *(["pair_coeff 2 3 none"] if has_h else []),
                f"group sub type {TYPE_SUB}", "group rib subtract all sub",
                "set group sub mol 2", "set group rib mol 1",
                "neighbor 2.0 bin", "neigh_modify every 1 delay 0 check yes one 10000 page 200000",
                "neigh_modify exclude group sub sub",
                "compute kc all pair kolmogorov/crespi/full", "compute satom rib stress/atom NULL",
                "compute srib rib reduce sum c_satom[1] c_satom[2]",
                "thermo_style custom step pe c_kc c_srib[1] c_srib[2]", "fix hold sub setforce 0.0 0.0 0.0"])
        except BaseException:
            self.close()
            raise
        self.rib = types != TYPE_SUB
        self.carbon = types == TYPE_C
        self.x0 = pos.copy()        # the built positions
        # sublattice of each ribbon carbon at the built AB stacking: +1 over a hexagon centre, -1 over a substrate atom
        sub_tree = cKDTree(np.mod(pos[types == TYPE_SUB, :2], box), boxsize=box)
        on_top = sub_tree.query(np.mod(pos[:, :2], box))[0] < 0.1 * geom["bond_A"]
        self.sublattice = np.where(on_top, -1.0, 1.0)
        self.shape = pos.copy()     # the current rigid shape (built, or relaxed)

    def relax(self, ftol_eV_per_A: float = 1e-5) -> dict:
        """Minimise the ribbon with the substrate held; the relaxed positions become the rigid shape."""
        self.set_positions_A(self.shape)
        self.commands(["min_style cg", "min_modify norm max"])
        self.minimize(ftol_eV_per_A, 20000, 200000)
        self.shape = self.positions_A()
        return self.shape_summary()

    def shape_summary(self) -> dict:
        """How the current shape differs from the built one, in the ribbon frame (axial, lateral e_t = e_z x e_s,
        normal): mean carbon shift (nm), width change of the edge rows, roll, edge rows (side -1: t < 0)."""
        ax = self.geom["axis"]
        lat = 1 - ax
        box = self.geom["box_A"]
        d = self.shape - self.x0
        d[:, :2] -= box * np.round(d[:, :2] / box)
        c = self.carbon
        sign = 1.0 if ax == 0 else -1.0         # ribbon frame: lateral e_t = e_z x e_s (armchair: -x)
        t0 = sign * self.x0[c, lat]
        dc = d[c]
        dc[:, lat] *= sign
        tol = 0.3 * self.geom["bond_A"]
        lo, hi = t0 <= t0.min() + tol, t0 >= t0.max() - tol
        width0 = t0[hi].mean() - t0[lo].mean()
        width1 = (t0[hi] + dc[hi, lat]).mean() - (t0[lo] + dc[lo, lat]).mean()
        z = self.shape[c, 2]
        slope = np.polyfit(t0, z, 1)[0]
        rows = self._rows(t0, dc, ax, lat, self.sublattice[c])
        return {"rows": rows, "shift_axial_nm": float(dc[:, ax].mean() / NM), "shift_lateral_nm": float(dc[:, lat].mean() / NM),
                "mean_height_nm": float(z.mean() / NM),
                "edge_row_width_change_rel": float(width1 / width0 - 1.0),
                "roll_height_difference_nm": float(slope * width0 / NM),
                "edge_lo_height_nm": float(z[lo].mean() / NM), "edge_hi_height_nm": float(z[hi].mean() / NM),
                "edge_lo_lateral_shift_nm": float(dc[lo, lat].mean() / NM),
                "edge_hi_lateral_shift_nm": float(dc[hi, lat].mean() / NM)}

    def _rows(self, t0, dc, ax, lat, sig, n_rows: int = 6) -> list[dict]:
        """The carbons' lateral rows (equal built t), outermost first from each edge: where each sits (nm from the
        ribbon's lateral centre), its carbons per nm of length, its mean sublattice (+1 all over hexagon centres,
        -1 all over substrate atoms) and its mean shift from the ribbon's mean shift."""
        levels = np.unique(np.round(t0, 6))
        centre = 0.5 * (levels[0] + levels[-1])
        mean = dc.mean(axis=0)
        out = []
        for side, order in ((-1, levels[:n_rows]), (1, levels[::-1][:n_rows])):
            for k, lv in enumerate(order):
                m = np.abs(t0 - lv) < 1e-4
                d = dc[m].mean(axis=0) - mean
                out.append({"side": side, "index": k, "t_nm": float((lv - centre) / NM),
                            "carbons_per_nm": float(m.sum() / (self.geom["axial_length_A"] / NM)),
                            "sublattice": float(sig[m].mean()),
                            "shift_axial_nm": float(d[ax] / NM), "shift_lateral_nm": float(d[lat] / NM),
                            "shift_normal_nm": float(d[2] / NM)})
        return out

    def kc_energy_eV(self, shift_nm=(0.0, 0.0, 0.0)) -> float:
        """The interlayer (KC) energy with the ribbon's current shape rigidly translated by shift_nm (paper frame)."""
        x = self.shape.copy()
        x[self.rib] += np.asarray(shift_nm, float) * NM
        x[:, :2] = np.mod(x[:, :2], self.geom["box_A"])
        self.set_positions_A(x)
        self.run0()
        return float(self.lmp.extract_compute("kc", 0, 0))      # global scalar

    def ribbon_axial_force_eV_per_A(self) -> float:
        """Axial force in the ribbon at the last evaluation, sum(S_ss) / L_axis (eV/A; > 0 in tension).

        LAMMPS's stress/atom S is minus the per-atom pressure times volume (bar A^3), so sum(S_ss) / L is the axial
        force the periodic box holds on the ribbon."""
        ax = self.geom["axis"]
        bar_A3_in_eV = 1.0 / 1.602176634e6
        s_sum = self.lmp.numpy.extract_compute("srib", 0, 1)[ax]      # global vector (S_xx, S_yy)
        return float(s_sum * bar_A3_in_eV / self.geom["axial_length_A"])
