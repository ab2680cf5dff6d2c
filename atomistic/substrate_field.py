"""The rigid substrate as an analytic per-atom field (the "atomistic-dc" fidelity).

Instead of thousands of explicit substrate atoms and their Kolmogorov-Crespi neighbour lists, every ribbon
carbon feels the discrete-continuum atom-monolayer energy of a flat, rigid, infinite graphene sheet at z = 0
(the paper's W_DC, Eqs A3-A4, here summed as pair kolmogorov/crespi/full sums it: same KC file, cutoff and
taper as the full run), written as its Fourier series over the sheet's reciprocal lattice:

    W(r, z) = W0(z) + sum_s A_s(z) sum_{G in H_s} cos(G . (r - o))

o is a hexagon centre of the sheet (W is even and six-fold symmetric about it, so the series has cosines only),
H_s one half of the orbit s of reciprocal vectors under that symmetry (one of each +-G), and W0, A_s are sampled
on a z grid and interpolated by cubic splines.  The field itself does not know about KC: it receives numbers
(this package imports no sibling; :mod:`fitting.dc` computes them, see ``fitting.dc.substrate_field_mapping``).

What it leaves out (KC is anisotropic): KC's repulsion depends on the transverse distances rho_ij, rho_ji
measured against both layers' normals.  The field takes the ribbon's normal along z -- exact for a flat ribbon
parallel to the substrate (the configuration the field is computed for), an approximation where the ribbon
bends or tilts (a peel's lifted strand, the rim of the contact, and the ~0.04 A rms ripple a relaxed ribbon
takes over the registry).  For a flat ribbon at any registry the energy and in-plane forces are full KC's (to
~1e-6 meV per atom, tests/test_substrate_field.py); the normal forces differ there by KC's normal terms (up to
0.04 eV/A per atom at SP; they sum to zero).  On the L = 5 nm scenes (benchmarks/bench_lammps_dc.py) the peak
force differs by +5.9 % (constrained zigzag slide: the corrugation, which the normals modulate, sets it),
+2.2 % (unconstrained) and -0.1 % (90-degree peel: the adhesion sets it).  The first-order correction would be a
second field, dW/dn (the tilt derivative of the sum), contracted with each carbon's normal from its three
neighbours -- not done.  Edge hydrogens feel no field (as in the full runs' default,
``Interactions.hydrogen_interlayer`` off).

Units: Angstrom and eV (LAMMPS metal units; the names say so).  Frame: whatever frame ``g_per_A`` and
``origin_A`` are given in; :meth:`placed` rotates and moves the field into another one (the ribbon frame of a
run, :func:`for_system`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import AtomisticSetupError

FORMAT = "gnrvdw substrate field 1"


@dataclass(frozen=True, eq=False)
class SubstrateField:
    """W(x, y, z) of a flat rigid substrate at z = 0 (module docstring); eV and Angstrom.

    z_A        : (nz,) increasing sample heights; W = 0 at and above z_A[-1] (the KC cutoff), and below z_A[0]
                 each z-function continues along its tangent (a ribbon atom never gets there)
    w0_eV      : (nz,) the in-plane average W0(z)
    amp_eV     : (nz, n_shells) A_s(z), the amplitude of each cos(G . (r - o)) of orbit s
    g_per_A    : (n_g, 2) the reciprocal vectors, one of each +-G
    g_shell    : (n_g,) the orbit s of each vector (index into amp_eV's columns)
    origin_A   : (2,) the hexagon centre o
    lattice_A  : (2, 2) rows a1, a2: the sheet's lattice vectors (every G is m b1 + n b2, b_k . a_l = 2 pi d_kl)
    bond_A     : the sheet's C-C bond
    info       : where the numbers came from (KC file, cutoff, taper, ...), kept through to_mapping
    """

    z_A: np.ndarray
    w0_eV: np.ndarray
    amp_eV: np.ndarray
    g_per_A: np.ndarray
    g_shell: np.ndarray
    origin_A: np.ndarray
    lattice_A: np.ndarray
    bond_A: float
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        z = np.asarray(self.z_A, float)
        w0 = np.asarray(self.w0_eV, float)
        amp = np.asarray(self.amp_eV, float).reshape(len(z), -1)
        g = np.asarray(self.g_per_A, float).reshape(-1, 2)
        gs = np.asarray(self.g_shell, int).ravel()
        o = np.asarray(self.origin_A, float).ravel()
        lat = np.asarray(self.lattice_A, float).reshape(2, 2)
        if len(z) < 4 or not np.all(np.diff(z) > 0) or not np.all(np.isfinite(z)):
            raise AtomisticSetupError("substrate field z_A: needs >= 4 increasing finite heights")
        if w0.shape != z.shape or not np.all(np.isfinite(w0)) or not np.all(np.isfinite(amp)):
            raise AtomisticSetupError("substrate field w0_eV/amp_eV: one finite value per height (and shell)")
        if len(gs) != len(g) or (len(gs) and (gs.min() < 0 or gs.max() >= amp.shape[1])) or o.shape != (2,):
            raise AtomisticSetupError("substrate field g_shell: one shell index per vector, within amp_eV's columns")
        # integer coordinates of each G: exp(i G.r) = e1^m e2^n with e_k = exp(i b_k.r), which costs two complex
        # exponentials per atom instead of one cosine and one sine per atom and vector
        mn_f = g @ lat.T / (2.0 * math.pi)
        mn = np.round(mn_f).astype(int)
        if len(g) and np.abs(mn_f - mn).max() > 1e-6:
            raise AtomisticSetupError("substrate field g_per_A: not reciprocal vectors of lattice_A")
        object.__setattr__(self, "_mn", mn.reshape(-1, 2))
        object.__setattr__(self, "_kmax", int(np.abs(mn).max()) if len(g) else 0)
        object.__setattr__(self, "_b", 2.0 * math.pi * np.linalg.inv(lat).T)
        for name, v in (("z_A", z), ("w0_eV", w0), ("amp_eV", amp), ("g_per_A", g), ("g_shell", gs),
                        ("origin_A", o), ("lattice_A", lat)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        object.__setattr__(self, "bond_A", float(self.bond_A))
        from scipy.interpolate import CubicSpline  # noqa: PLC0415

        # one spline through W0 and every A_s: column 0 is W0
        object.__setattr__(self, "_spline", CubicSpline(z, np.column_stack([w0, amp]), axis=0,
                                                        bc_type="not-a-knot", extrapolate=False))

    # --- numbers in, numbers out -------------------------------------------------------------
    @classmethod
    def from_mapping(cls, m: dict) -> "SubstrateField":
        """From :meth:`to_mapping`'s dict (plain lists and numbers, as JSON holds them)."""
        if m.get("format") != FORMAT:
            raise AtomisticSetupError(f"substrate field format = {m.get('format')!r}: expected {FORMAT!r}")
        try:
            return cls(z_A=m["z_A"], w0_eV=m["w0_eV"], amp_eV=m["amp_eV"], g_per_A=m["g_per_A"],
                       g_shell=m["g_shell"], origin_A=m["origin_A"], lattice_A=m["lattice_A"], bond_A=m["bond_A"], info=dict(m.get("info", {})))
        except KeyError as exc:
            raise AtomisticSetupError(f"substrate field: missing key {exc.args[0]!r}") from None

    def to_mapping(self) -> dict:
        return {"format": FORMAT, "z_A": self.z_A.tolist(), "w0_eV": self.w0_eV.tolist(),
                "amp_eV": self.amp_eV.tolist(), "g_per_A": self.g_per_A.tolist(), "g_shell": self.g_shell.tolist(),
                "origin_A": self.origin_A.tolist(), "lattice_A": self.lattice_A.tolist(), "bond_A": self.bond_A, "info": self.info}

    @property
    def n_shells(self) -> int:
        return int(self.amp_eV.shape[1])

    @property
    def cutoff_A(self) -> float:
        return float(self.z_A[-1])

    def placed(self, rotation: np.ndarray, origin_A) -> "SubstrateField":
        """The same field in another frame: r' = rotation @ r (rotation (2, 2), about z), hexagon centre at
        origin_A (2,) of the new frame."""
        R = np.asarray(rotation, float).reshape(2, 2)
        return SubstrateField(z_A=self.z_A, w0_eV=self.w0_eV, amp_eV=self.amp_eV, g_per_A=self.g_per_A @ R.T,
                              g_shell=self.g_shell, origin_A=origin_A, lattice_A=self.lattice_A @ R.T,
                              bond_A=self.bond_A, info=self.info)

    # --- the energy and its exact derivatives ---------------------------------------------------
    def _z_functions(self, z: np.ndarray):
        """((N, 1 + n_shells) values, same derivatives d/dz) at heights z (N,), with the range rules."""
        z0, z1 = self.z_A[0], self.z_A[-1]
        zc = np.clip(z, z0, z1)
        val = self._spline(zc)
        der = self._spline(zc, 1)
        below = z < z0
        if below.any():       # the tangent at z_A[0]
            val[below] += der[below] * (z[below] - z0)[:, None]
        above = z >= z1
        val[above] = 0.0
        der[above] = 0.0
        return val, der

    def energy_forces(self, positions_A) -> tuple[float, np.ndarray, np.ndarray]:
        """(total energy eV, (N, 3) forces eV/A = -dE/dx, (N,) per-atom energies eV) of atoms at positions_A (N, 3)."""
        x = np.asarray(positions_A, float).reshape(-1, 3)
        if len(x) == 0:
            return 0.0, np.zeros((0, 3)), np.zeros(0)
        val, der = self._z_functions(x[:, 2])
        k = self._kmax
        e = np.exp(1j * ((x[:, :2] - self.origin_A) @ self._b.T))        # (N, 2): exp(i b_k . (r - o))
        pw = np.ones((2, len(x), 2 * k + 1), complex)                     # pw[d, :, k + p] = e_d^p
        for p in range(1, k + 1):
            pw[:, :, k + p] = pw[:, :, k + p - 1] * e.T
        pw[:, :, :k] = np.conj(pw[:, :, :k:-1])
        z = pw[0][:, k + self._mn[:, 0]] * pw[1][:, k + self._mn[:, 1]]   # (N, n_g): exp(i G . (r - o))
        c, s = z.real, z.imag
        a = val[:, 1:][:, self.g_shell]                                  # (N, n_g)
        da = der[:, 1:][:, self.g_shell]
        en = val[:, 0] + (a * c).sum(axis=1)
        f = np.empty_like(x)
        f[:, :2] = (a * s) @ self.g_per_A                                # -d/dr of A cos(G.r) = A sin(G.r) G
        f[:, 2] = -(der[:, 0] + (da * c).sum(axis=1))
        return float(en.sum()), f, en

    def energy_eV(self, positions_A) -> float:
        return self.energy_forces(positions_A)[0]


def for_system(fld: SubstrateField, angle_deg: float, bond_nm: float) -> SubstrateField:
    """The field in the ribbon frame of a run built by :func:`atomistic.build.build_system` at angle_deg.

    The builder's substrate is the lattice with sites (0, 0) and (0, a) (paper frame), whose hexagon centre
    is (0, -a); the field's lattice must have the same bond.
    """
    from .build import NM, ribbon_rotation  # noqa: PLC0415

    a = bond_nm * NM
    if not math.isclose(fld.bond_A, a, rel_tol=1e-9):
        raise AtomisticSetupError(f"substrate field bond_A = {fld.bond_A:g}: the system's bond is {a:g} A")
    R = ribbon_rotation(angle_deg)[:2, :2]
    return fld.placed(R, R @ np.array([0.0, -a]))


class LammpsField:
    """The field on a LAMMPS instance: ``fix external pf/callback`` on a group, its energy in ``pe``.

    fix external calls :meth:`_callback` at every force evaluation (``run 0``, each minimiser iteration;
    min_post_force) with the local atoms' IDs and positions and adds the forces it writes to the group's atoms;
    ``fix_modify energy yes`` puts the energy into the potential energy the minimiser minimises.  Defined before
    the run's own fixes (the grip's setforce reads the total force after it), it acts like a pair style.
    LAMMPS takes the energy as the total over all MPI ranks and the callback only sees its rank's atoms, so the
    field runs on one rank (the rigid substrate's cost is gone; REBO on the ribbon alone is cheap).
    """

    FIX_ID = "dcfield"

    def __init__(self, lmp, fld: SubstrateField, on_by_id: np.ndarray, group: str):
        if int(lmp.extract_setting("world_size")) != 1:
            raise AtomisticSetupError("substrate = 'dc' runs on one MPI rank (mpirun -np 1): its energy is "
                                      "summed over the callback's local atoms")
        self.lmp = lmp
        self.field = fld
        self.on_by_id = np.asarray(on_by_id, bool)       # indexed by atom ID (entry 0 unused)
        self.calls = 0
        lmp.command(f"fix {self.FIX_ID} {group} external pf/callback 1 1")
        lmp.command(f"fix_modify {self.FIX_ID} energy yes")
        lmp.set_fix_external_callback(self.FIX_ID, self._callback, None)

    def _callback(self, caller, ntimestep, nlocal, tag, x, f):
        on = self.on_by_id[np.asarray(tag, int).ravel()]
        e, fr, _ = self.field.energy_forces(x[on])
        f[:] = 0.0
        f[on] = fr
        self.calls += 1
        self.lmp.fix_external_set_energy_global(self.FIX_ID, e)


def without_substrate(system):
    """The :class:`~atomistic.build.System` with its substrate atoms left out (the field replaces them).

    The builder puts the substrate last, so the ribbon's atoms keep their indices and IDs."""
    from dataclasses import replace  # noqa: PLC0415

    keep = ~system.substrate
    if keep[: int(keep.sum())].sum() != keep.sum():
        raise AtomisticSetupError("without_substrate: the substrate atoms must come after the ribbon's")
    cut = {name: getattr(system, name)[keep] for name in ("positions_nm", "symbols", "mol_id", "s_nm", "grip", "tail")}
    if system.midline is not None:
        cut["midline"] = system.midline[keep]
    return replace(system, **cut, info={**system.info, "substrate": "field"})
