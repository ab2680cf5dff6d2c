"""LAMMPS references for the interface fit: KC-full energies of rigid, flat graphene geometries.

Two reference calculations, each a few tiny ``run 0`` jobs:

* :func:`atom_monolayer_energies_eV` - the energy of one carbon atom at
  (x, y, z) over a rigid periodic graphene sheet (z = 0).  The probe atoms form
  their own molecule (layer); a probe has no intralayer neighbour within the KC
  file's normal radius (2 A for C-C), so pair kolmogorov/crespi/full gives it
  the normal (0, 0, 1) (calc_normal: ``cont <= 1``), and the sheet atoms, with
  their 3 neighbours, get +-z.  So the probe sees exactly the flat-layer KC of
  Eq A1 with rho_ij = rho_ji = in-plane distance - no flake is needed.  Many
  probes share one run: each sits at its grid point translated by a distinct
  lattice vector of the sheet (which leaves its energy unchanged) so that probes
  are >= sqrt3 a apart, and probes in one molecule do not interact (KC acts only
  between molecules, the intralayer style is ``zero``).  Each probe's energy is
  twice its ``pe/atom`` (LAMMPS tallies half of every pair energy to each atom).
* :func:`bilayer_energies_eV_per_atom` - the interlayer energy of a rigid
  periodic bilayer divided by the atoms in one layer, at any in-plane shift of
  the upper layer from AA and any spacing.

Set-up (as pair kolmogorov/crespi/full requires): units metal, atom_style full,
one molecule ID per layer, newton on, ``pair_style hybrid/overlay zero 4.0
kolmogorov/crespi/full RCUT TAPER`` (1.6 nm and 0 by default,
as our MD runs in :mod:`atomistic.quasistatic`).  Geometry as in the paper's Fig A1a: x
along zigzag, y along armchair, origin at a hexagon centre of the lower sheet.

Lengths at this package's edge are in nm; energies in eV.  Imports no sibling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gnrvdw.constants import BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM

import gnrvdw.atomistic.lattice as lattice
from .lammps_loader import lammps_module, potential_file
from .session import LammpsSession, kc_pair_style


@dataclass(frozen=True)
class KCSetup:
    """How LAMMPS is asked to compute KC-full.

    kc_file : path or potentials-dir name (e.g. 'CC.KC-full', 'CH_taper.KC'); its C-C row is used
    rcut_nm : pair_style cutoff (LAMMPS's global cutoff; 1.6 nm as in atomistic.quasistatic.interactions)
    taper   : the pair style's taper flag (1: Tap(r/rcut) on all terms; 0, the default as in
              atomistic.quasistatic.interactions: plain cut, plus LAMMPS's energy offset on the repulsive part)
    bond_nm : C-C bond length of the rigid sheets
    """

    kc_file: str = "CC.KC-full"
    rcut_nm: float = 1.6
    taper: int = 0
    bond_nm: float = BOND_NM

    def __post_init__(self):
        if self.taper not in (0, 1):
            raise ValueError(f"taper = {self.taper!r}: allowed: 0, 1")
        if not (math.isfinite(self.rcut_nm) and self.rcut_nm > 0.4):
            raise ValueError(f"rcut_nm = {self.rcut_nm!r}: must be > 0.4 nm")
        if not (math.isfinite(self.bond_nm) and 0.1 < self.bond_nm < 0.2):
            raise ValueError(f"bond_nm = {self.bond_nm!r}: must be in (0.1, 0.2) nm")


class _Job(LammpsSession):
    """A LAMMPS session holding a periodic sheet (molecule 1) and an upper set of atoms (molecule 2)."""

    def __init__(self, setup: KCSetup, lower_xy_A, upper_xyz_A, box_A, zmax_A):
        super().__init__()
        lower = np.asarray(lower_xy_A, float)
        upper = np.asarray(upper_xyz_A, float)
        self.n_lower, self.n_upper = len(lower), len(upper)
        lx, ly = box_A
        n = self.n_lower + self.n_upper
        x = np.zeros((n, 3))
        x[: self.n_lower, :2] = lower
        x[self.n_lower:] = upper
        try:
            kc = potential_file(setup.kc_file)
            self.create_atoms([[0.0, lx], [0.0, ly], [-5.0, zmax_A + 5.0]], x, boundary="p p f",
                              atom_style="full", extra=["newton on"])
            kc_style = kc_pair_style(setup.rcut_nm * ANGSTROM_PER_NM, setup.taper, "")
            self.commands([f"pair_style hybrid/overlay zero 4.0 {kc_style}",
                           "pair_coeff * * zero", f"pair_coeff * * kolmogorov/crespi/full {kc} C",
                           "neighbor 1.0 bin", "neigh_modify every 1 delay 0 check no one 10000 page 200000",
                           f"group upper id {self.n_lower + 1}:{n}", "set atom * mol 1", "set group upper mol 2",
                           "compute pea all pe/atom", "compute sumpe all reduce sum c_pea",
                           "thermo_style custom step pe c_sumpe"])
        except BaseException:
            self.close()
            raise
        self.box = (lx, ly)

    def set_upper(self, upper_xyz_A):
        upper = np.asarray(upper_xyz_A, float).copy()
        upper[:, 0] %= self.box[0]
        upper[:, 1] %= self.box[1]
        x = self.positions_A()
        x[self.n_lower:] = upper
        self.set_positions_A(x)

    def upper_pe_atom_eV(self) -> np.ndarray:
        lmp_mod = lammps_module()
        pe = np.array(self.lmp.numpy.extract_compute("pea", lmp_mod.LMP_STYLE_ATOM, lmp_mod.LMP_TYPE_VECTOR),
                      dtype=float)
        ids = np.array(self.lmp.numpy.extract_atom("id"), dtype=int)
        nloc = self.lmp.extract_global("nlocal")
        out = np.empty(self.n_lower + self.n_upper)
        out[ids[:nloc] - 1] = pe[:nloc]
        return out[self.n_lower:]


def _assign_probes(pts, trans, box, min_sep_A):
    """Greedy packing of pending probes into one run: each point at a free lattice translation
    no closer than ``min_sep_A`` (minimum image) to the probes already placed.

    Returns (indices of points placed, their (n,3) positions).
    """
    placed_idx, placed = [], np.empty((0, 3))
    used = np.zeros(len(trans), bool)
    box = np.asarray(box)
    for k in range(len(pts)):
        if used.all():
            break
        cand = trans + pts[k, :2]
        ok = ~used
        if len(placed):
            d = cand[:, None, :] - placed[None, :, :2]
            d -= box * np.round(d / box)
            dz = pts[k, 2] - placed[None, :, 2]
            dist2 = (d**2).sum(-1) + dz**2
            ok &= (dist2 >= min_sep_A**2).all(axis=1)
        slot = np.flatnonzero(ok)
        if slot.size == 0:
            continue
        used[slot[0]] = True
        placed_idx.append(k)
        placed = np.vstack([placed, [*cand[slot[0]], pts[k, 2]]])
    return np.array(placed_idx, dtype=int), placed


def atom_monolayer_energies_eV(x_nm, y_nm, z_nm, setup: KCSetup = KCSetup(), cells: tuple[int, int] = (7, 4),
                               min_separation_nm: float = 0.26):
    """KC-full energy (eV) of one C atom at each broadcast point (x, y, z) (nm) over a rigid flat sheet.

    Returns an array of the broadcast shape.  ``cells`` is the rectangular
    supercell of the sheet; it also bounds how many probes share one run
    (nx*ny).  Probes in one run stay ``min_separation_nm`` apart, more than the
    KC file's normal radius (0.2 nm for C-C), so none gets an intralayer
    neighbour and every probe keeps the normal z.
    """
    x, y, z = np.broadcast_arrays(np.asarray(x_nm, float), np.asarray(y_nm, float), np.asarray(z_nm, float))
    shape = x.shape
    pts = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1) * ANGSTROM_PER_NM
    if pts.size and not np.all(pts[:, 2] > 0.5):
        raise ValueError("z_nm must be > 0.05 nm (the probe above the sheet)")
    a = setup.bond_nm * ANGSTROM_PER_NM
    pts[:, 0], pts[:, 1] = lattice.fold_in_plane_A(pts[:, 0], pts[:, 1], a)
    nx, ny = cells
    lower, box = lattice.rect_sheet_A(nx, ny, a)
    _, (clx, cly) = lattice.rect_cell_A(a)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    trans = np.stack([i.ravel() * clx, j.ravel() * cly], axis=1)
    out = np.full(len(pts), np.nan)
    pending = np.arange(len(pts))
    zmax = float(pts[:, 2].max()) if len(pts) else 1.0
    job = None
    try:
        while pending.size:
            got, upper = _assign_probes(pts[pending], trans, box, ANGSTROM_PER_NM * min_separation_nm)
            # unused slots are parked one cutoff above the highest probe (no energy), so every
            # run has the same atom count and one LAMMPS instance serves all
            full = _park(upper, trans, zmax, setup)
            if job is None:
                job = _Job(setup, lower, full, box, zmax + ANGSTROM_PER_NM * setup.rcut_nm + 2.0)
            else:
                job.set_upper(full)
            job.run0()
            out[pending[got]] = 2.0 * job.upper_pe_atom_eV()[:len(got)]
            pending = np.delete(pending, got)
    finally:
        if job is not None:
            job.close()
    return out.reshape(shape)


def _park(upper, trans, zmax, setup):
    """(len(trans), 3): the placed probes, then each unused slot at its own translation far above."""
    full = np.empty((len(trans), 3))
    n = len(upper)
    full[:n] = upper
    full[n:, :2] = trans[n:] + 0.3
    full[n:, 2] = zmax + ANGSTROM_PER_NM * setup.rcut_nm + 1.0
    return full


def single_atom_energy_eV(x_nm, y_nm, z_nm, setup: KCSetup = KCSetup(), cells: tuple[int, int] = (7, 4)) -> float:
    """The same as :func:`atom_monolayer_energies_eV` for one point, from the *total* energy of a
    one-probe run (an independent check of the per-atom bookkeeping)."""
    a = setup.bond_nm * ANGSTROM_PER_NM
    lower, box = lattice.rect_sheet_A(*cells, a)
    job = _Job(setup, lower, [[x_nm * ANGSTROM_PER_NM, y_nm * ANGSTROM_PER_NM, z_nm * ANGSTROM_PER_NM]], box,
               z_nm * ANGSTROM_PER_NM)
    try:
        job.set_upper([[x_nm * ANGSTROM_PER_NM, y_nm * ANGSTROM_PER_NM, z_nm * ANGSTROM_PER_NM]])
        job.run0()
        return job.energy_eV()
    finally:
        job.close()


def stacking_shift_nm(name: str, bond_nm: float = BOND_NM) -> tuple[float, float]:
    """Shift of the upper layer from AA (the x, y of Eq A8): AA (0, 0), AB (0, -a), SP (sqrt3 a/2, 0)."""
    return lattice.stacking_shift_nm(name, bond_nm, allowed=("AA", "AB", "SP"))


def bilayer_energies_eV_per_atom(shifts_nm, z_nm, setup: KCSetup = KCSetup(), cells: tuple[int, int] = (3, 2)):
    """Interlayer KC-full energy per atom of one layer (eV) of a rigid periodic AA-based bilayer.

    shifts_nm : (M, 2) in-plane shifts of the upper layer from AA, or a list of
                stacking names ('AA', 'AB', 'SP')
    z_nm      : (K,) interlayer spacings
    Returns (M, K).
    """
    a = setup.bond_nm * ANGSTROM_PER_NM
    sh = [stacking_shift_nm(s, setup.bond_nm) if isinstance(s, str) else s for s in shifts_nm]
    sh = np.asarray(sh, dtype=float).reshape(-1, 2) * ANGSTROM_PER_NM
    zs = np.atleast_1d(np.asarray(z_nm, dtype=float)) * ANGSTROM_PER_NM
    if zs.size and not np.all(zs > 0.5):
        raise ValueError("z_nm must be > 0.05 nm")
    lower, box = lattice.rect_sheet_A(*cells, a)
    n = len(lower)
    out = np.empty((len(sh), len(zs)))
    job = None
    try:
        for m, (sx, sy) in enumerate(sh):
            for k, zz in enumerate(zs):
                upper = np.column_stack([lower[:, 0] + sx, lower[:, 1] + sy, np.full(n, zz)])
                upper[:, 0] %= box[0]
                upper[:, 1] %= box[1]
                if job is None:
                    job = _Job(setup, lower, upper, box, float(zs.max()))
                else:
                    job.set_upper(upper)
                job.run0()
                out[m, k] = job.energy_eV() / n
    finally:
        if job is not None:
            job.close()
    return out


class RigidBilayer:
    """One LAMMPS instance holding a rigid periodic bilayer: energy and force per atom at any shift and spacing.

    For the rigid-flake checks of the interface fit (the AB well's stiffness, the largest force along a path),
    which need many evaluations: the upper layer is moved, not rebuilt.  ``shift_nm`` is the in-plane shift
    of the upper layer from AA (as in :func:`bilayer_energies_eV_per_atom`).  Use as a context manager.
    """

    def __init__(self, setup: KCSetup = KCSetup(), cells: tuple[int, int] = (3, 2), zmax_nm: float = 0.5):
        a = setup.bond_nm * ANGSTROM_PER_NM
        self.lower, self.box = lattice.rect_sheet_A(*cells, a)
        self.n = len(self.lower)
        self._job = _Job(setup, self.lower, self._upper((0.0, -setup.bond_nm), 0.34), self.box,
                         zmax_nm * ANGSTROM_PER_NM)

    def _upper(self, shift_nm, z_nm):
        sx, sy = (ANGSTROM_PER_NM * float(v) for v in shift_nm)
        up = np.column_stack([self.lower[:, 0] + sx, self.lower[:, 1] + sy, np.full(self.n, ANGSTROM_PER_NM * z_nm)])
        return up

    def energy_force(self, shift_nm, z_nm):
        """(E eV per atom of one layer, F (3,) eV/nm per atom: the total KC force on the upper layer / n)."""
        self._job.set_upper(self._upper(shift_nm, z_nm))
        self._job.run0()
        lmp = self._job.lmp
        f = np.array(lmp.numpy.extract_atom("f"), dtype=float)
        ids = np.array(lmp.numpy.extract_atom("id"), dtype=int)
        nloc = lmp.extract_global("nlocal")
        upper = ids[:nloc] > self._job.n_lower
        F = f[:nloc][upper].sum(axis=0) * ANGSTROM_PER_NM / self.n  # eV/A -> eV/nm
        return self._job.energy_eV() / self.n, F

    def close(self):
        self._job.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
