"""One stacking convention in both engines: the KC energy of the built ribbon moved rigidly along its axis (real
LAMMPS) against the continuum's b L [U(u) - U(0)] of the same ribbon (b = N_C A0 / L, the fitted interface of the same
KC file), for 0, 30, 45 and 90 degrees: the same shape and amplitude.

A rigid flat flake is where the two descriptions coincide exactly: each flake atom sees the atom-monolayer energy of
the substrate, and the continuum's U per atom is that energy averaged over the two sublattices, so any difference is
the interface fit itself plus the ribbon's edges (the continuum has none)."""

import math
from pathlib import Path

import numpy as np
import pytest

from continuum import load_parameter_file
from continuum.potential import InterfacePotential

ROOT = Path(__file__).resolve().parents[1]
A = 0.142


def _md_profile(angle, u_nm):
    from atomistic.build import KC_AB_SPACINGS_NM, build_system
    from atomistic.lammps_run import RibbonSimulation
    spacing = KC_AB_SPACINGS_NM[("CC.KC-full", 1.6, True)]
    s = build_system(3.0, 1.0, angle, edges="hydrogen", spacing_nm=spacing, travel_nm=(3 * A, 0.0, 0.0))
    e = []
    with RibbonSimulation(s) as sim:
        x0 = sim.positions_A()
        for u in u_nm:
            x = x0.copy()
            x[sim.ribbon_idx, 0] += 10.0 * u          # LAMMPS works in the ribbon frame: x is the axis
            sim.set_positions_A(x)
            e.append(sim.evaluate()[0])
    n_c = int((s.ribbon & (s.symbols == "C")).sum())
    return np.array(e) - e[0], n_c, spacing


@pytest.mark.lammps
@pytest.mark.parametrize("angle", [0.0, 30.0, 45.0, 90.0])
def test_rigid_axial_translation_energy_md_vs_continuum(angle):
    ip = load_parameter_file(ROOT / "docs/fits/interface_CC.KC-full_md/interface.toml")[0]
    u = np.linspace(0.0, 3.0 * A, 25)
    e_md, n_c, spacing = _md_profile(angle, u)
    pot = InterfacePotential(ip, angle)
    pts = np.stack([u, np.zeros_like(u), np.full_like(u, spacing - ip.z0_nm)], axis=1)
    e_c = n_c * ip.cell_area_nm2 * (pot.energy(pts) - pot.energy(pts[:1]))
    corr = np.corrcoef(e_md, e_c)[0, 1]
    amp_md, amp_c = np.ptp(e_md), np.ptp(e_c)
    assert corr >= 0.99, (angle, corr)
    assert amp_c == pytest.approx(amp_md, rel=0.02), (angle, amp_c, amp_md)
