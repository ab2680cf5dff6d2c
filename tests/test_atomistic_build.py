"""Geometry of the atomistic engine (ASE side, no LAMMPS): bonds, size, orientation, registry, trimming."""

import math

import numpy as np
import pytest
from ase.io import read, write
from scipy.spatial import cKDTree

from gnrvdw.atomistic.analysis import binned_fields, lattice_period_nm, soliton
from gnrvdw.atomistic.builder import (build_system, registry_distances_nm, ribbon_rotation, shift_ribbon, start_stacking,
                                    write_lammps_data)
from gnrvdw.atomistic.errors import AtomisticSetupError
from gnrvdw.atomistic.structure import to_atoms
from gnrvdw.constants import BOND_NM, CH_BOND_NM

A = BOND_NM


def _bonds(system):
    xy = system.positions_nm[system.ribbon & (system.symbols == "C")]
    pairs = np.array(sorted(cKDTree(xy).query_pairs(1.2 * A)))
    return xy, pairs


@pytest.mark.parametrize("orientation,angle", [("zigzag", 0.0), ("armchair", 90.0), ("chiral", 13.9)])
def test_bonds_size_and_orientation(orientation, angle):
    L, b = 2.6, 1.0
    s = build_system(L, b, angle)
    xy, pairs = _bonds(s)
    d = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
    assert np.allclose(d, A, atol=1e-9)                       # every C-C bond is a
    coord = np.bincount(pairs.ravel(), minlength=len(xy))
    assert set(coord) <= {2, 3}                                # no dangling atoms
    # orientation: in the paper frame the bonds point at 90, 210, 330 deg (zigzag chains along x),
    # so in the ribbon frame every bond direction is (90 - angle) mod 60
    rib = (xy[pairs[:, 1]] - xy[pairs[:, 0]]) @ ribbon_rotation(angle).T
    phi = np.degrees(np.arctan2(rib[:, 1], rib[:, 0]))
    assert np.allclose(np.mod(phi - (90.0 - angle) + 1e-6, 60.0), 0.0, atol=1e-5)
    # length: the window [0, L) keeps the lattice up to one axial period short of L
    period = lattice_period_nm(angle) if orientation != "chiral" else 0.6
    assert L - period - A <= s.info["extent_s_nm"] <= L
    # width: N_C * A_atom / L is the requested b to within half a row step (zigzag rows 1.5 a)
    assert abs(s.info["effective_width_nm"] - b) <= 0.75 * A + 0.02
    assert s.info["extent_t_nm"] <= b + 1e-9
    # frame: the ribbon is flat at the spacing, the substrate is the plane z = 0
    assert np.allclose(s.positions_nm[s.ribbon, 2], s.spacing_nm)
    assert np.allclose(s.positions_nm[s.substrate, 2], 0.0)


def test_zigzag_axis_is_paper_x():
    """Our builder (not ASE's graphene_nanoribbon, which lies in x-z along z) puts a zigzag ribbon along x."""
    s = build_system(3.0, 0.8, 0.0)
    r = s.positions_nm[s.ribbon]
    assert np.ptp(r[:, 0]) > 2.5 and np.ptp(r[:, 1]) < 1.0 and np.ptp(r[:, 2]) == 0.0
    # a bond along y exists (the armchair direction), none along x
    xy, pairs = _bonds(s)
    v = xy[pairs[:, 1]] - xy[pairs[:, 0]]
    assert np.any(np.isclose(np.abs(v[:, 1]), A)) and not np.any(np.isclose(np.abs(v[:, 0]), A))


@pytest.mark.parametrize("angle", [0.0, 90.0, 13.9])
def test_ab_registry_half_on_atoms_half_on_centres(angle):
    s = build_system(2.5, 1.0, angle)
    assert s.registry == start_stacking(angle) and s.summary()["registry"] == s.registry
    d = registry_distances_nm(s)
    on_atom, on_centre = np.isclose(d, 0.0, atol=1e-9), np.isclose(d, A, atol=1e-9)
    assert np.all(on_atom | on_centre)                    # every atom is at an AB site
    assert abs(on_atom.sum() - on_centre.sum()) <= 2       # half and half (edges may leave one over)
    aa = registry_distances_nm(build_system(2.5, 1.0, angle, registry="AA"))
    assert np.allclose(aa, 0.0, atol=1e-9)


