"""Error classes shared by the continuum engine.

``ParameterError`` is a set-up failure (bad input: the message names the key or
value and what is allowed); ``SolverError`` is a run failure.  Both are
``ValueError``/``RuntimeError`` subclasses so plain scripts can catch them.
"""


class ParameterError(ValueError):
    """A parameter or input value is outside what is allowed."""


class SolverError(RuntimeError):
    """The continuum solver could not continue (non-convergence, step too large)."""
