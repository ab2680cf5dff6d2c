"""Rigid periodic bilayers evaluated with any LAMMPS pair style given as strings (``run 0``).

For the LAMMPS-only landscape route of the interface fit: the energy (and the force on the upper layer) of two
rigid flat honeycomb sheets at any in-plane shift and spacing, with whatever interlayer pair style LAMMPS can
evaluate between two molecules -- ``kolmogorov/crespi/full`` with CC.KC-full, ``ilp/graphene/hbn`` with BNCH.ILP, ... --
and no potential-specific Python: the caller passes the ``pair_style`` and ``pair_coeff`` lines.  A potential
file is named as ``{file:NAME}`` inside a pair_coeff line and resolved by :func:`~.lammps_loader.potential_file`
(a path, or a name in the lammps wheel's potentials directory).

Geometry as :mod:`.references`: units metal, atom_style full, molecule 1 the lower sheet (z = 0), molecule 2 the
upper one, ``newton on``, x along zigzag, y along armchair, a rectangular supercell periodic in x and y, open in z.
The interlayer styles that need intralayer neighbours for their normals (KC-full, ILP) get them from a ``zero``
sub-style of ``hybrid/overlay`` with a cutoff above the bond, which the caller's pair_style includes.
Lengths at the edge in nm, energies in eV per atom of one layer.  Imports no sibling package.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

import gnrvdw.atomistic.lattice as lattice
from .errors import AtomisticSetupError
from .lammps_loader import potential_file
from .session import LammpsSession

_FILE = re.compile(r"\{file:([^}]+)\}")


@dataclass(frozen=True)
class PairSetup:
    """How LAMMPS computes the interlayer energy: the pair_style line and the pair_coeff lines (without the
    keywords), e.g. ``"hybrid/overlay zero 4.0 ilp/graphene/hbn 16.0 1"`` and
    ``("* * zero", "* * ilp/graphene/hbn {file:BNCH.ILP} C")``; one atom type (1) for both sheets."""

    pair_style: str
    pair_coeff: tuple[str, ...]
    bond_nm: float = 0.142
    cells: tuple[int, int] = (3, 2)
    label: str = ""

    def __post_init__(self):
        if not isinstance(self.pair_style, str) or not self.pair_style.strip():
            raise AtomisticSetupError(f"pair_style = {self.pair_style!r}: must be a non-empty string")
        if isinstance(self.pair_coeff, str) or not self.pair_coeff or \
                not all(isinstance(c, str) and c.strip() for c in self.pair_coeff):
            raise AtomisticSetupError(f"pair_coeff = {self.pair_coeff!r}: must be a list of non-empty strings")
        object.__setattr__(self, "pair_coeff", tuple(self.pair_coeff))
        if not (math.isfinite(self.bond_nm) and 0.1 < self.bond_nm < 0.2):
            raise AtomisticSetupError(f"bond_nm = {self.bond_nm!r}: must be in (0.1, 0.2) nm")
        if len(self.cells) != 2 or not all(isinstance(c, int) and c >= 1 for c in self.cells):
            raise AtomisticSetupError(f"cells = {self.cells!r}: must be two integers >= 1")

    def commands(self) -> list[str]:
        """The pair_style and pair_coeff commands with every ``{file:NAME}`` resolved to a path."""
        def resolve(text):
            return _FILE.sub(lambda m: str(potential_file(m.group(1).strip())), text)
        return [f"pair_style {self.pair_style}"] + [f"pair_coeff {resolve(c)}" for c in self.pair_coeff]


class GridBilayer:
    """One LAMMPS instance holding a rigid periodic bilayer (context manager): E and F at any shift and spacing.

    ``shift_nm`` is the in-plane shift of the upper layer from AA stacking (AB is (0, -a)); ``z_nm`` the spacing."""

    def __init__(self, setup: PairSetup, zmax_nm: float = 1.0):
        a = 10.0 * setup.bond_nm
        self.setup = setup
        self.lower, self.box = lattice.rect_sheet_A(*setup.cells, a)
        self.n = len(self.lower)
        x = np.vstack([np.column_stack([self.lower, np.zeros(self.n)]), self._upper((0.0, -setup.bond_nm), 0.34)])
        self._s = LammpsSession()
        try:
            self._s.create_atoms([[0.0, self.box[0]], [0.0, self.box[1]], [-5.0, 10.0 * zmax_nm + 5.0]], x,
                                 boundary="p p f", atom_style="full", extra=["newton on"])
            self._s.commands(setup.commands() + [
                "neighbor 1.0 bin", "neigh_modify every 1 delay 0 check no one 10000 page 200000",
                f"group upper id {self.n + 1}:{2 * self.n}", "set atom * mol 1", "set group upper mol 2",
                "thermo_style custom step pe"])
        except BaseException:
            self._s.close()
            raise

    def _upper(self, shift_nm, z_nm):
        sx, sy = (10.0 * float(v) for v in shift_nm)
        up = np.column_stack([self.lower[:, 0] + sx, self.lower[:, 1] + sy, np.full(self.n, 10.0 * z_nm)])
        up[:, 0] %= self.box[0]
        up[:, 1] %= self.box[1]
        return up

    def energy_force(self, shift_nm, z_nm):
        """(E eV per atom of one layer, F (3,) eV/nm per atom: the total force on the upper layer / n)."""
        x = self._s.positions_A()
        x[self.n:] = self._upper(shift_nm, z_nm)
        self._s.set_positions_A(x)
        self._s.run0()
        f = self._s.forces_eV_per_A()
        return self._s.energy_eV() / self.n, f[self.n:].sum(axis=0) * 10.0 / self.n

    def energies_eV_per_atom(self, shifts_nm, z_nm) -> np.ndarray:
        """(M, K) energies per atom of one layer at M shifts from AA ((M, 2) nm) and K spacings (nm)."""
        sh = np.asarray(shifts_nm, float).reshape(-1, 2)
        zs = np.atleast_1d(np.asarray(z_nm, float))
        return np.array([[self.energy_force(s, z)[0] for z in zs] for s in sh])

    def close(self):
        self._s.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