def _axial_nm(angle):
    return np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.0])


def test_stacking_convention():
    """The continuum's Eq. (3) convention: from the start, AA lies a along +y; 30 deg starts in BA, 90 deg in AB."""
    assert [start_stacking(t) for t in (0.0, 30.0, 45.0, 60.0, 90.0, 120.0, 150.0, 13.9)] == \
        ["AB", "BA", "BA", "AB", "AB", "AB", "BA", "BA"]
    # AB is the AA ribbon shifted by (0, -a), BA by (0, +a): the same atoms, translated
    aa = build_system(2.5, 1.0, 90.0, registry="AA")
    for reg, dy in (("AB", -A), ("BA", A)):
        s = build_system(2.5, 1.0, 90.0, registry=reg)
        assert np.allclose(s.positions_nm[s.ribbon], aa.positions_nm[aa.ribbon] + [0.0, dy, 0.0], atol=1e-12)
    # a +axial translation by a takes both armchair ribbons (30 and 90 deg) to AA (every atom over an atom)
    # and by 2.5 a to SP; the zigzag one (0 deg) never passes AA
    for angle in (30.0, 90.0, 150.0):
        s = build_system(2.5, 1.0, angle)
        assert np.allclose(registry_distances_nm(shift_ribbon(s, A * _axial_nm(angle))), 0.0, atol=1e-9)
        sp = registry_distances_nm(shift_ribbon(s, 2.5 * A * _axial_nm(angle)))
        assert np.all(np.isclose(sp, A / 2, atol=1e-9) | np.isclose(sp, math.sqrt(3) * A / 2, atol=1e-9))
    z = build_system(2.5, 1.0, 0.0)
    for k in range(1, 12):
        assert registry_distances_nm(shift_ribbon(z, k * math.sqrt(3) * A / 12 * _axial_nm(0.0))).max() > 0.4 * A


def test_armchair_30_and_90_are_the_same_ribbon():
    """Cut around a hexagon centre, the 30 deg ribbon is the 90 deg one turned by -60 deg (and moved by a
    lattice vector): the same atoms on the same landscape, so the two orientations are one scene."""
    for edges in ("bare", "hydrogen"):
        s90, s30 = build_system(3.0, 1.0, 90.0, edges=edges), build_system(3.0, 1.0, 30.0, edges=edges)
        h = np.array([0.0, -A, 0.0])
        turned = (s90.positions_nm[s90.ribbon] - h) @ ribbon_rotation(60.0).T + h
        r30 = s30.positions_nm[s30.ribbon]
        move = r30.mean(axis=0) - turned.mean(axis=0)
        assert np.allclose(move, [math.sqrt(3) * A / 2, 1.5 * A, 0.0], atol=1e-12)     # the lattice vector a2
        d, _ = cKDTree(r30).query(turned + move)
        assert len(r30) == len(turned) and d.max() < 1e-12
        assert s90.info == pytest.approx(s30.info)


def test_hydrogen_edges():
    s = build_system(2.5, 1.0, 0.0, edges="hydrogen")
    H = s.positions_nm[s.ribbon & (s.symbols == "H")]
    C = s.positions_nm[s.ribbon & (s.symbols == "C")]
    d, _ = cKDTree(C).query(H)
    assert np.allclose(d, CH_BOND_NM, atol=1e-9)
    xy, pairs = _bonds(s)
    coord = np.bincount(pairs.ravel(), minlength=len(xy))
    assert len(H) == np.sum(coord == 2)                    # one H per two-coordinated C


