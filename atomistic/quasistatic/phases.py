"""The grip conditions and scene constraints of each phase of a run: LAMMPS fixes and the Newton coordinates.

phase: 'relax' (grip and ribbon free), 'lift' (grip held), 'load' (the mode's grip conditions).  The scene
constraints act in 'lift' and 'load' only: relaxed under them, the start was not an equilibrium of the free
ribbon -- the held atoms kept the forces of the built lattice (edge relaxation), and the grip read them as a
reaction at zero displacement (1.9 nN lateral in the L = 5 nm constrained zigzag slide with every lateral
coordinate held, 0.29 nN with the midline).
"""

from __future__ import annotations

import numpy as np

from gnrvdw.constants import COMPONENTS

from ..newton import Dofs
from .options import Loading
from .simulation import RibbonSimulation


def phase_fixes(loading: Loading, phase: str) -> list[str]:
    """The LAMMPS fix commands of a phase, in the order they must be defined (the fix ID is each one's 2nd word)."""
    # fixes act in the order they are defined: gsum first, so its vector is the grip's raw
    # potential force; then the grip's free directions (aveforce), then the scene constraints
    held = set(loading.prescribed)
    if phase == "relax":
        grip = ["fix gsum grip setforce NULL NULL NULL"]
    elif phase == "lift" or len(held) == 3:
        grip = ["fix gsum grip setforce 0.0 0.0 0.0"]
    else:   # prescribed components held, the others free: the rigid grip moves along them under zero net force
        grip = ["fix gsum grip setforce " + " ".join("0.0" if c in held else "NULL" for c in COMPONENTS),
                "fix gave grip aveforce " + " ".join("NULL" if c in held else "0.0" for c in COMPONENTS)]
    cons = []
    if loading.lateral == "fixed" and phase != "relax":
        # the continuum's lateral constraint holds the centreline: hold the lateral motion of one line of
        # carbons at the centre (System.midline) and of the rigid grip, not of every atom -- freezing every
        # atom's lateral coordinate blocks the Poisson contraction and REBO's internal relaxation and
        # stiffens the ribbon from the uniaxial ~261 to ~348 N/m (zigzag; see atomistic.builder)
        cons += ["fix clat midline setforce NULL 0.0 NULL", "fix clatg grip setforce NULL 0.0 NULL"]
    if loading.normal == "fixed" and phase != "relax":
        # every atom's height: a flat sheet under in-plane load has no normal contraction to block
        cons.append("fix cnorm ribbon setforce NULL NULL 0.0")
    return grip + cons


def phase_dofs(loading: Loading, sim: RibbonSimulation, phase: str = "load") -> Dofs:
    """The generalised coordinates of a phase.  'relax': every ribbon atom's three components; 'load': each free
    atom's components that no scene constraint holds, and one rigid translation per grip component that fix
    aveforce leaves free."""
    ld = loading
    if phase == "relax":
        r = np.repeat(sim.ribbon_idx, 3)
        return Dofs(r, np.tile(np.arange(3), len(sim.ribbon_idx)), [])
    held_all = {"normal"} if ld.normal == "fixed" else set()
    held_grip = set(ld.prescribed) | held_all | ({"lateral"} if ld.lateral == "fixed" else set())
    mid = (sim.system.midline if ld.lateral == "fixed" and sim.system.midline is not None
           else np.zeros(sim.n_atoms, bool))
    atoms, comps = [], []
    for a in sim.free_idx:
        for c, name in enumerate(COMPONENTS):
            if name in held_all or (name == "lateral" and mid[a]):
                continue
            atoms.append(int(a))
            comps.append(c)
    groups = [(sim.grip_idx, c) for c, name in enumerate(COMPONENTS) if name not in held_grip]
    return Dofs(np.array(atoms, int), np.array(comps, int), groups)
