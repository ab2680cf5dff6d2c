"""ASE structures in and out: the built scene as an ase.Atoms, `gnrvdw build`'s extxyz and the run's dump read back
by ASE and MDAnalysis, and a user's own ribbon (ASE's 7-AGNR) through a tiny LAMMPS slide."""

from __future__ import annotations

import subprocess

import MDAnalysis as mda
import numpy as np
import pytest
from ase import Atoms
from ase.build import graphene_nanoribbon
from ase.io import read, write
from scipy.spatial import cKDTree

import gnrvdw
import gnrvdw.atomistic
from gnrvdw.atomistic.analysis import read_dump
from gnrvdw.atomistic.builder import build_system
from gnrvdw.atomistic.structure import system_from_atoms, to_atoms
from gnrvdw.constants import BOND_NM
from gnrvdw.validation.engines import lammps_engine

from cli_helpers import gnrvdw_cmd, one_line, repo_env, write_scene

A_NM = BOND_NM
SYSTEM_ARRAYS = ("positions_nm", "symbols", "mol_id", "s_nm", "grip", "tail", "midline")


def _agnr7() -> Atoms:
    """ASE's hydrogen-passivated 7-AGNR, 4 cells long, turned from the x-z plane (axis z) into x-y (axis x)."""
    g = graphene_nanoribbon(3.5, 4, type="armchair", saturated=True, C_C=1.42, vacuum=5.0)
    g.rotate(90, "x")           # the ribbon plane x-z -> x-y, its axis z -> y
    g.rotate(-90, "z")          # its axis y -> x
    return g


def _in_ab(g: Atoms) -> Atoms:
    """g moved in its own plane so that it sits AB: by minus the registry offset the builder reports, turned back
    from the substrate's frame into g's."""
    info = gnrvdw.atomistic.build({"structure": g}).info
    th = np.radians(-info["structure_rotation_deg"])
    t = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]) @ np.array(info["registry_offset_nm"])
    moved = g.copy()
    moved.translate([-10.0 * t[0], -10.0 * t[1], 0.0])
    return moved


def _zigzag_scene(**extra):
    return gnrvdw.Scene.from_keywords(length_nm=2.0, width_nm=0.8, orientation="zigzag", mode="slide",
                                      end_displacement_nm=0.1, step_nm=0.02, **extra)


def test_built_atoms_carry_the_arrays_and_info():
    scene = _zigzag_scene()
    atoms = gnrvdw.build(scene)
    assert np.array_equal(lammps_engine.system_for(scene).positions_nm, system_from_atoms(atoms).positions_nm)
    arr, info = atoms.arrays, atoms.info
    ribbon = arr["layer"] == 1
    assert np.array_equal(arr["ribbon"], ribbon) and arr["ribbon"].dtype == bool
    assert set(np.unique(arr["layer"])) == {0, 1}
    for name in ("grip", "tail", "midline"):
        assert arr[name].dtype == bool and arr[name].any() and not (arr[name] & ~ribbon).any()
    assert np.isnan(arr["s_nm"][~ribbon]).all() and np.isfinite(arr["s_nm"][ribbon]).all()
    # the grip is the +axial end (zigzag: +x), the tail the other; s_nm is the axial coordinate from the tail
    x_nm = atoms.positions[:, 0] / 10.0
    carbon = ribbon & (atoms.symbols == "C")
    assert np.allclose(arr["s_nm"][carbon], x_nm[carbon] - x_nm[carbon].min())
    assert x_nm[arr["grip"]].min() > x_nm[arr["tail"]].max()
    assert info["n_carbon"] == int(carbon.sum())
    assert (info["angle_deg"], info["length_nm"], info["width_nm"], info["edges"]) == (0.0, 2.0, 0.8, "hydrogen")
    # AB, measured independently: half the ribbon's carbons over substrate atoms, half over hexagon centres (a away)
    assert info["stacking"] == "AB"
    d = cKDTree(atoms.positions[~ribbon, :2] / 10.0).query(atoms.positions[carbon, :2] / 10.0)[0]
    assert np.isclose(np.mean(d < 0.1 * A_NM), 0.5, atol=0.05) and np.all((d < 1e-9) | np.isclose(d, A_NM))
    # the ribbon lies at the KC spacing above the substrate plane z = 0
    assert np.allclose(atoms.positions[~ribbon, 2], 0.0)
    assert np.allclose(atoms.positions[ribbon, 2] / 10.0, info["spacing_nm"]) and 0.33 < info["spacing_nm"] < 0.35


def test_system_atoms_system_round_trip_is_exact():
    s = build_system(2.2, 0.8, 90.0, edges="hydrogen", travel_nm=(0.2, 0.3, 0.5))
    back = system_from_atoms(to_atoms(s))
    for name in SYSTEM_ARRAYS:
        x, y = getattr(s, name), getattr(back, name)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
    for name in ("angle_deg", "spacing_nm", "bond_nm", "length_nm", "width_nm", "edges", "registry", "travel_nm",
                 "periodic_nm", "info"):
        assert getattr(s, name) == getattr(back, name), name


