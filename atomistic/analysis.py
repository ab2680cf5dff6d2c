"""Fields along the ribbon from atom positions, and the LAMMPS dump reader (MDAnalysis).

The same quantities the continuum engine reports (engine contract ``StepFields``):
  * s_nm (m,): reference axial position of each bin (mean over its atoms), 0 = tail;
  * u_nm (m, 3): bin-mean displacement from the relaxed flat start, ribbon frame
    (axial, lateral, normal);
  * axial_strain (m,): |d x / d s| - 1 along the bin centroids -- the engineering stretch of
    the centre line, invariant to rigid rotation, so it stays meaningful where the ribbon
    peels off; for small strains it is d u_s / d s (Sec. 5.2's soliton strain).
Bins are one lattice period long along the axis (sqrt(3) a zigzag, 3 a armchair), so each
bin holds whole unit cells and the per-atom lattice structure averages out.

Everything here is plain numpy on arrays in Angstrom (LAMMPS) in, nm out.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import MDAnalysis as mda
import numpy as np

from gnrvdw.constants import BOND_NM
from gnrvdw.units import ANGSTROM_PER_NM


def lattice_period_nm(angle_deg: float, bond_nm: float = BOND_NM) -> float:
    """Repeat length of the ribbon lattice along its axis: sqrt(3) a zigzag, 3 a armchair, else ~0.5 nm."""
    r = angle_deg % 60.0
    if math.isclose(r, 0.0, abs_tol=1e-9) or math.isclose(r, 60.0, abs_tol=1e-9):
        return math.sqrt(3.0) * bond_nm
    if math.isclose(r, 30.0, abs_tol=1e-9):
        return 3.0 * bond_nm
    return 0.5  # a chiral ribbon has a long period; half a nanometre smooths the lattice enough


@dataclass
class Fields:
    """Binned fields at one state; shapes in the module docstring."""

    s_nm: np.ndarray
    u_nm: np.ndarray
    axial_strain: np.ndarray
    centroid_nm: np.ndarray     # (m, 3) current bin centroids, ribbon frame


def binned_fields(ref_A: np.ndarray, x_A: np.ndarray, bin_nm: float, s0_A: float | None = None) -> Fields:
    """Bin atoms by reference axial position; ref_A, x_A: (n, 3) ribbon frame, Angstrom.

    s0_A: reference axial position of the tail (default: the smallest reference x).
    """
    ref_A, x_A = np.asarray(ref_A, float), np.asarray(x_A, float)
    s = (ref_A[:, 0] - (ref_A[:, 0].min() if s0_A is None else s0_A)) / ANGSTROM_PER_NM
    nb = max(2, int(math.floor(s.max() / bin_nm + 1e-9)) + 1)
    idx = np.minimum((s / bin_nm + 1e-9).astype(int), nb - 1)
    counts = np.bincount(idx, minlength=nb)
    keep = counts > 0
    def mean(v):
        return np.stack([np.bincount(idx, weights=v[:, d], minlength=nb) for d in range(v.shape[1])], 1)[keep] \
            / counts[keep, None]
    s_mean = mean(s[:, None])[:, 0]
    u = mean((x_A - ref_A) / ANGSTROM_PER_NM)
    centroid = mean(x_A / ANGSTROM_PER_NM)
    ref_c = mean(ref_A / ANGSTROM_PER_NM)
    # stretch of the centre line: |dx/dS| with S the arc length of the reference centroids
    S = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ref_c, axis=0), axis=1))])
    dxds = np.gradient(centroid, S, axis=0)
    strain = np.linalg.norm(dxds, axis=1) - 1.0
    return Fields(s_nm=s_mean, u_nm=u, axial_strain=strain, centroid_nm=centroid)


def soliton(s_nm: np.ndarray, strain: np.ndarray) -> dict:
    """Peak strain, its position, and the full width at half maximum of the peak (linear interpolation).

    Returns {"position_nm", "fwhm_nm", "peak_strain"}; fwhm is NaN when the half-maximum
    is not reached on one side inside the ribbon (the soliton touches an end).
    """
    s_nm, strain = np.asarray(s_nm, float), np.asarray(strain, float)
    i = int(np.argmax(strain))
    peak = float(strain[i])
    if not peak > 0:
        return {"position_nm": float(s_nm[i]), "fwhm_nm": float("nan"), "peak_strain": peak}
    half = peak / 2
    def crossing(rng):
        prev = i
        for j in rng:
            if strain[j] < half:
                f = (strain[prev] - half) / (strain[prev] - strain[j])
                return s_nm[prev] + f * (s_nm[j] - s_nm[prev])
            prev = j
        return None
    lo, hi = crossing(range(i - 1, -1, -1)), crossing(range(i + 1, len(s_nm)))
    fwhm = float(hi - lo) if lo is not None and hi is not None else float("nan")
    return {"position_nm": float(s_nm[i]), "fwhm_nm": fwhm, "peak_strain": peak}


def detached_angle_deg(fields: Fields, lift_nm: float = 0.2) -> float:
    """Angle between the detached part and the substrate, degrees (90 for a vertical strand).

    The detached part: bins whose normal displacement exceeds ``lift_nm``; its direction is
    the principal axis of their current centroids in the (axial, normal) plane, pointing up.
    NaN when fewer than two bins are detached.
    """
    det = fields.u_nm[:, 2] > lift_nm
    if det.sum() < 2:
        return float("nan")
    pts = fields.centroid_nm[det][:, [0, 2]]
    pts = pts - pts.mean(axis=0)
    v = np.linalg.svd(pts, full_matrices=False)[2][0]
    if v[1] < 0:
        v = -v
    return float(math.degrees(math.atan2(v[1], v[0])))


def tail_displacement_nm(ref_A: np.ndarray, x_A: np.ndarray, tail_nm: float = 0.5) -> np.ndarray:
    """(3,) mean displacement of the atoms within tail_nm of the tail end, ribbon frame."""
    s = (ref_A[:, 0] - ref_A[:, 0].min()) / ANGSTROM_PER_NM
    sel = s <= tail_nm
    return ((x_A[sel] - ref_A[sel]) / ANGSTROM_PER_NM).mean(axis=0)


@dataclass
class Trajectory:
    """A LAMMPS dump: steps (nf,), ids (n,), types (n,), positions_A (nf, n, 3), atoms sorted by ID."""

    steps: np.ndarray
    ids: np.ndarray
    types: np.ndarray
    positions_A: np.ndarray


def read_dump(path: str | Path) -> Trajectory:
    """Read a LAMMPS text dump (columns id type x y z ...) with MDAnalysis (atoms sorted by ID)."""
    origins = _box_origins_A(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no masses / no box dimension warnings for a bare dump
        u = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP")
        steps, frames = [], []
        for ts, origin in zip(u.trajectory, origins):
            steps.append(int(ts.data.get("step", ts.frame)))
            # MDAnalysis moves the box's lower corner to the origin; put the LAMMPS (ribbon-frame) coordinates back
            frames.append(u.atoms.positions.astype(float) + origin)
        ids = np.asarray(u.atoms.ids, int)
        types = np.asarray(u.atoms.types).astype(int)
    order = np.argsort(ids)
    return Trajectory(steps=np.array(steps), ids=ids[order], types=types[order],
                      positions_A=np.array(frames)[:, order, :])


def _box_origins_A(path) -> list[np.ndarray]:
    """(3,) lower box bound of every frame of a text dump (orthogonal boxes, as ours are)."""
    out = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: BOX BOUNDS"):
                out.append(np.array([float(next(fh).split()[0]) for _ in range(3)]))
    return out


def analyse(traj: Trajectory, bin_nm: float, *, carbon_type: int = 1, tail_nm: float = 0.5,
            lift_nm: float = 0.2) -> list[dict]:
    """Per frame: the fields, the soliton, the tail displacement and the detached angle.

    The first frame (load step 0, the relaxed flat start) is the reference.
    """
    sel = traj.types == carbon_type
    ref = traj.positions_A[0][sel]
    out = []
    for step, x in zip(traj.steps, traj.positions_A):
        xs = x[sel]
        f = binned_fields(ref, xs, bin_nm)
        out.append({"step": int(step), "fields": f, "soliton": soliton(f.s_nm, f.axial_strain),
                    "tail_nm": tail_displacement_nm(ref, xs, tail_nm),
                    "lateral_profile_nm": f.u_nm[:, 1], "normal_profile_nm": f.u_nm[:, 2],
                    "detached_angle_deg": detached_angle_deg(f, lift_nm)})
    return out


def truncate_dump(path: str | Path, n_steps: int) -> None:
    """Drop the frames of load steps >= n_steps from a text dump (resume after a kill)."""
    path = Path(path)
    if not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    keep, i = [], 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            if i + 3 >= len(lines):
                break
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            j = i + 9 + n
            if step >= n_steps or j > len(lines):
                break
            keep.extend(lines[i:j])
            i = j
        else:
            break
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(keep))
    tmp.replace(path)
