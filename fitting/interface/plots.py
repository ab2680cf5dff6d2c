"""The figures of an interface fit: W0, W1 and their fits; the atom-monolayer and the bilayer landscapes.

Each figure is a matplotlib Figure of its own (no pyplot, so no global backend), written atomically as PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gnrvdw.files import atomic_savefig

from ..dc import AtomMonolayer, sheet_atoms_A, stacking_shift_A
from .appendix import PowerFit, a9_model_meV

#: resolution of the PNGs
DPI = 110


def _save(fig: Figure, path: Path) -> None:
    atomic_savefig(fig, path, format="png", dpi=DPI)


def _w0_w1_fits(path: Path, z, w0, w1, f0: PowerFit, f1: PowerFit, alts: dict, W: AtomMonolayer, z0_A: float):
    """W0, W1 (Eq A5 two-point), their A6, A7 and exponential fits, and the residuals."""
    lo, hi = f0.window_A
    m = (z >= lo - 1e-9) & (z <= hi + 1e-9)
    fig = Figure(figsize=(10, 7))
    ax = fig.subplots(2, 2, sharex=True)
    ax[0, 0].plot(z, w0, "k.", ms=3, label="DC two-point W0")
    ax[0, 0].plot(z, f0(z), "r-", label=f"A6 fit {lo}-{hi} A")
    ax[0, 0].set_ylim(min(w0[m].min(), -50) * 1.1, 20)
    ax[0, 0].set_ylabel("W0 (meV)")
    ax[0, 0].legend()
    ax[1, 0].plot(z[m], f0(z[m]) - w0[m], "r-")
    ax[1, 0].axhline(0, color="k", lw=0.5)
    ax[1, 0].set_ylabel("A6 fit - DC (meV)")
    ax[1, 0].set_xlabel("z (A)")
    ax[0, 1].semilogy(z, -w1, "k.", ms=3, label="DC two-point -W1")
    ax[0, 1].semilogy(z, np.abs(f1(z)), "r-", label="|A7 fit|")
    styles = ["b--", "g:"]
    for (name, fa), st in zip(alts.items(), styles):
        ax[0, 1].semilogy(z, -fa(z), st, label=f"-W1 {name}")
    ax[0, 1].set_ylabel("-W1 (meV)")
    ax[0, 1].legend()
    ax[1, 1].plot(z[m], f1(z[m]) - w1[m], "r-", label="A7")
    for (name, fa), st in zip(alts.items(), styles):
        ax[1, 1].plot(z[m], fa(z[m]) - w1[m], st, label=name)
    ax[1, 1].axhline(0, color="k", lw=0.5)
    ax[1, 1].set_ylabel("fit - DC (meV)")
    ax[1, 1].set_xlabel("z (A)")
    ax[1, 1].legend()
    for a in ax.ravel():
        a.axvline(z0_A, color="0.6", lw=0.5)
    fig.suptitle(f"W0(z), W1(z) (Eq A5 two-point) and fits (A6, A7, exponential); {W.variant.name} variant")
    fig.tight_layout()
    _save(fig, path)


def _atom_landscape(path: Path, W: AtomMonolayer, z0_A: float):
    """Fig A1: the atom-monolayer landscape at z0."""
    a = W.bond_A
    g = np.linspace(-2.5 * a, 2.5 * a, 121)
    X, Y = np.meshgrid(g, g)
    E = W(X, Y, z0_A)
    fig = Figure(figsize=(6, 5))
    ax = fig.subplots()
    cs = ax.contourf(X, Y, E, 30, cmap="viridis")
    fig.colorbar(cs, label="W_DC (meV)")
    at = sheet_atoms_A(3.0 * a, a)
    ax.plot(at[:, 0], at[:, 1], "wo", ms=4)
    ax.set_aspect("equal")
    ax.set_xlim(g[0], g[-1])
    ax.set_ylim(g[0], g[-1])
    ax.set_xlabel("x (A, zigzag)")
    ax.set_ylabel("y (A, armchair)")
    ax.set_title(f"C atom on graphene, z = {z0_A:.3f} A (cf. Fig A1b)")
    fig.tight_layout()
    _save(fig, path)


def _bilayer_landscape(path: Path, W: AtomMonolayer, z0_A: float, direct: dict):
    """Fig A2: the bilayer landscape (shift from AA) of the DC, and the direct A9 fit's miss of it."""
    a = W.bond_A
    g = np.linspace(-2.0 * a, 2.0 * a, 61)
    X, Y = np.meshgrid(g, g)
    E = W.bilayer_meV_per_atom(X, Y, z0_A)
    Efit = a9_model_meV(direct, X, Y + a, np.full_like(X, z0_A), a)
    fig = Figure(figsize=(11, 4.6))
    ax = fig.subplots(1, 2)
    cs = ax[0].contourf(X, Y, E, 30, cmap="viridis")
    fig.colorbar(cs, ax=ax[0], label="meV/atom")
    for name in ("AA", "AB", "SP"):
        sx, sy = stacking_shift_A(name, a)
        ax[0].plot(sx, sy, "w+")
        ax[0].annotate(name, (sx, sy), color="w")
    ax[0].set_title(f"DC bilayer energy per atom, z = {z0_A:.3f} A (cf. Fig A2b)")
    cs = ax[1].contourf(X, Y, Efit - E, 30, cmap="coolwarm")
    fig.colorbar(cs, ax=ax[1], label="meV/atom")
    ax[1].set_title("direct A9 fit - DC")
    for a_ in ax:
        a_.set_aspect("equal")
        a_.set_xlabel("shift x from AA (A)")
        a_.set_ylabel("shift y from AA (A)")
    fig.tight_layout()
    _save(fig, path)


def plot_fits(out_dir: Path, z, w0, w1, f0: PowerFit, f1: PowerFit, alts: dict, W: AtomMonolayer, z0_A: float,
              direct: dict) -> list[str]:
    """The three figures into ``out_dir``; returns their file names."""
    _w0_w1_fits(out_dir / "W0_W1_fits.png", z, w0, w1, f0, f1, alts, W, z0_A)
    _atom_landscape(out_dir / "landscape_atom.png", W, z0_A)
    _bilayer_landscape(out_dir / "landscape_bilayer.png", W, z0_A, direct)
    return ["W0_W1_fits.png", "landscape_atom.png", "landscape_bilayer.png"]
