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

The ribbon's normals (KC is anisotropic): KC's repulsion f(rho_ij) measures rho_ij^2 = r^2 - (r . n_i)^2
against the ribbon atom's own normal n_i (the sheet's normals are z).  W is the sum for n_i = z -- exact for a
flat ribbon parallel to the substrate, but a relaxed ribbon ripples (~0.04 A rms over the registry), a peel
bends, and where a tilted normal meets a registry without symmetry the energy changes to first order in the
tilt t = (n_x, n_y) / n_z.  So the field also carries V = dW/dt at t = 0 (``tilt_eV``, a second Fourier series,
sines, from ``fitting.dc.AtomMonolayer.tilt_gradient_meV``), and :class:`LammpsField` adds t . V with each
carbon's normal computed as KC computes it from its neighbours; the O(t^2) terms are left out.  Measured
(tests/test_substrate_field.py, benchmarks/bench_lammps_dc.py): for a flat ribbon at any registry energy and
all forces are full KC's (~1e-6 meV, 1e-7 eV/A; without V the normal forces differ by up to 0.04 eV/A at SP);
a tiny constrained slide's peak is full KC's to < 0.1 % with V and +8.9 % without; the L = 5 nm scenes are in
the benchmark.  Edge hydrogens feel no field (as in the full runs' default, ``Interactions.hydrogen_interlayer``
off).

