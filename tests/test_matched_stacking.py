"""One stacking convention in both engines: the KC energy of the built ribbon moved rigidly along its axis (real
LAMMPS) against the continuum's b L [U(u) - U(0)] of the same ribbon (b = N_C A0 / L, the fitted interface of the same
KC file), for 0, 30, 45 and 90 degrees: the same shape and amplitude.

A rigid flat flake is where the two descriptions coincide exactly: each flake atom sees the atom-monolayer energy of
the substrate, and the continuum's U per atom is that energy averaged over the two sublattices, so any difference is
the interface fit itself plus the ribbon's edges (the continuum has none).

The ribbon is 0.8 nm wide so that its two sublattices hold the same number of atoms at every angle.  An extra atom
on one sublattice adds half that atom's own corrugation, which the continuum (a sublattice-averaged areal density)
cannot carry: measured on the 1 nm zigzag ribbon (5 chains, N_C odd), continuum / MD amplitude 1.026 at L = 3 nm
(62 on-top, 61 hollow), 0.975 at L = 2.9 nm (56, 57), 1.016 at L = 5 nm (102, 101) -- a 1/N_C edge effect."""


import numpy as np
import pytest

from gnrvdw.continuum import load_parameter_file
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.continuum.potential import InterfacePotential

A = 0.142


def _md_profile(angle, u_nm):
    from gnrvdw.atomistic.builder import KC_AB_SPACINGS_NM, build_system, registry_distances_nm
    from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation
    spacing = KC_AB_SPACINGS_NM[("CC.KC-full", 1.6, True)]
    s = build_system(3.0, 0.8, angle, edges="hydrogen", spacing_nm=spacing, travel_nm=(3 * A, 0.0, 0.0))
    d = registry_distances_nm(s)
    assert np.isclose(d, 0.0, atol=1e-9).sum() == np.isclose(d, A, atol=1e-9).sum()  # balanced sublattices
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
    ip = load_parameter_file(BUNDLED_FITS / "interface_CC.KC-full_md" / "interface.toml")[0]
    u = np.linspace(0.0, 3.0 * A, 25)
    e_md, n_c, spacing = _md_profile(angle, u)
    pot = InterfacePotential(ip, angle)
    pts = np.stack([u, np.zeros_like(u), np.full_like(u, spacing - ip.z0_nm)], axis=1)
    e_c = n_c * ip.cell_area_nm2 * (pot.energy(pts) - pot.energy(pts[:1]))
    corr = np.corrcoef(e_md, e_c)[0, 1]
    amp_md, amp_c = np.ptp(e_md), np.ptp(e_c)
    assert corr >= 0.99, (angle, corr)
    assert amp_c == pytest.approx(amp_md, rel=0.02), (angle, amp_c, amp_md)