def test_substrate_covers_cutoff_and_travel():
    cut, travel = 1.0, (0.4, 0.2, 0.0)
    s = build_system(2.5, 0.8, 13.9, cutoff_nm=cut, travel_nm=travel, margin_nm=0.0)
    big = build_system(2.5, 0.8, 13.9, cutoff_nm=cut + 3.0, travel_nm=travel, margin_nm=0.0)
    R = ribbon_rotation(13.9)
    rib = s.ribbon_frame_nm()[s.ribbon]
    sub_big = big.ribbon_frame_nm()[big.substrate]
    # every substrate site within the cutoff of the ribbon's footprint moved by the travel must be there
    lo, hi = rib.min(axis=0), rib.max(axis=0)
    need = ((sub_big[:, 0] >= lo[0] - cut - travel[0] + 1e-9) & (sub_big[:, 0] <= hi[0] + cut + travel[0] - 1e-9)
            & (sub_big[:, 1] >= lo[1] - cut - travel[1] + 1e-9) & (sub_big[:, 1] <= hi[1] + cut + travel[1] - 1e-9))
    have = cKDTree(s.ribbon_frame_nm()[s.substrate][:, :2])
    dist, _ = have.query(sub_big[need][:, :2])
    assert np.all(dist < 1e-9)
    assert s.substrate.sum() < big.substrate.sum() / 2      # and it is trimmed
    assert np.allclose(R @ np.array([1.0, 0.0, 0.0]), [math.cos(math.radians(13.9)), -math.sin(math.radians(13.9)), 0])


def test_grip_and_tail_groups():
    s = build_system(3.0, 0.8, 90.0, grip_nm=0.4)
    sr = s.s_nm[s.ribbon & (s.symbols == "C")]
    assert np.isclose(sr.min(), 0.0)
    smax = sr.max()
    assert np.all(s.s_nm[s.grip] >= smax - 0.4 - 1e-9)
    assert np.all(s.s_nm[s.ribbon & ~s.grip] < smax - 0.4)
    assert np.all(s.s_nm[s.tail] <= 0.4 + 1e-9) and s.tail.sum() > 0
    assert not np.any(s.grip & s.substrate)


def test_writers_roundtrip(tmp_path):
    s = build_system(2.5, 0.8, 90.0, edges="hydrogen")
    write(tmp_path / "s.extxyz", to_atoms(s), format="extxyz")
    atoms = read(tmp_path / "s.extxyz")
    assert np.allclose(atoms.positions, s.positions_nm * 10.0)
    assert np.array_equal(atoms.arrays["layer"], s.ribbon.astype(int))
    assert np.array_equal(atoms.arrays["grip"].astype(bool), s.grip)
    text = write_lammps_data(s, tmp_path / "s.data").read_text().splitlines()
    i = text.index("Atoms # full") + 2
    rows = np.array([r.split() for r in text[i:i + len(s.symbols)]], float)
    assert np.array_equal(rows[:, 1], s.mol_id) and np.array_equal(rows[:, 2], s.types)
    assert np.allclose(rows[:, 4:7], s.ribbon_frame_nm() * 10.0, atol=1e-8)   # ribbon frame in the data file
    assert to_atoms(s).info["frame"].startswith("paper")


def test_bad_geometry_is_one_line_error():
    with pytest.raises(AtomisticSetupError, match="width_nm"):
        build_system(2.0, 0.1, 0.0)
    with pytest.raises(AtomisticSetupError, match="grip_nm"):
        build_system(1.0, 1.0, 0.0, grip_nm=0.6)
    with pytest.raises(AtomisticSetupError, match="edges"):
        build_system(2.0, 1.0, 0.0, edges="fluorine")


def test_fields_of_a_uniform_stretch_and_a_bump():
    """The binned strain of an affine stretch is the stretch; a Gaussian bump's FWHM is 2.355 sigma."""
    s = build_system(6.0, 0.8, 0.0)
    ref = s.ribbon_frame_nm()[s.ribbon] * 10.0
    x = ref.copy()
    x[:, 0] = ref[:, 0] * 1.01
    f = binned_fields(ref, x, lattice_period_nm(0.0))
    assert np.allclose(f.axial_strain, 0.01, atol=1e-9)
    # u_s = integral of a Gaussian strain: eps(s) = e0 exp(-(s-s0)^2 / 2 sig^2)
    from scipy.special import erf

    e0, s0, sig = 0.02, 3.0, 0.6
    sref = (ref[:, 0] - ref[:, 0].min()) / 10.0
    u = e0 * sig * math.sqrt(math.pi / 2) * (1 + erf((sref - s0) / (sig * math.sqrt(2))))
    x = ref.copy()
    x[:, 0] += u * 10.0
    f = binned_fields(ref, x, lattice_period_nm(0.0))
    sol = soliton(f.s_nm, f.axial_strain)
    assert sol["peak_strain"] == pytest.approx(e0, rel=0.05)
    assert sol["position_nm"] == pytest.approx(s0, abs=0.15)
    assert sol["fwhm_nm"] == pytest.approx(2.3548 * sig, rel=0.05)