@pytest.mark.slow
def test_gnrvdw_build_reads_back_with_ase_and_mdanalysis(tmp_path):
    scene_path = write_scene(tmp_path, "zz", 'name = "zz"\n[ribbon]\nlength_nm = 2.0\nwidth_nm = 0.8\n'
                             'orientation = "zigzag"\n[loading]\nmode = "slide"\nend_displacement_nm = 0.1\n')
    out = tmp_path / "built"
    proc = subprocess.run([*gnrvdw_cmd(), "build", str(scene_path), "--out", str(out)], capture_output=True,
                          text=True, env=repo_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    atoms = gnrvdw.build(scene_path)
    back = read(out / "structure.extxyz")
    assert back.get_chemical_symbols() == atoms.get_chemical_symbols()
    assert np.allclose(back.positions, atoms.positions, atol=1e-7)
    for name in ("layer", "ribbon", "grip", "tail", "midline"):
        assert np.array_equal(back.arrays[name], atoms.arrays[name]), name
    assert np.allclose(back.arrays["s_nm"], atoms.arrays["s_nm"], equal_nan=True)
    assert (back.info["stacking"], back.info["n_carbon"]) == (atoms.info["stacking"], atoms.info["n_carbon"])
    assert system_from_atoms(back).summary()["n_grip"] == int(atoms.arrays["grip"].sum())
    u = mda.Universe(str(out / "structure.extxyz"), format="XYZ")
    assert u.atoms.n_atoms == len(atoms)
    assert np.allclose(u.atoms.positions, atoms.positions, atol=1e-4)          # MDAnalysis keeps float32
    assert list(u.atoms.names) == atoms.get_chemical_symbols()


def test_a_supplied_builder_ribbon_keeps_its_atoms_and_registry():
    """The builder's own AB armchair ribbon, given as a structure: the same atoms on the same substrate lattice,
    the registry read back as AB, the lengths its carbons represent."""
    s = build_system(2.2, 0.8, 90.0, edges="hydrogen")
    rib = Atoms(symbols=list(s.symbols[s.ribbon]), positions=s.positions_nm[s.ribbon] * 10.0)
    scene = gnrvdw.Scene.from_keywords(structure=rib, mode="slide", end_displacement_nm=0.1)
    assert scene.ribbon.orientation == "armchair"
    assert np.isclose(scene.ribbon.length_nm, s.info["built_length_nm"])
    assert np.isclose(scene.ribbon.width_nm, s.info["effective_width_nm"])
    atoms = gnrvdw.build(scene)
    assert atoms.info["stacking"] == "AB" and atoms.info["n_carbon"] == int((s.ribbon & (s.symbols == "C")).sum())
    r = atoms.arrays["ribbon"]
    assert np.allclose(atoms.positions[r, :2], s.positions_nm[s.ribbon, :2] * 10.0, atol=1e-9)
    sub = cKDTree(atoms.positions[~r, :2])
    assert np.allclose(sub.query(s.positions_nm[s.substrate, :2] * 10.0)[0], 0.0, atol=1e-9)   # one lattice
    assert atoms.arrays["grip"].any() and atoms.positions[atoms.arrays["grip"], 1].min() > 0   # +y: pulled end


@pytest.mark.parametrize("angle_deg", [0.0, 90.0, 17.0])
def test_the_registry_is_read_from_where_the_ribbon_sits(angle_deg):
    """The builder's ribbons in each stacking, and AB moved by a known vector, given as structures."""
    for stacking in ("AB", "BA", "AA"):
        s = build_system(2.0, 0.8, angle_deg, edges="bare", registry=stacking)
        rib = Atoms(symbols=list(s.symbols[s.ribbon]), positions=s.positions_nm[s.ribbon] * 10.0)
        assert gnrvdw.atomistic.build({"structure": rib, "angle_deg": angle_deg}).info["stacking"] == stacking
    s = build_system(2.0, 0.8, angle_deg, edges="bare", registry="AB")
    rib = Atoms(symbols=list(s.symbols[s.ribbon]), positions=s.positions_nm[s.ribbon] * 10.0 + [0.3, 0.5, 0.0])
    info = gnrvdw.atomistic.build({"structure": rib, "angle_deg": angle_deg}).info
    assert info["stacking"] == "other" and np.allclose(info["registry_offset_nm"], [0.03, 0.05])
    assert info["registry_spread_nm"] < 1e-9 and info["structure_rotation_deg"] == 0.0


@pytest.fixture(scope="module")
def agnr_run(tmp_path_factory):
    """ASE's 7-AGNR from an extxyz file beside the scene, slid 0.02 nm by LAMMPS (CG; a few seconds)."""
    folder = tmp_path_factory.mktemp("agnr")
    g = _agnr7()
    assert gnrvdw.atomistic.build({"structure": g}).info["stacking"] == "other"     # as ASE places it
    g = _in_ab(g)
    assert gnrvdw.atomistic.build({"structure": g}).info["stacking"] == "AB"
    write(folder / "agnr7.extxyz", g, format="extxyz")
    scene_path = write_scene(folder, "agnr7", 'name = "agnr7"\n[ribbon]\nstructure = "agnr7.extxyz"\n'
                             '[loading]\nmode = "slide"\nend_displacement_nm = 0.02\nstep_nm = 0.005\n'
                             '[atomistic]\nmin_style = "cg"\n')
    result = gnrvdw.run(scene_path, engine="lammps", out=folder / "run")
    return g, result, folder / "run"


@pytest.mark.lammps
def test_ase_agnr_slides_with_a_positive_initial_stiffness(agnr_run):
    g, result, _ = agnr_run
    n_c = g.get_chemical_symbols().count("C")
    assert n_c == 56
    assert result.model["ribbon"]["n_carbon"] == n_c and result.model["atoms"]["n_ribbon_C"] == n_c
    assert result.model["atoms"]["n_ribbon_H"] == g.get_chemical_symbols().count("H")
    d, f = result.end_displacement_nm, result.force_nN["axial"]
    # the grip force grows from ~0 linearly over the first steps: a positive, steady slope (a convex start
    # steepens a little)
    assert abs(f[0]) < 0.02 * f[3]
    slopes = f[1:4] / d[1:4]
    assert np.all(slopes > 0) and slopes.max() < 1.3 * slopes.min()
    assert result.initial_stiffness_N_per_m > 0
    assert result.scene["ribbon"]["structure"].endswith("agnr7.extxyz")


@pytest.mark.lammps
def test_dump_frames_read_back_with_ase_and_mdanalysis(agnr_run):
    g, result, run = agnr_run
    dump = run / "dump.lammpstrj"
    frames = read(dump, index=":", format="lammps-dump-text")
    traj = read_dump(dump)                       # MDAnalysis's LAMMPSDUMP reader, its box origin put back
    assert len(frames) == len(traj.steps) == len(result.end_displacement_nm)
    assert {len(f) for f in frames} == {traj.positions_A.shape[1]} == {len(g)}      # the ribbon's atoms, every frame
    for frame, x in zip(frames, traj.positions_A):
        assert np.array_equal(frame.numbers, traj.types)                 # ASE reads the LAMMPS type as Z
        assert np.allclose(frame.positions, x, atol=1e-4)     # %.12g in the dump; MDAnalysis keeps float32
    raw = mda.Universe(str(dump), format="LAMMPSDUMP")
    assert len(raw.trajectory) == len(frames) and raw.atoms.n_atoms == len(g)
    moved = frames[-1].positions - frames[0].positions
    grip = np.argsort(frames[0].positions[:, 0])[-4:]                      # ribbon frame: x is the axis
    assert np.allclose(moved[grip, 0].mean() / 10.0, result.end_displacement_nm[-1], atol=1e-3)


def _refused(**keys) -> str:
    with pytest.raises(gnrvdw.SceneError) as err:
        gnrvdw.Scene.from_keywords(mode="slide", end_displacement_nm=0.1, **keys)
    msg = str(err.value)
    assert "\n" not in msg and "[ribbon]" in msg
    return msg


def test_refusals_of_a_supplied_structure(tmp_path):
    bent = _agnr7()
    bent.positions[0, 2] += 0.5                                             # 0.05 nm out of the plane
    assert "not flat" in _refused(structure=bent)
    other = _agnr7()
    other.symbols[-1] = "N"
    assert "N: allowed elements C, H" in _refused(structure=other)
    assert "no carbon" in _refused(structure=Atoms("H2", positions=[[0, 0, 0], [0.74, 0, 0]]))
    assert "no such file" in _refused(structure=str(tmp_path / "missing.extxyz"))
    msg = _refused(structure=_agnr7(), length_nm=3.0)
    assert msg.startswith("[ribbon] length_nm = 3.0") and "within a bond length" in msg
    assert "deg from the axis" in _refused(structure=_agnr7(), orientation="zigzag")
    ok = gnrvdw.Scene.from_keywords(structure=_agnr7(), length_nm=1.7, width_nm=0.8, orientation="armchair",
                                    mode="slide", end_displacement_nm=0.1)
    assert ok.ribbon.length_nm == 1.7                                       # agreeing lengths are kept
    with pytest.raises(gnrvdw.SceneError, match=r"^\[ribbon\] structure: the continuum engine"):
        gnrvdw.run(ok)


@pytest.mark.slow
def test_cli_refuses_a_missing_structure_file_with_exit_2(tmp_path):
    scene_path = write_scene(tmp_path, "gone", '[ribbon]\nstructure = "gone.extxyz"\n[loading]\nmode = "slide"\n')
    proc = subprocess.run([*gnrvdw_cmd(), "build", str(scene_path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, env=repo_env(), timeout=300)
    assert proc.returncode == 2
    assert "[ribbon] structure = 'gone.extxyz': no such file" in one_line(proc.stderr)
