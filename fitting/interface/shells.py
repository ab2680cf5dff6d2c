"""The n-shell fit of the DC landscape (continuum.potential with harmonics = n) and the choice of n.

meV per atom and Angstrom inside; :func:`params_from_shells` converts to the continuum's nm at its edge.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from gnrvdw.continuum import InterfaceParams
from gnrvdw.units import NM_PER_ANGSTROM

from ..dc import AtomMonolayer, bilayer_shells_meV
from ..errors import FitError
from .checks import model_checks

#: The slides and the attached part of a peel sample the interface within about +-0.3 A of the AB minimum (the
#: 3-5 A window of the Appendix route missed the normal curvature there by 17 %); the z-forms are fitted there.
SHELL_HALF_WINDOW_A = 0.3
MAX_AUTO_HARMONICS = 13
CHECK_TOLERANCE = 0.02


def fit_shells(W: AtomMonolayer, n_shells: int, half_window_A: float = SHELL_HALF_WINDOW_A, n_z: int = 13) -> dict:
    """z-forms of U0 and of the first n shells from the DC lattice sum over z0 +- half_window.

    U0: z0 and eps0 are the DC AB minimum and its depth, curvature0 matches the DC curvature there
    (so adhesion, z0 and the normal stiffness are exact), anharmonicity0 by least squares over the window.
    Each shell: (c4, c10, c16) of c4 s^4 + c10 s^10 + c16 s^16 (s = z0/z) by least squares over the
    window, with the value at z0 held exact (the in-plane checks are taken at z0).
    Returns a dict (meV per atom, Angstrom) with the residuals.
    """
    if not (isinstance(n_shells, int) and 1 <= n_shells <= MAX_AUTO_HARMONICS):
        raise FitError(f"harmonics = {n_shells!r}: must be an integer from 1 to {MAX_AUTO_HARMONICS} or 'auto'")
    z0 = float(minimize_scalar(lambda q: float(W.stacking_meV_per_atom("AB", q)), bounds=(3.0, 4.0),
                               method="bounded", options={"xatol": 1e-8}).x)
    z = z0 + np.linspace(-half_window_A, half_window_A, n_z)
    mid = n_z // 2
    z[mid] = z0
    e_ab, U, levels = bilayer_shells_meV(W, z, n_shells)
    h = 0.002
    eh = [float(W.stacking_meV_per_atom("AB", z0 + d)) for d in (-h, h)]
    kzz = (eh[0] + eh[1] - 2.0 * e_ab[mid]) / h**2           # meV/A^2
    return shells_from_samples(z, e_ab, U, levels, kzz, W.bond_A)


def shells_from_samples(z, e_ab, U, levels, kzz_meV_per_A2: float, bond_A: float) -> dict:
    """The z-forms of :func:`fit_shells` from sampled landscapes: spacings z (Angstrom, odd count, the AB minimum
    z0 in the middle), E_AB(z) and the shell amplitudes U (nz, n) (meV per atom), |G|^2 / G1^2 of the shells, and
    the AB curvature at z0 (meV/A^2).  Any landscape so sampled (the DC sum, a LAMMPS grid) fits the same way."""
    z = np.asarray(z, float)
    n_z, n_shells = z.size, U.shape[1]
    mid = n_z // 2
    z0 = float(z[mid])
    eps0 = -e_ab[mid]
    curvature0 = (kzz_meV_per_A2 * z0**2 - 40.0 * eps0) / 72.0           # k = (40 eps0 + 72 c) / z0^2
    s = z0 / z
    u0_model = eps0 * (-5.0 / 3.0 * s**4 + 2.0 / 3.0 * s**10) + curvature0 * s**4 * (1 - s**6) ** 2
    g3 = s**4 * (1 - s**6) ** 3  # zero value, slope and curvature at z0: least squares over the window
    anharmonicity0 = float(np.dot(g3, e_ab - u0_model) / np.dot(g3, g3))
    u0_model = u0_model + anharmonicity0 * g3
    coef = np.empty((n_shells, 3))
    resid = []
    for k in range(n_shells):
        y = U[:, k]
        B = np.stack([s**4 - s**16, s**10 - s**16], axis=1)
        c, *_ = np.linalg.lstsq(B, y - y[mid] * s**16, rcond=None)
        coef[k] = [c[0], c[1], y[mid] - c[0] - c[1]]
        fit = coef[k, 0] * s**4 + coef[k, 1] * s**10 + coef[k, 2] * s**16
        resid.append({"shell": k + 1, "G_over_G1": float(math.sqrt(levels[k])), "U_z0_meV": float(y[mid]),
                      "max_abs_meV": float(np.abs(fit - y).max()),
                      "max_rel": float(np.abs(fit - y).max() / max(np.abs(y).max(), 1e-30))})
    return {"z0_A": z0, "epsilon0_meV": eps0, "curvature0_meV": curvature0, "anharmonicity0_meV": anharmonicity0,
            "coefficients_meV": coef,
            "window_A": [float(z[0]), float(z[-1])], "n_z": n_z, "U0_max_abs_meV": float(np.abs(u0_model - e_ab).max()),
            "shell_residuals": resid, "shells_G2_over_G1sq": np.asarray(levels).tolist(), "bond_A": bond_A}


def params_from_shells(sh: dict, n: int) -> InterfaceParams:
    """The InterfaceParams of the first n shells of a :func:`fit_shells` result."""
    c = sh["coefficients_meV"][:n]
    eps1 = -float(c[0, 0])
    if not eps1 > 0 or not c[0, 1] / eps1 > 1:
        raise FitError(f"first shell s^4, s^10 coefficients {c[0, :2].tolist()} meV: need eps1 > 0 and beta > 1")
    return InterfaceParams(epsilon0_meV=sh["epsilon0_meV"], epsilon1_meV=eps1, beta=float(c[0, 1]) / eps1,
                           z0_nm=NM_PER_ANGSTROM * sh["z0_A"], bond_nm=NM_PER_ANGSTROM * sh["bond_A"],
                           curvature0_meV=sh["curvature0_meV"],
                           anharmonicity0_meV=sh["anharmonicity0_meV"],
                           epsilon1_s16_meV=float(c[0, 2]), harmonics=n,
                           shell_s4_meV=[float(v) for v in c[1:, 0]], shell_s10_meV=[float(v) for v in c[1:, 1]],
                           shell_s16_meV=[float(v) for v in c[1:, 2]])


def choose_harmonics(sh: dict, reference: dict, harmonics, tolerance: float = CHECK_TOLERANCE):
    """(n, params, model checks, per-n worst error) for harmonics = n or 'auto' (fewest within tolerance)."""
    n_max = len(sh["coefficients_meV"])
    trials = range(1, n_max + 1) if harmonics == "auto" else [int(harmonics)]
    worst = {}
    for n in trials:
        ip = params_from_shells(sh, n)
        mc = model_checks(ip)
        worst[n] = max(abs(mc[k] / reference[k] - 1.0) for k in reference)
        if harmonics != "auto" or worst[n] <= tolerance:
            return n, ip, mc, worst
    return n, ip, mc, worst