def test_detached_angle_of_a_synthetic_peel():
    from gnrvdw.atomistic.analysis import detached_angle_deg

    s = build_system(6.0, 0.8, 0.0)
    ref = s.ribbon_frame_nm()[s.ribbon] * 10.0
    sref = (ref[:, 0] - ref[:, 0].min()) / 10.0
    theta, s0 = math.radians(60.0), 3.0
    x = ref.copy()
    up = sref > s0
    x[up, 0] = (ref[:, 0].min() / 10.0 + s0 + (sref[up] - s0) * math.cos(theta)) * 10.0
    x[up, 2] = ref[up, 2] + (sref[up] - s0) * math.sin(theta) * 10.0
    f = binned_fields(ref, x, lattice_period_nm(0.0))
    assert detached_angle_deg(f) == pytest.approx(60.0, abs=1.0)
    # the strain of a rigidly rotated strand is zero (the stretch measure is rotation invariant)
    assert np.abs(f.axial_strain[(f.s_nm < s0 - 0.5) | (f.s_nm > s0 + 0.5)]).max() < 1e-9


def test_dump_reader_sorts_ids_keeps_steps_and_truncates(tmp_path):
    """MDAnalysis reads the text dump; frames keep their load-step numbers; a resume drops redone frames."""
    from gnrvdw.atomistic.analysis import read_dump, truncate_dump

    path = tmp_path / "d.lammpstrj"
    txt = ""
    for st in (0, 10, 20):      # dump_every = 10; atoms written out of ID order as an MPI run may
        txt += (f"ITEM: TIMESTEP\n{st}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\n"
                f"ITEM: ATOMS id mol type x y z\n2 1 1 1 1 {st / 10}\n1 1 1 0 0 0\n")
    # a box whose lower corner is not the origin (ours never is): coordinates come back as LAMMPS wrote them
    txt += ("ITEM: TIMESTEP\n30\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-10 10\n-5 5\n-2 8\n"
            "ITEM: ATOMS id mol type x y z\n1 1 1 -1 -2 0.5\n2 1 1 1 2 3\n")
    path.write_text(txt)
    t = read_dump(path)
    assert list(t.steps) == [0, 10, 20, 30] and list(t.ids) == [1, 2]
    assert np.allclose(t.positions_A[:3, 1, 2], [0, 1, 2]) and np.allclose(t.positions_A[:3, 0], 0)
    assert np.allclose(t.positions_A[3], [[-1, -2, 0.5], [1, 2, 3]])
    truncate_dump(path, 15)
    assert list(read_dump(path).steps) == [0, 10]


def _rigid_axial_scan(angle, n=12, length_nm=2.5):
    """KC energy (eV, from the start) of the built ribbon moved rigidly by k * 3a / n along +axial, k = 0..n."""
    from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation

    s = build_system(length_nm, 1.0, angle, edges="hydrogen")
    with RibbonSimulation(s) as sim:
        x0 = sim.positions_A()
        e = []
        for k in range(n + 1):
            x = x0.copy()
            x[sim.ribbon_idx, 0] += k * 3.0 * A / n * 10.0       # LAMMPS runs in the ribbon frame: x is axial
            sim.set_positions_A(x)
            e.append(sim.evaluate()[0])
    return np.array(e) - e[0], int((s.ribbon & (s.symbols == "C")).sum())


