"""gnrvdw: peeling and sliding of graphene nanoribbons on graphene.

A continuum model (:mod:`gnrvdw.continuum`), an atomistic reference (:mod:`gnrvdw.atomistic`), the fits that
connect them (:mod:`gnrvdw.fitting`) and the scenes, engines and reports that cross-check them
(:mod:`gnrvdw.validation`).
"""

from importlib.metadata import version as _version

__version__ = _version("gnrvdw")
