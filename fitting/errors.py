"""Error classes of the fitting package.

``FitError`` is bad input (a malformed KC file, an empty z-window, an unknown
variant): its message is one line naming the key/value and what is allowed, so
the CLI can turn it into exit status 2.  ``FitConvergenceError`` is a run
failure: a least-squares fit that did not converge.
"""


class FitError(ValueError):
    """An input to a fit is outside what is allowed (one-line message)."""


class FitConvergenceError(RuntimeError):
    """A fit did not converge (one-line message)."""