@pytest.mark.lammps
def test_armchair_pull_passes_aa_then_ba_then_sp_in_lammps():
    """Real KC energies of a rigid +axial translation: AB -> AA (a, the largest) -> BA (2a) -> SP (2.5a) -> AB (3a),
    the continuum's (Eq. 3, Fig. 6) sequence, for both armchair axes.

    30 and 90 deg are the same ribbon up to a lattice vector (see the test above), so their profiles agree to
    round-off: 1e-8 eV, the trimmed substrates (cut differently beyond the KC cutoff) contribute nothing."""
    (e90, n), (e30, _) = _rigid_axial_scan(90.0), _rigid_axial_scan(30.0)
    assert int(np.argmax(e90)) == 4                              # AA at u = a
    assert 5e-3 < e90[4] / n < 2e-2                               # AA - AB: ~12.7 meV per C (CC.KC-full, taper)
    assert abs(e90[8]) < 0.02 * e90[4]                            # BA is a minimum like AB (edges break the tie)
    assert e90[9] > 0 and e90[10] > e90[9] > e90[8] and e90[10] > e90[11]   # SP at 2.5 a: the low barrier
    assert e90[10] < 0.15 * e90[4]
    assert np.abs(e30 - e90).max() < 1e-8


@pytest.mark.parametrize("angle,row_nm", [(0.0, 1.5 * A), (90.0, math.sqrt(3) * A / 2)])
def test_built_length_and_effective_width(angle, row_nm):
    """N_C A0 / L_built is the width of the continuum sheet with the built ribbon's carbons: rows x row spacing
    (zigzag chains 1.5 a apart, armchair dimer lines sqrt(3) a / 2), to within the ends' unequal rows."""
    A0 = 3.0 * math.sqrt(3.0) / 4.0 * A * A
    for L in (2.5, 5.0):
        s = build_system(L, 1.0, angle, edges="hydrogen")
        i = s.info
        n_c = int((s.ribbon & (s.symbols == "C")).sum())
        assert i["built_length_nm"] == pytest.approx(i["extent_s_nm"] + i["axial_spacing_nm"])
        assert i["effective_width_nm"] * i["built_length_nm"] == pytest.approx(n_c * A0, rel=1e-12)
        rows = round(i["extent_t_nm"] / row_nm) + 1
        assert i["effective_width_nm"] == pytest.approx(rows * row_nm, rel=0.025 * 2.5 / L)
        if angle == 0.0:
            assert i["axial_spacing_nm"] == pytest.approx(math.sqrt(3) * A / 2, rel=1e-9)   # uniform along zigzag
    # the numbers: zigzag 1 nm, L = 5: five chains, 203 carbons = 1.0635 b L / A0, 41 axial positions
    s = build_system(5.0, 1.0, 0.0, edges="hydrogen")
    assert int((s.ribbon & (s.symbols == "C")).sum()) == 203
    assert s.info["built_length_nm"] == pytest.approx(41 * math.sqrt(3) * A / 2, rel=1e-9)
    # the grip's length is the axial span of its carbons plus the same spacing (the segment they stand for)
    sg = s.s_nm[s.grip & (s.symbols == "C")]
    assert s.info["grip_length_nm"] == pytest.approx(np.ptp(sg) + s.info["axial_spacing_nm"])
    assert s.info["grip_length_nm"] == pytest.approx(5 * math.sqrt(3) * A / 2, rel=1e-9)   # 5 rows within 0.5 nm


def _stretch_stiffness_N_per_m(angle, lateral, hold="midline", delta_nm=0.005):
    """Axial stiffness of a free-standing ribbon (KC out of reach) between its rigid grip and a rigid tail held
    axially, with the engine's own 'slide' fixes; hold='every' freezes every atom's lateral coordinate instead."""
    from gnrvdw.atomistic.quasistatic.driver import QuasiStaticRun
    from gnrvdw.atomistic.quasistatic.options import Loading, Minimiser
    from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation

    s = build_system(2.5, 1.0, angle, edges="hydrogen", spacing_nm=2.5, cutoff_nm=1.6)
    load = Loading("axial", delta_nm, delta_nm, lateral=lateral, normal="fixed")
    with RibbonSimulation(s) as sim:
        qs = QuasiStaticRun(sim, load, Minimiser(style="cg"))
        qs.relax()
        sim.commands(["fix tsum tail setforce 0.0 NULL NULL"]
                     + (["fix every ribbon setforce NULL 0.0 NULL"] if hold == "every" else []))
        sim.command("minimize 0.0 1e-6 20000 200000")
        f0 = qs._grip_force_nN()[0]
        sim.command(f"displace_atoms grip move {delta_nm * 10:.10f} 0 0 units box")
        sim.command("minimize 0.0 1e-6 20000 200000")
        return (qs._grip_force_nN()[0] - f0) / delta_nm


