"""gnrvdw: peeling and sliding of graphene nanoribbons on graphene.

A continuum model (:mod:`gnrvdw.continuum`), an atomistic reference (:mod:`gnrvdw.atomistic`), the fits that
connect them (:mod:`gnrvdw.fitting`) and the scenes, engines and reports that cross-check them
(:mod:`gnrvdw.validation`).  The functions here are the API the ``gnrvdw`` command calls
(:mod:`gnrvdw.validation.api`)::

    import gnrvdw
    scene = gnrvdw.Scene.from_toml("examples/slide_zigzag_constrained_L5.toml")
    result = gnrvdw.run(scene)            # engine="continuum" (default) or "lammps"
    print(result.peak_force_nN)
    atoms = gnrvdw.build(scene)           # the atomistic structure, an ase.Atoms
"""

from importlib.metadata import version as _version

from gnrvdw.validation.api import Comparison, Result, build, compare, report, run
from gnrvdw.validation.scene import Scene, SceneError

__version__ = _version("gnrvdw")

__all__ = ["Scene", "SceneError", "Result", "Comparison", "run", "build", "compare", "report", "__version__"]
