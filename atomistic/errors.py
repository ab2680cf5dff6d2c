"""Errors of the atomistic engine.

Bad input (a geometry or option that cannot be built or run) raises
:class:`AtomisticSetupError`, a ``ValueError`` (the CLI turns it into exit 2);
a LAMMPS failure or a minimiser that does not converge during a run raises
:class:`LammpsRunError`, a ``RuntimeError`` (exit 1; finished steps stay on disk).
Both carry one-line messages.
"""


class AtomisticSetupError(ValueError):
    """The requested geometry, potential or loading cannot be set up."""


class LammpsRunError(RuntimeError):
    """LAMMPS failed (an error, lost atoms) or a minimisation did not converge."""
