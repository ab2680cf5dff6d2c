"""Write the API reference from the docstrings: ``python docs/make_api.py [OUT]`` (default ``api/``), with pdoc.

Every module of the namespace is named explicitly: a package whose ``__all__`` lists only its names would otherwise
hide its submodules from pdoc.
"""

from __future__ import annotations

import pkgutil
import sys
from pathlib import Path

import pdoc

import gnrvdw
import gnrvdw.atomistic
import gnrvdw.continuum
import gnrvdw.fitting
import gnrvdw.validation

PACKAGES = (gnrvdw, gnrvdw.continuum, gnrvdw.atomistic, gnrvdw.fitting, gnrvdw.validation)


def modules() -> list[str]:
    """The names of every module of the namespace, packages first."""
    names = []
    for package in PACKAGES:
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]
    return list(dict.fromkeys(names))


def main(out: str = "api") -> Path:
    folder = Path(out)
    pdoc.pdoc(*modules(), output_directory=folder)
    return folder / "index.html"


if __name__ == "__main__":
    print(main(*sys.argv[1:]))
