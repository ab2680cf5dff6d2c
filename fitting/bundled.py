"""The parameter fits that ship with gnrvdw (package data): each folder holds its parameter TOML, fit.json and plots.

They seed the fit cache when a scene asks for the same potential with the same settings, so the default scenes
need no refit; ``docs/make_fits.py`` regenerates them.
"""

from pathlib import Path

BUNDLED_FITS = Path(__file__).resolve().parent / "fits"
