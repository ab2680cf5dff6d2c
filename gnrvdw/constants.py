"""Physical constants of graphene that more than one package needs, each declared once (imports nothing).

Lengths in nm (the internal unit, :mod:`gnrvdw.units`).
"""

#: C-C bond length of graphene, the paper's a (Sec. 2.1); the lattice of the substrate and of the ribbon.
BOND_NM = 0.142
#: C-H bond of an sp2 edge's hydrogen passivation.
CH_BOND_NM = 0.109
#: area per carbon of a graphene sheet at BOND_NM: 3 sqrt(3) a^2 / 4 (nm^2).
AREA_PER_ATOM_NM2 = 3.0 * 3.0 ** 0.5 / 4.0 * BOND_NM ** 2

#: the ribbon frame's components, x y z: along the ribbon's axis, across it in its plane, and out of the plane.
COMPONENTS = ("axial", "lateral", "normal")
