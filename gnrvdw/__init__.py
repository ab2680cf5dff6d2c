"""gnrvdw: peeling and sliding of graphene nanoribbons on graphene.

A continuum model (:mod:`gnrvdw.continuum`), an atomistic reference (:mod:`gnrvdw.atomistic`), the fits that
connect them (:mod:`gnrvdw.fitting`) and the scenes, engines and reports that cross-check them
(:mod:`gnrvdw.validation`).  The names here are the API the ``gnrvdw`` command calls
(:mod:`gnrvdw.validation.api`)::

    import gnrvdw
    scene = gnrvdw.Scene.from_toml("examples/slide_zigzag_constrained_L5.toml")
    result = gnrvdw.run(scene)            # engine="continuum" (default) or "lammps"
    print(result.peak_force_nN)
"""

import importlib
from importlib.metadata import version as _version

__version__ = _version("gnrvdw")

#: the API's names and the module that holds each, loaded on first use (PEP 562): importing a subpackage
#: (``gnrvdw.continuum``, the foundation, ``gnrvdw.validation.cli`` for ``gnrvdw analytic``) imports this package
#: first, and should not pay for the engines, LAMMPS, ASE and matplotlib (1.2 s of a 1.6 s start, measured)
_API = {"Scene": "gnrvdw.validation.scene", "SceneError": "gnrvdw.validation.scene",
        "Result": "gnrvdw.validation.api", "Comparison": "gnrvdw.validation.api", "run": "gnrvdw.validation.api",
        "compare": "gnrvdw.validation.api", "report": "gnrvdw.validation.api", "build": "gnrvdw.validation.api"}

__all__ = [*_API, "__version__"]


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'gnrvdw' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