@pytest.mark.lammps
@pytest.mark.parametrize("angle", [0.0, 90.0])
def test_lateral_fixed_keeps_the_uniaxial_stiffness(angle):
    """'lateral = fixed' holds the midline, as the continuum holds its centreline: the ribbon keeps its uniaxial
    stretch stiffness (measured: zigzag -0.07 %, armchair +0.1 % at L = 5 nm), where freezing every atom's
    lateral coordinate (the old meaning) blocks the Poisson contraction: +30 % zigzag, +9 % armchair."""
    free = _stretch_stiffness_N_per_m(angle, "free")
    held = _stretch_stiffness_N_per_m(angle, "fixed")
    every = _stretch_stiffness_N_per_m(angle, "fixed", hold="every")
    assert held == pytest.approx(free, rel=0.01)
    assert every > 1.05 * free


@pytest.mark.lammps
def test_constrained_start_is_an_equilibrium():
    """Relaxed free and then constrained, the start carries no reaction (it was 1.9 nN lateral at L = 5 when the
    constraints acted during the relaxation)."""
    from gnrvdw.atomistic.quasistatic.driver import QuasiStaticRun
    from gnrvdw.atomistic.quasistatic.options import Loading, Minimiser
    from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation

    s = build_system(2.5, 1.0, 0.0, edges="hydrogen")
    with RibbonSimulation(s) as sim:
        r0 = QuasiStaticRun(sim, Loading("axial", 0.01, 0.01, lateral="fixed", normal="fixed"),
                            Minimiser(style="cg")).relax()
    assert np.abs(r0.force_nN).max() < 0.01          # nN; the slide's peak at this size is ~1 nN


def test_start_steps_refine_the_first_load_steps():
    from gnrvdw.atomistic.quasistatic.options import Loading

    ld = Loading("axial", 0.3, 0.0125, start_steps=6, start_step_nm=0.0025)
    d = [ld.displacement_nm(k) for k in range(ld.n_steps + 1)]
    assert np.allclose(d[:7], 0.0025 * np.arange(7))
    assert np.allclose(d[7:], 0.0125 * np.arange(2, 25))          # back on the regular grid: 0.025 ... 0.3
    assert ld.n_steps == 6 + 23 and max(np.diff(d)) <= 0.0125 + 1e-12
    short = Loading("axial", 0.01, 0.005, start_steps=6, start_step_nm=0.0025)
    assert [short.displacement_nm(k) for k in range(short.n_steps + 1)] == pytest.approx([0, 0.0025, 0.005, 0.0075, 0.01])
    plain = Loading("axial", 0.3, 0.0025, start_steps=6, start_step_nm=0.0025)      # not shorter: unchanged
    assert plain.n_steps == 120 and plain.displacement_nm(7) == pytest.approx(0.0175)
    with pytest.raises(AtomisticSetupError, match="start_steps"):
        Loading("axial", 0.3, 0.0125, start_steps=-1)


@pytest.mark.parametrize("angle", [0.0, 90.0, 13.9])
def test_grip_is_whole_carbons_with_their_hydrogens(angle):
    """The grip: every carbon within grip_nm of the last one, and exactly the H atoms bonded to them."""
    s = build_system(3.0, 1.0, angle, edges="hydrogen", grip_nm=0.5)
    C, H = s.ribbon & (s.symbols == "C"), s.ribbon & (s.symbols == "H")
    sC = s.s_nm[C]
    assert np.array_equal(s.grip[C], sC >= sC.max() - 0.5 - 1e-6)
    tree = cKDTree(s.positions_nm[C])
    _, parent = tree.query(s.positions_nm[H])                        # each H's carbon (0.109 nm away)
    assert np.array_equal(s.grip[H], s.grip[C][parent]) and np.array_equal(s.tail[H], s.tail[C][parent])
    assert s.info["grip_length_nm"] == pytest.approx(np.ptp(sC[s.grip[C]]) + s.info["axial_spacing_nm"])
