"""Figures: curve.png of a run, and the paper's Fig. 2 (tractions) and Fig. 9 (energy landscape)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gnrvdw.continuum import InterfaceParams, potential  # noqa: E402
from gnrvdw.continuum import closed_form as cf  # noqa: E402
from gnrvdw.continuum.loading import mode as loading_mode  # noqa: E402
from gnrvdw.files import atomic_savefig  # noqa: E402

from .predictions import force_curve  # noqa: E402
from .scene import scene_from_mapping  # noqa: E402


def _save(fig, path: Path, dpi: int = 120, fast: bool = False) -> None:
    """Whole or not at all (temp file + rename); ``fast``: light PNG compression (zlib level 1: ~20 % less time,
    a larger file), for the plot every run writes."""
    atomic_savefig(fig, path, dpi=dpi, **({"pil_kwargs": {"compress_level": 1}} if fast else {}))
    plt.close(fig)


def plot_curve(result: dict, path: Path) -> None:
    """Force vs end displacement of a run, all three components, and the closed form that applies to the scene
    (``predictions.force_curve``: rigid flake or long ribbon, named with its equation) or a note that none does."""

    curve = result["curve"]
    d = np.asarray(curve["end_displacement_nm"], float)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for comp, style in (("axial", "-"), ("lateral", "--"), ("normal", "-.")):
        f = np.asarray([np.nan if v is None else v for v in curve["force_nN"][comp]], float)
        if np.any(np.abs(np.nan_to_num(f)) > 0):
            ax.plot(d, f, style, lw=1.4, label=f"{comp} ({result['engine']})")
    try:
        scene_dict = {k: v for k, v in result["scene"].items() if k != "version"}
        pred = force_curve(scene_from_mapping(scene_dict), np.linspace(0, d.max() if len(d) else 1, 400))
    except Exception:  # a plot never fails a run
        pred = None
    if pred is not None:
        label, f = pred
        dd = np.linspace(0, d.max() if len(d) else 1, 400)
        ylim = ax.get_ylim()
        ax.plot(dd, f, ":", color="k", lw=1.2, label=f"closed form, {label}")
        ax.set_ylim(min(ylim[0], 0), max(ylim[1], 1.05 * float(np.nanmax(f)) if "linear" not in label else ylim[1]))
    else:  # say so rather than draw a closed form that does not apply (a chiral direction, the lifted modes)
        ax.plot([], [], " ", label="no closed form applies")
    mode = result["scene"]["loading"]["mode"]
    ax.set_xlabel(f"end displacement (nm) [{loading_mode(mode).controlled}]")
    ax.set_ylabel("force on the ribbon (nN)")
    ax.set_title(f"{result['scene'].get('name', '')}: {mode}, {result['engine']}", fontsize=10)
    ax.axhline(0, color="0.7", lw=0.6)
    ax.legend(fontsize=8)
    # fixed margins instead of tight_layout (which draws the figure once more) and 100 dpi: every run writes
    # this plot, and for a sub-second continuum run it is most of the runner's own cost
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.12, top=0.93)
    _save(fig, path, dpi=100, fast=True)


def plot_tractions(path: Path, ip: InterfaceParams = InterfaceParams()) -> None:
    """Fig. 2: normal traction vs separation; shear tractions vs sliding in x and y, with the linearised lines."""
    a, z0, g0 = ip.bond_nm, ip.z0_nm, ip.gamma0_eV_per_nm2
    tx = cf.tau_xm_eV_per_nm3(ip)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    uz = np.linspace(-0.1 * z0, 2.0 * z0, 400)
    sig = potential.sigma0(uz, ip)
    axes[0].plot(uz / z0, sig / (g0 / z0), label="Eq (8)")
    axes[0].plot(uz / z0, cf.k_z_eV_per_nm4(ip) * uz / (g0 / z0), "--", label="Eq (12) linear")
    axes[0].set(xlabel=r"$u_z/z_0$", ylabel=r"$\sigma/(\Gamma_0/z_0)$", ylim=(-1, 2.5), title="(a) normal")
    ux = np.linspace(0, 2 * math.sqrt(3) * a, 400)
    u = np.stack([ux, 0 * ux, 0 * ux], -1)
    axes[1].plot(ux / a, potential.tractions(u, ip)[1] / tx, label="Eq (16)")
    axes[1].plot(ux / a, cf.k_x_eV_per_nm4(ip) * ux / tx, "--", label="Eq (23) linear")
    axes[1].set(xlabel=r"$u_x/a$", ylabel=r"$\tau_x/\tau_{xm}$", ylim=(-2.2, 2.2), title="(b) zigzag (x)")
    uy = np.linspace(0, 6 * a, 400)
    u = np.stack([0 * uy, uy, 0 * uy], -1)
    axes[2].plot(uy / a, potential.tractions(u, ip)[2] / tx, label="Eq (28)")
    axes[2].plot(uy / a, cf.k_y_eV_per_nm4(ip) * uy / tx, "--", label="Eq (33) linear")
    axes[2].set(xlabel=r"$u_y/a$", ylabel=r"$\tau_y/\tau_{xm}$", ylim=(-2.2, 2.2), title="(c) armchair (y)")
    for ax in axes:
        ax.axhline(0, color="0.7", lw=0.6)
        ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def plot_landscape(path: Path, ip: InterfaceParams = InterfaceParams()) -> None:
    """Fig. 9: U(ux, uy, 0) over the plane with AB, AA and SP marked."""
    a = ip.bond_nm
    x = np.linspace(-2.2 * a, 2.2 * a, 300)
    y = np.linspace(-1.5 * a, 3.5 * a, 300)
    X, Y = np.meshgrid(x, y)
    U = potential.energy_density(np.stack([X, Y, 0 * X], -1), ip)
    fig, ax = plt.subplots(figsize=(6, 6))
    cs = ax.contourf(X / a, Y / a, (U + ip.gamma0_eV_per_nm2) * 1e3, 40, cmap="viridis")
    fig.colorbar(cs, ax=ax, label=r"$U + \Gamma_0$ (meV/nm$^2$)")
    for points, marker, label, color in (*_special_stackings(ip, x, y),):
        ax.plot(points[:, 0] / a, points[:, 1] / a, marker, ms=6, ls="none", label=label, color=color, mec="k")
    ax.set(xlabel=r"$u_x/a$ (zigzag)", ylabel=r"$u_y/a$ (armchair)", aspect="equal",
           title="Interlayer energy landscape at $u_z=0$ (Fig. 9)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def _special_stackings(ip: InterfaceParams, x: np.ndarray, y: np.ndarray):
    """AB/BA minima, AA maxima and SP saddles of Eq (3) inside the plotted window.

    Substrate lattice vectors a1 = (sqrt3 a, 0), a2 = (sqrt3 a / 2, 3a / 2); minima
    (f = 0) at the lattice and the lattice shifted by (0, -a); maxima (AA, f = 4.5)
    at the lattice shifted by (0, a); saddles (f = 1/2) halfway between
    neighbouring minima.
    """
    a, s3 = ip.bond_nm, math.sqrt(3.0)
    n = np.arange(-4, 5)
    n1, n2 = np.meshgrid(n, n)
    lattice = np.stack([s3 * a * n1.ravel() + 0.5 * s3 * a * n2.ravel(), 1.5 * a * n2.ravel()], -1)
    minima = np.concatenate([lattice, lattice + [0.0, -a]])
    maxima = lattice + [0.0, a]
    pairs = minima[:, None, :] - minima[None, :, :]
    i, j = np.nonzero(np.isclose(np.linalg.norm(pairs, axis=-1), a))
    saddles = np.unique(np.round(0.5 * (minima[i] + minima[j]), 9), axis=0)

    def inside(p):
        return p[(p[:, 0] >= x[0]) & (p[:, 0] <= x[-1]) & (p[:, 1] >= y[0]) & (p[:, 1] <= y[-1])]

    return ((inside(minima), "o", "AB", "w"), (inside(maxima), "^", "AA", "r"), (inside(saddles), "s", "SP", "orange"))