Units: Angstrom and eV (LAMMPS metal units; the names say so).  Frame: whatever frame ``g_per_A`` and
``origin_A`` are given in; :meth:`placed` rotates and moves the field into another one (the ribbon frame of a
run, :func:`for_system`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from gnrvdw.units import ANGSTROM_PER_NM

from .builder import ribbon_rotation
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
    tilt_eV    : optional (nz, n_g, 2): the tilt derivative V = dW/dt of an atom whose own normal is tilted by
                 t = (n_x, n_y) / n_z, V(r, z) = sum_G s_G(z) sin(G . (r - o)) (a vector per G; the energy of a
                 tilted atom is W + t . V + O(t^2)); None: the normals are ignored
    normal_cutoff_A : the intralayer radius KC finds the (up to 3) neighbours that define a normal within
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
    tilt_eV: np.ndarray | None = None
    normal_cutoff_A: float = 2.0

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
        object.__setattr__(self, "normal_cutoff_A", float(self.normal_cutoff_A))
        if self.tilt_eV is not None:
            tv = np.asarray(self.tilt_eV, float)
            if tv.shape != (len(z), len(g), 2) or not np.all(np.isfinite(tv)):
                raise AtomisticSetupError("substrate field tilt_eV: (heights, vectors, 2) finite values")
            tv.setflags(write=False)
            object.__setattr__(self, "tilt_eV", tv)
        # one spline through W0 and every A_s: column 0 is W0
        cols = [w0[:, None], amp] + ([self.tilt_eV.reshape(len(z), -1)] if self.tilt_eV is not None else [])
        object.__setattr__(self, "_spline", CubicSpline(z, np.concatenate(cols, axis=1), axis=0,
                                                        bc_type="not-a-knot", extrapolate=False))

    # --- numbers in, numbers out -------------------------------------------------------------
    @classmethod
    def from_mapping(cls, m: dict) -> "SubstrateField":
        """From :meth:`to_mapping`'s dict (plain lists and numbers, as JSON holds them)."""
        if m.get("format") != FORMAT:
            raise AtomisticSetupError(f"substrate field format = {m.get('format')!r}: expected {FORMAT!r}")
        try:
            return cls(z_A=m["z_A"], w0_eV=m["w0_eV"], amp_eV=m["amp_eV"], g_per_A=m["g_per_A"],
                       g_shell=m["g_shell"], origin_A=m["origin_A"], lattice_A=m["lattice_A"], bond_A=m["bond_A"], info=dict(m.get("info", {})),
                       tilt_eV=m.get("tilt_eV"), normal_cutoff_A=m.get("normal_cutoff_A", 2.0))
        except KeyError as exc:
            raise AtomisticSetupError(f"substrate field: missing key {exc.args[0]!r}") from None

    def to_mapping(self) -> dict:
        return {"format": FORMAT, "z_A": self.z_A.tolist(), "w0_eV": self.w0_eV.tolist(),
                "amp_eV": self.amp_eV.tolist(), "g_per_A": self.g_per_A.tolist(), "g_shell": self.g_shell.tolist(),
                "origin_A": self.origin_A.tolist(), "lattice_A": self.lattice_A.tolist(), "bond_A": self.bond_A, "info": self.info,
                "normal_cutoff_A": self.normal_cutoff_A,
                **({"tilt_eV": self.tilt_eV.tolist()} if self.tilt_eV is not None else {})}

    @property
    def n_shells(self) -> int:
        return int(self.amp_eV.shape[1])

    def placed(self, rotation: np.ndarray, origin_A) -> "SubstrateField":
        """The same field in another frame: r' = rotation @ r (rotation (2, 2), about z), hexagon centre at
        origin_A (2,) of the new frame."""
        R = np.asarray(rotation, float).reshape(2, 2)
        return SubstrateField(z_A=self.z_A, w0_eV=self.w0_eV, amp_eV=self.amp_eV, g_per_A=self.g_per_A @ R.T,
                              g_shell=self.g_shell, origin_A=origin_A, lattice_A=self.lattice_A @ R.T,
                              bond_A=self.bond_A, info=self.info, normal_cutoff_A=self.normal_cutoff_A,
                              tilt_eV=None if self.tilt_eV is None else self.tilt_eV @ R.T)

    # --- the energy and its exact derivatives ---------------------------------------------------
    def _z_functions(self, z: np.ndarray):
        """((N, 1 + n_shells [+ 2 n_g]) values, same derivatives d/dz) at heights z (N,), with the range rules:
        columns W0, the A_s, then s_G (x, y) of each vector when the field has tilt_eV."""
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

    def energy_forces(self, positions_A, tilt=None):
        """(total energy eV, (N, 3) forces eV/A = -dE/dx, (N,) per-atom energies eV) of atoms at positions_A (N, 3).

        tilt: optional (N, 2) in-plane tilts t of the atoms' own normals (needs tilt_eV): adds t . V(r); the
        forces are then those at fixed t (the normals' dependence on the neighbours is the caller's, see
        :meth:`evaluate`)."""
        return self.evaluate(positions_A, tilt)[:3]

    def evaluate(self, positions_A, tilt=None):
        """:meth:`energy_forces`'s three and (N, 2) V = dW/dt at the atoms (None without tilt)."""
        x = np.asarray(positions_A, float).reshape(-1, 3)
        if len(x) == 0:
            return 0.0, np.zeros((0, 3)), np.zeros(0), (None if tilt is None else np.zeros((0, 2)))
        val, der = self._z_functions(x[:, 2])
        k = self._kmax
        e = np.exp(1j * ((x[:, :2] - self.origin_A) @ self._b.T))        # (N, 2): exp(i b_k . (r - o))
        pw = np.ones((2, len(x), 2 * k + 1), complex)                     # pw[d, :, k + p] = e_d^p
        for p in range(1, k + 1):
            pw[:, :, k + p] = pw[:, :, k + p - 1] * e.T
        pw[:, :, :k] = np.conj(pw[:, :, :k:-1])
        z = pw[0][:, k + self._mn[:, 0]] * pw[1][:, k + self._mn[:, 1]]   # (N, n_g): exp(i G . (r - o))
        c, s = z.real, z.imag
        ns = self.n_shells
        a = val[:, 1:1 + ns][:, self.g_shell]                              # (N, n_g)
        da = der[:, 1:1 + ns][:, self.g_shell]
        en = val[:, 0] + (a * c).sum(axis=1)
        f = np.empty_like(x)
        f[:, :2] = (a * s) @ self.g_per_A                                # -d/dr of A cos(G.r) = A sin(G.r) G
        f[:, 2] = -(der[:, 0] + (da * c).sum(axis=1))
        if tilt is not None:
            if self.tilt_eV is None:
                raise AtomisticSetupError("substrate field: tilts given but the field has no tilt_eV")
            t = np.asarray(tilt, float).reshape(-1, 2)
            ng = len(self.g_per_A)
            sv = val[:, 1 + ns:].reshape(len(x), ng, 2)                  # s_G(z)
            dsv = der[:, 1 + ns:].reshape(len(x), ng, 2)
            ts = sv[..., 0] * t[:, :1] + sv[..., 1] * t[:, 1:]             # t . s_G
            en = en + (ts * s).sum(axis=1)
            f[:, :2] -= (ts * c) @ self.g_per_A                          # d/dr of (t.s_G) sin(G.r)
            f[:, 2] -= ((dsv[..., 0] * t[:, :1] + dsv[..., 1] * t[:, 1:]) * s).sum(axis=1)
            return float(en.sum()), f, en, np.stack([(sv[..., 0] * s).sum(axis=1), (sv[..., 1] * s).sum(axis=1)], axis=1)
        return float(en.sum()), f, en, None

    def tilt_derivative(self, positions_A) -> np.ndarray:
        """(N, 2) V(r) = dW/dt at the atoms' positions (eV per unit tilt; needs tilt_eV)."""
        x = np.asarray(positions_A, float).reshape(-1, 3)
        return self.evaluate(x, np.zeros((len(x), 2)))[3]


def for_system(fld: SubstrateField, angle_deg: float, bond_nm: float) -> SubstrateField:
    """The field in the ribbon frame of a run built by :func:`atomistic.builder.build_system` at angle_deg.

    The builder's substrate is the lattice with sites (0, 0) and (0, a) (paper frame), whose hexagon centre
    is (0, -a); the field's lattice must have the same bond.
    """
    a = bond_nm * ANGSTROM_PER_NM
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

    With ``normals`` (and a field with tilt_eV) each field atom's normal is KC's: from its carbon neighbours within
    ``normal_cutoff_A`` (found once, in the start positions: the ribbon's bonds do not change), N = (x1 - x0) x
    (x2 - x0) for three, (x0 - xi) x (x1 - xi) for two, z for fewer (pair_kolmogorov_crespi_full's calc_normal, up
    to the length and sign, which KC's (r . n)^2 does not see), t = (N_x, N_y) / N_z, and the energy gains
    t . V(r) -- KC's dependence on the ribbon's normal to first order in its tilt; the forces include the chain
    through the neighbours' positions.
    """

    FIX_ID = "dcfield"

    def __init__(self, lmp, fld: SubstrateField, on_by_id: np.ndarray, group: str,
                 positions_by_id_A: np.ndarray | None = None):
        if int(lmp.extract_setting("world_size")) != 1:
            raise AtomisticSetupError("substrate = 'dc' runs on one MPI rank (mpirun -np 1): its energy is "
                                      "summed over the callback's local atoms")
        self.lmp = lmp
        self.field = fld
        self.on_by_id = np.asarray(on_by_id, bool)       # indexed by atom ID (entry 0 unused)
        self.ids = np.flatnonzero(self.on_by_id)
        self.calls = 0
        self.normals = fld.tilt_eV is not None and positions_by_id_A is not None
        if self.normals:
            self._neighbours(np.asarray(positions_by_id_A, float))
        lmp.command(f"fix {self.FIX_ID} {group} external pf/callback 1 1")
        lmp.command(f"fix_modify {self.FIX_ID} energy yes")
        lmp.set_fix_external_callback(self.FIX_ID, self._callback, None)

    def _neighbours(self, x_by_id: np.ndarray) -> None:
        ids = self.ids
        pairs = cKDTree(x_by_id[ids]).query_ball_point(x_by_id[ids], self.field.normal_cutoff_A)
        three, two = [], []
        for row, nb in enumerate(pairs):
            nb = [int(ids[j]) for j in nb if j != row]
            if len(nb) > 3:
                raise AtomisticSetupError(f"atom {ids[row]}: {len(nb)} carbons within the KC normal radius "
                                          f"{self.field.normal_cutoff_A:g} A (at most 3)")
            if len(nb) == 3:
                three.append((row, *nb))
            elif len(nb) == 2:
                two.append((row, int(ids[row]), *nb))
        self._three = np.array(three, int).reshape(-1, 4)       # (row in ids, neighbour IDs n0 n1 n2)
        self._two = np.array(two, int).reshape(-1, 4)           # (row in ids, own ID, neighbour IDs n0 n1)

    def _normal_terms(self, X: np.ndarray):
        """((n_on, 2) tilts, and a function of V giving the (n_ids + 1, 3) forces of t . V through the normals)."""
        t = np.zeros((len(self.ids), 2))
        parts = []
        # three neighbours: N = (x1 - x0) x (x2 - x0); two: (x0 - xi) x (x1 - xi); both A x B with A, B from o
        for arr in (self._three, self._two):
            if not len(arr):
                continue
            o, p0, p1 = arr[:, 1], arr[:, 2], arr[:, 3]
            A, B = X[p0] - X[o], X[p1] - X[o]
            N = _cross(A, B)
            t[arr[:, 0]] = N[:, :2] / N[:, 2:3]
            parts.append((arr[:, 0], o, p0, p1, A, B, N))

        def forces(V: np.ndarray) -> np.ndarray:
            F = np.zeros_like(X)
            for rows, o, p0, p1, A, B, N in parts:
                tt = t[rows]
                g = np.column_stack([V[rows, 0], V[rows, 1], -(V[rows] * tt).sum(axis=1)]) / N[:, 2:3]   # dE/dN
                ga, gb = _cross(B, g), _cross(g, A)              # dE/dA, dE/dB for N = A x B
                n = len(F)
                for k in range(3):       # bincount: an unbuffered scatter-add, much faster than np.add.at
                    F[:, k] += (np.bincount(p0, -ga[:, k], n) + np.bincount(p1, -gb[:, k], n)
                                + np.bincount(o, ga[:, k] + gb[:, k], n))
            return F

        return t, forces

    def _callback(self, caller, ntimestep, nlocal, tag, x, f):
        tag = np.asarray(tag, int).ravel()
        if not self.normals:
            on = self.on_by_id[tag]
            e, fr, _ = self.field.energy_forces(x[on])
            f[:] = 0.0
            f[on] = fr
        else:
            X = np.zeros((len(self.on_by_id), 3))
            X[tag] = x
            t, chain = self._normal_terms(X)
            e, fr, _, V = self.field.evaluate(X[self.ids], t)
            F = chain(V)
            F[self.ids] += fr
            f[:] = F[tag]
        self.calls += 1
        self.lmp.fix_external_set_energy_global(self.FIX_ID, e)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b of (n, 3) arrays: np.cross's axis handling costs more than the products for the few hundred
    rows of a ribbon, on every force call."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def without_substrate(system):
    """The :class:`~atomistic.builder.System` with its substrate atoms left out (the field replaces them).

    The builder puts the substrate last, so the ribbon's atoms keep their indices and IDs."""
    keep = ~system.substrate
    if keep[: int(keep.sum())].sum() != keep.sum():
        raise AtomisticSetupError("without_substrate: the substrate atoms must come after the ribbon's")
    cut = {name: getattr(system, name)[keep] for name in ("positions_nm", "symbols", "mol_id", "s_nm", "grip", "tail")}
    if system.midline is not None:
        cut["midline"] = system.midline[keep]
    return replace(system, **cut, info={**system.info, "substrate": "field"})
