"""Quasi-static, displacement-controlled peeling and sliding of a ribbon on graphene with LAMMPS (units metal).

:mod:`.interactions` the force field (REBO/AIREBO/Tersoff inside the ribbon, Kolmogorov-Crespi between the layers),
:mod:`.options` the minimiser, the load path and the adaptive steps, :mod:`.simulation` the LAMMPS session holding
the built system, :mod:`.phases` the fixes of each phase, :mod:`.driver` the run step by step, :mod:`.saddle` the
exits along a negative stiffness mode, :mod:`.checkpoint` a run's state, :mod:`.deck` the run's start as a plain
LAMMPS input (in.lammps), :mod:`.spacing` the KC equilibrium spacing of the rigid bilayer.

The package imports none of them here: :mod:`.options` alone (the defaults the scene and the budget read) needs
only numpy, the others bring scipy and LAMMPS.
"""
