"""LAMMPS measurements of the in-plane and bending elasticity of a graphene sheet.

These are the raw atomistic data behind ``fitting.elastic``: the MD ribbon
potential (REBO by default) is not the paper's continuum ribbon (Et = 345 N/m,
nu = 0.16, D = 1.5 eV, Sec. 5.1), so the continuum-vs-MD cross-check needs the
constants of the potential actually used.

Three kinds of run, all on tiny periodic cells, all statically relaxed
(``minimize``, no dynamics):

* :func:`strain_energy_grid` -- the energy of the rectangular sheet at fixed box
  strains (eps_axial, eps_transverse) on a grid, atoms relaxed (the inner
  displacement of the two sublattices matters for graphene).  Used for the
  energy route: Et and nu follow from the quadratic form E(eps_a, eps_t).
* :func:`uniaxial_stretch` -- the sheet stretched along zigzag or armchair
  with the transverse box dimension relaxed to zero stress (``fix box/relax``)
  and the 2D stress read from the LAMMPS virial (pressure times box height).
  Used for the stress route: Et = d sigma / d eps, nu = -eps_t / eps_a.
* :func:`nanotube_series` -- relaxed armchair / zigzag nanotubes (ASE
  ``nanotube``, periodic along the axis, axial length relaxed): energy per
  atom above the flat sheet vs radius, for D from E/A = D / (2 R^2).

Frame: the sheet lies in the xy plane with x along zigzag and y along
armchair (the substrate frame of ``continuum.potential``).  Lengths at the
public edges are nm, energies eV, 2D stresses N/m; LAMMPS runs in metal units
(Angstrom, eV, bar) inside.  This module imports no sibling package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ase.build import nanotube

from gnrvdw.units import ANGSTROM_PER_NM

import gnrvdw.atomistic.lattice as lattice
from .lammps_loader import potential_file
from .session import INTRALAYER_POTENTIALS, LammpsSession

#: bar * Angstrom in N/m (1e5 Pa * 1e-10 m).
_BAR_A_IN_N_PER_M = 1e-5
#: Box height (Angstrom) of the periodic sheet; the 2D stress is -P * Lz, so Lz
#: only has to exceed the potential's range (AIREBO's LJ reaches 10.2 A).
_SHEET_LZ_A = 30.0
#: Vacuum (Angstrom) around a tube, beyond AIREBO's LJ range.
_TUBE_VACUUM_A = 12.0

DIRECTIONS = ("zigzag", "armchair")
TUBE_KINDS = ("armchair", "zigzag")


class ElasticRunError(ValueError):
    """Bad input to an elastic run (unknown potential, direction, strain or size)."""


class ElasticRunFailure(RuntimeError):
    """A LAMMPS elastic run did not reach a relaxed state."""


# --------------------------------------------------------------------------------------
# potentials


@dataclass(frozen=True)
class Intralayer:
    """One selectable intralayer (ribbon) potential: its LAMMPS commands."""

    name: str
    pair_style: str
    file_name: str
    description: str

    def commands(self) -> list[str]:
        path = potential_file(self.file_name)
        return [f"pair_style {self.pair_style}", f"pair_coeff * * {path} C"]


#: The potentials ``intralayer=`` accepts (the registry of :mod:`atomistic.session`).
INTRALAYERS: dict[str, Intralayer] = {name: Intralayer(name, style, file_name, description)
                                      for name, (style, file_name, _, description) in INTRALAYER_POTENTIALS.items()}


def intralayer(name: str) -> Intralayer:
    """The :class:`Intralayer` called ``name`` (case-insensitive); ElasticRunError otherwise."""
    key = str(name).strip().lower()
    if key not in INTRALAYERS:
        raise ElasticRunError(
            f"intralayer = {name!r}: unknown potential; allowed: {', '.join(INTRALAYERS)}")
    return INTRALAYERS[key]


# --------------------------------------------------------------------------------------
# small LAMMPS session helper


class _Session(LammpsSession):
    """A LAMMPS session holding one periodic cell of carbon atoms (metal units): box changes and box/relax."""

    def __init__(self, pot: Intralayer, box_A: tuple[float, float, float], positions_A: np.ndarray,
                 z_centred: bool = True):
        super().__init__()
        try:
            lx, ly, lz = (float(v) for v in box_A)
            zlo, zhi = (-lz / 2, lz / 2) if z_centred else (0.0, lz)
            self.create_atoms([[0.0, lx], [0.0, ly], [zlo, zhi]], positions_A)
            self.commands([*pot.commands(), "neighbor 1.0 bin", "neigh_modify every 1 delay 0 check yes",
                           "thermo_style custom step pe pxx pyy pzz pxy lx ly lz", "min_style cg",
                           "min_modify dmax 0.05"])
        except BaseException:
            self.close()
            raise
        self.pot_name = pot.name

    # -- state -------------------------------------------------------------------------
    def set_box(self, lx: float, ly: float, lz: float | None = None) -> None:
        cmd = f"change_box all x final 0.0 {float(lx)!r} y final 0.0 {float(ly)!r}"
        if lz is not None:
            lo = float(self.lmp.extract_box()[0][2])
            cmd += f" z final {lo!r} {lo + float(lz)!r}"
        self.command(cmd + " units box")

    def relax(self, box_relax: str | None = None, ftol: float = 1e-10, maxiter: int = 20000,
              fmax_tol: float = 1e-5) -> None:
        """Relax the atoms (and, with ``box_relax`` = "x", "y" or "z", that box length to zero stress).

        Raises ElasticRunFailure when a force component above ``fmax_tol`` (eV/A) is left.
        """
        if box_relax:
            # Repeated rounds: box/relax measures strain from the box at the start of each
            # minimize, so re-issuing it removes that reference bias (fix box/relax docs).
            for _ in range(3):
                self.command(f"fix brlx all box/relax {box_relax} 0.0 vmax 0.0005 nreset 20")
                self.minimize(ftol, maxiter, 10 * maxiter)
                self.command("unfix brlx")
        self.minimize(ftol, maxiter, 10 * maxiter)
        self.command("run 0")
        fmax = self.max_force_eV_per_A()
        if not fmax <= fmax_tol:
            raise ElasticRunFailure(f"{self.pot_name}: minimisation left a force of {fmax:.3g} eV/A "
                                    f"(tolerance {fmax_tol:g} eV/A)")

    def pressure_bar(self) -> dict[str, float]:
        return {k: float(self.lmp.get_thermo(k)) for k in ("pxx", "pyy", "pzz", "pxy")}

    def max_force_eV_per_A(self) -> float:
        return float(np.abs(self.forces_eV_per_A()).max())


# --------------------------------------------------------------------------------------
# flat sheet


def graphene_cell_A(bond_A: float, reps: tuple[int, int]) -> tuple[np.ndarray, tuple[float, float]]:
    """The 4-atom orthogonal graphene cell replicated ``reps`` = (nx, ny) times.

    x is zigzag (period sqrt(3) a), y armchair (period 3 a).  Returns positions
    (4 nx ny, 3) in Angstrom and the in-plane box (Lx, Ly) in Angstrom.
    """
    nx, ny = (int(r) for r in reps)
    if nx < 1 or ny < 1:
        raise ElasticRunError(f"reps = {reps!r}: both replications must be >= 1")
    a = float(bond_A)
    # the reference lattice shifted by the BA shift (0, a), so that an atom sits at the corner, and then by
    # (a/4, a/4): a small offset keeps atoms off the box faces (no ambiguity in wrapping)
    xy, box = lattice.rect_sheet_A(nx, ny, a, (0.25 * a, 1.25 * a))
    return np.column_stack([xy, np.zeros(len(xy))]), box


@dataclass(frozen=True)
class FlatSheet:
    """The relaxed flat periodic sheet: the reference state of every measurement.

    bond_nm            : relaxed C-C bond length (nm)
    energy_per_atom_eV : cohesive energy per atom (eV, negative)
    area_per_atom_nm2  : 3 sqrt(3) a^2 / 4 (nm^2)
    residual_stress_N_per_m : (sigma_xx, sigma_yy) left after the relaxation (N/m)
    """

    intralayer: str
    bond_nm: float
    energy_per_atom_eV: float
    area_per_atom_nm2: float
    residual_stress_N_per_m: tuple[float, float]
    reps: tuple[int, int]
    n_atoms: int


def _stress_N_per_m(p: dict[str, float], lz_A: float) -> tuple[float, float, float]:
    """2D stresses (sigma_xx, sigma_yy, sigma_xy) = -P * Lz: force per current length (N/m)."""
    return tuple(-p[k] * lz_A * _BAR_A_IN_N_PER_M for k in ("pxx", "pyy", "pxy"))


def relax_flat_sheet(intralayer_name: str = "rebo", reps: tuple[int, int] = (3, 2)) -> FlatSheet:
    """Relax the in-plane box of the periodic sheet (x and y independently) to zero stress."""
    pot = intralayer(intralayer_name)
    pos, (lx, ly) = graphene_cell_A(1.42, reps)
    with _Session(pot, (lx, ly, _SHEET_LZ_A), pos) as s:
        # A hexagonal lattice stays hexagonal under an isotropic stress, so one scalar
        # (the bond length) is relaxed, by a secant search on the mean in-plane stress.
        bond = _relax_bond(s, pot, reps, 1.42)
        e = s.energy_eV()
        sig = _stress_N_per_m(s.pressure_bar(), s.box_lengths_A()[2])
        n = s.n_atoms
    bond_nm = bond / ANGSTROM_PER_NM
    return FlatSheet(pot.name, bond_nm, e / n, 3.0 * math.sqrt(3.0) / 4.0 * bond_nm ** 2,
                     (sig[0], sig[1]), tuple(int(r) for r in reps), n)


def _relax_bond(s: _Session, pot: Intralayer, reps, bond0: float) -> float:
    """Find the bond length with zero mean in-plane stress (secant on sigma(a))."""
    pos0, (lx0, ly0) = graphene_cell_A(1.0, reps)

    def mean_stress(a: float) -> float:
        s.set_box(lx0 * a, ly0 * a)
        s.set_positions_A(pos0 * a)
        s.relax()
        sig = _stress_N_per_m(s.pressure_bar(), s.box_lengths_A()[2])
        return 0.5 * (sig[0] + sig[1])

    a0, a1 = bond0, bond0 * 1.002
    f0, f1 = mean_stress(a0), mean_stress(a1)
    for _ in range(30):
        if f1 == f0:
            break
        a2 = a1 - f1 * (a1 - a0) / (f1 - f0)
        a0, f0 = a1, f1
        a1, f1 = a2, mean_stress(a2)
        if abs(f1) < 1e-7 or abs(a1 - a0) < 1e-12:
            break
    else:  # pragma: no cover - the stress is smooth and monotonic near a0
        raise ElasticRunFailure(f"{pot.name}: the flat-sheet lattice relaxation did not converge")
    if not (1.2 < a1 < 1.7):
        raise ElasticRunFailure(f"{pot.name}: relaxed bond {a1:.4f} A is not a graphene bond")
    return a1


# --------------------------------------------------------------------------------------
# in-plane strain


def _check_direction(direction: str) -> str:
    d = str(direction).strip().lower()
    if d not in DIRECTIONS:
        raise ElasticRunError(f"direction = {direction!r}: allowed: {', '.join(DIRECTIONS)}")
    return d


def _check_strains(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ElasticRunError(f"{name} = {values!r}: must be a non-empty 1D list of finite numbers")
    if np.any(np.abs(arr) >= 0.2):
        raise ElasticRunError(f"{name}: |strain| must be < 0.2 (got max {np.abs(arr).max():g})")
    return arr


def _axes(direction: str) -> tuple[int, int]:
    """(axial, transverse) box axes: zigzag is x, armchair is y."""
    return (0, 1) if direction == "zigzag" else (1, 0)


@dataclass(frozen=True)
class StrainEnergyGrid:
    """Sheet energy on a grid of fixed box strains, atoms relaxed.

    strain_axial      : (n,) engineering strain along ``direction``
    strain_transverse : (m,) engineering strain across it
    energy_eV_per_nm2 : (n, m) energy above the flat sheet per *undeformed* area
    stress_N_per_m    : (n, m, 2) 2D Cauchy stress (axial, transverse) from the virial
    """

    intralayer: str
    direction: str
    strain_axial: np.ndarray
    strain_transverse: np.ndarray
    energy_eV_per_nm2: np.ndarray
    stress_N_per_m: np.ndarray
    sheet: FlatSheet
    max_force_eV_per_A: float


def strain_energy_grid(intralayer_name: str = "rebo", direction: str = "zigzag",
                       strain_axial=(-0.01, -0.005, 0.0, 0.005, 0.01),
                       strain_transverse=(-0.01, -0.005, 0.0, 0.005, 0.01),
                       reps: tuple[int, int] = (3, 2), sheet: FlatSheet | None = None) -> StrainEnergyGrid:
    """Energy of the sheet at every (eps_axial, eps_transverse) with the box held fixed.

    Each point starts from the flat relaxed sheet mapped affinely onto the strained
    box and then relaxes the atoms (the sublattice inner displacement), so the
    points are independent of the order in which they are run.
    """
    pot = intralayer(intralayer_name)
    direction = _check_direction(direction)
    ea = _check_strains("strain_axial", strain_axial)
    et = _check_strains("strain_transverse", strain_transverse)
    sheet = sheet or relax_flat_sheet(pot.name, reps)
    bond_A = sheet.bond_nm * ANGSTROM_PER_NM
    pos0, (lx0, ly0) = graphene_cell_A(bond_A, reps)
    area0 = lx0 * ly0
    iax, itr = _axes(direction)
    energy = np.empty((ea.size, et.size))
    stress = np.empty((ea.size, et.size, 2))
    fmax = 0.0
    with _Session(pot, (lx0, ly0, _SHEET_LZ_A), pos0) as s:
        for i, a in enumerate(ea):
            for j, t in enumerate(et):
                scale = np.ones(3)
                scale[iax], scale[itr] = 1.0 + a, 1.0 + t
                s.set_box(lx0 * scale[0], ly0 * scale[1])
                s.set_positions_A(pos0 * scale)
                s.relax()
                energy[i, j] = (s.energy_eV() - sheet.energy_per_atom_eV * s.n_atoms) / area0
                sig = _stress_N_per_m(s.pressure_bar(), s.box_lengths_A()[2])
                stress[i, j] = (sig[iax], sig[itr])
                fmax = max(fmax, s.max_force_eV_per_A())
    # eV/A^2 -> eV/nm^2
    return StrainEnergyGrid(pot.name, direction, ea, et, energy * 100.0, stress, sheet, fmax)


@dataclass(frozen=True)
class UniaxialCurve:
    """Uniaxial stretching with the transverse box dimension relaxed to zero stress.

    strain_axial           : (n,) imposed engineering strain along ``direction``
    strain_transverse      : (n,) relaxed transverse engineering strain
    energy_eV_per_nm2      : (n,) energy above the flat sheet per undeformed area
    stress_axial_N_per_m   : (n,) 2D Cauchy stress along the stretch (virial * Lz)
    stress_transverse_N_per_m : (n,) what is left across it (should be ~0)
    """

    intralayer: str
    direction: str
    strain_axial: np.ndarray
    strain_transverse: np.ndarray
    energy_eV_per_nm2: np.ndarray
    stress_axial_N_per_m: np.ndarray
    stress_transverse_N_per_m: np.ndarray
    sheet: FlatSheet


def uniaxial_stretch(intralayer_name: str = "rebo", direction: str = "zigzag",
                     strains=(-0.01, -0.005, 0.0, 0.005, 0.01), reps: tuple[int, int] = (3, 2),
                     sheet: FlatSheet | None = None, stress_tol_N_per_m: float = 1e-4) -> UniaxialCurve:
    """Stretch along ``direction``; relax the transverse box length (fix box/relax) and the atoms."""
    pot = intralayer(intralayer_name)
    direction = _check_direction(direction)
    ea = _check_strains("strains", strains)
    sheet = sheet or relax_flat_sheet(pot.name, reps)
    bond_A = sheet.bond_nm * ANGSTROM_PER_NM
    pos0, (lx0, ly0) = graphene_cell_A(bond_A, reps)
    l0 = (lx0, ly0)
    area0 = lx0 * ly0
    iax, itr = _axes(direction)
    tr_name = "xy"[itr]
    out = {k: np.empty(ea.size) for k in ("et", "e", "sa", "st")}
    with _Session(pot, (lx0, ly0, _SHEET_LZ_A), pos0) as s:
        for i, a in enumerate(ea):
            scale = np.ones(3)
            scale[iax] = 1.0 + a
            s.set_box(lx0 * scale[0], ly0 * scale[1])
            s.set_positions_A(pos0 * scale)
            s.relax(box_relax=tr_name)
            box = s.box_lengths_A()
            sig = _stress_N_per_m(s.pressure_bar(), box[2])
            if abs(sig[itr]) > stress_tol_N_per_m:
                # box/relax stops on the energy/force criteria; polish the transverse
                # length by a Newton step on the transverse stress using C22 ~ sigma/eps.
                sig = _polish_transverse(s, itr, l0, sig, stress_tol_N_per_m, pot.name)
                box = s.box_lengths_A()
            out["et"][i] = box[itr] / l0[itr] - 1.0
            out["e"][i] = (s.energy_eV() - sheet.energy_per_atom_eV * s.n_atoms) / area0 * 100.0
            out["sa"][i], out["st"][i] = sig[iax], sig[itr]
    return UniaxialCurve(pot.name, direction, ea, out["et"], out["e"], out["sa"], out["st"], sheet)


def _polish_transverse(s: _Session, itr: int, l0, sig, tol: float, name: str):
    """Secant iterations on the transverse box length until |sigma_t| < tol (N/m)."""

    def at(eps_t: float):
        box = list(s.box_lengths_A())
        box[itr] = l0[itr] * (1.0 + eps_t)
        old = s.box_lengths_A()
        x = s.positions_A()
        x[:, itr] *= box[itr] / old[itr]
        s.set_box(box[0], box[1])
        s.set_positions_A(x)
        s.relax()
        return _stress_N_per_m(s.pressure_bar(), s.box_lengths_A()[2])

    e0 = s.box_lengths_A()[itr] / l0[itr] - 1.0
    f0 = sig[itr]
    e1 = e0 - f0 / 300.0  # a graphene C22 of a few hundred N/m starts the secant
    sig1 = at(e1)
    f1 = sig1[itr]
    for _ in range(20):
        if abs(f1) < tol:
            return sig1
        if f1 == f0:
            break
        e2 = e1 - f1 * (e1 - e0) / (f1 - f0)
        e0, f0 = e1, f1
        e1 = e2
        sig1 = at(e1)
        f1 = sig1[itr]
    if abs(f1) < tol:
        return sig1
    raise ElasticRunFailure(f"{name}: transverse stress {f1:.3g} N/m left after relaxation (tol {tol:g})")


# --------------------------------------------------------------------------------------
# bending: nanotubes


@dataclass(frozen=True)
class TubeSeries:
    """Relaxed nanotubes of one kind.

    indices           : (k,) n of the (n, n) armchair or (n, 0) zigzag tube
    radius_nm         : (k,) mean atomic distance from the axis after relaxation
    excess_energy_eV  : (k,) energy per atom above the relaxed flat sheet
    axial_strain      : (k,) relaxed axial period relative to the flat-sheet period
    n_atoms           : (k,) atoms in the periodic cell
    """

    intralayer: str
    kind: str
    indices: np.ndarray
    radius_nm: np.ndarray
    excess_energy_eV: np.ndarray
    axial_strain: np.ndarray
    n_atoms: np.ndarray
    sheet: FlatSheet


def relax_nanotube(intralayer_name: str, kind: str, n: int, sheet: FlatSheet,
                   periods: int = 1) -> tuple[float, float, float, int]:
    """One relaxed (n, n) or (n, 0) tube -> (radius_nm, excess energy per atom eV, axial strain, atoms)."""
    pot = intralayer(intralayer_name)
    kind = str(kind).strip().lower()
    if kind not in TUBE_KINDS:
        raise ElasticRunError(f"tube kind = {kind!r}: allowed: {', '.join(TUBE_KINDS)}")
    n = int(n)
    if n < 3:
        raise ElasticRunError(f"tube index n = {n}: must be >= 3")
    bond_A = sheet.bond_nm * ANGSTROM_PER_NM
    nm = (n, n) if kind == "armchair" else (n, 0)
    tube = nanotube(*nm, length=int(periods), bond=bond_A, symbol="C")
    x = tube.positions.copy()
    lz0 = float(tube.cell[2, 2])
    r0 = float(np.hypot(x[:, 0], x[:, 1]).mean())
    side = 2.0 * (r0 + _TUBE_VACUUM_A)
    x[:, 0] += side / 2
    x[:, 1] += side / 2
    x[:, 2] = np.mod(x[:, 2] + 0.1, lz0)
    with _Session(pot, (side, side, lz0), x, z_centred=False) as s:
        s.relax(box_relax="z")
        e = s.energy_eV() / s.n_atoms - sheet.energy_per_atom_eV
        xr = s.positions_A()
        lz = s.box_lengths_A()[2]
        if s.max_force_eV_per_A() > 1e-4:
            raise ElasticRunFailure(
                f"{pot.name}: ({nm[0]},{nm[1]}) tube not relaxed (max force {s.max_force_eV_per_A():.2g} eV/A)")
        natoms = s.n_atoms
    centre = xr[:, :2].mean(axis=0)
    radius = float(np.hypot(*(xr[:, :2] - centre).T).mean())
    return radius / ANGSTROM_PER_NM, float(e), lz / lz0 - 1.0, natoms


def nanotube_series(intralayer_name: str = "rebo", kind: str = "armchair", indices=(6, 8, 10, 12, 14),
                    sheet: FlatSheet | None = None) -> TubeSeries:
    """Relax a family of tubes; excess energy per atom vs radius (the bending data)."""
    pot = intralayer(intralayer_name)
    idx = np.atleast_1d(np.asarray(indices, dtype=int))
    if idx.size == 0:
        raise ElasticRunError("indices: need at least one tube index")
    sheet = sheet or relax_flat_sheet(pot.name)
    rows = [relax_nanotube(pot.name, kind, int(k), sheet) for k in idx]
    r, e, ax, na = (np.array(c) for c in zip(*rows))
    return TubeSeries(pot.name, str(kind).lower(), idx, r, e, ax, na.astype(int), sheet)
