"""Fig. 13's b -> infinity limit: the first peak of an infinitely wide sheet (``continuum.plate.wide_sheet_peak``).

    python docs/plate/wide_limit.py            # armchair and zigzag, the paper's parameters, h = 0.25 nm (~10 s)
    python docs/plate/wide_limit.py --checks   # also the limits against the closed forms (Eqs 22, 32, 41)

Measured: armchair 5.352 N/m at 0.0760 nm, zigzag 2.999 N/m at 0.0656 nm; with the lateral motion locked 6.888
N/m (u_z free). Checks (u_z locked, C11 = Et): armchair locked 8.3646 (Eq 32: 8.3647), zigzag locked 5.5765
(Eq 22: 5.5765), armchair free (G x 1e-10) 2.8275 at h = 0.25, converging linearly in h to 2.7883 (Eq 41:
2.7882; a cusp that the mesh delays by O(h)).
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402

from gnrvdw.continuum import closed_form as cf  # noqa: E402
from gnrvdw.continuum.parameters import MaterialParams  # noqa: E402
from gnrvdw.continuum.plate import wide_sheet_peak  # noqa: E402
from gnrvdw.units import N_per_m_from_eV_per_nm2  # noqa: E402

ET = MaterialParams().youngs_2d_eV_per_nm2
#: name -> (angle_deg, wide_sheet_peak options); "check_*": the closed forms' assumptions (u_z locked, C11 = Et)
CASES = {
    "armchair": (90.0, {}),
    "zigzag": (0.0, {}),
    "armchair, lateral locked": (90.0, dict(shear_factor=1e4)),
    "check_armchair_locked": (90.0, dict(shear_factor=1e4, c11_eV_per_nm2=ET, normal=False)),
    "check_zigzag_locked": (0.0, dict(shear_factor=1e4, c11_eV_per_nm2=ET, normal=False, lateral=False)),
    "check_armchair_free": (90.0, dict(shear_factor=1e-10, c11_eV_per_nm2=ET, normal=False)),
}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--h", type=float, default=0.25, help="element length (nm)")
    ap.add_argument("--L", type=float, default=100.0, help="sheet length (nm)")
    ap.add_argument("--checks", action="store_true", help="also the closed-form limits")
    a = ap.parse_args(argv)
    refs = {"check_armchair_locked": cf.F_y_max_eV_per_nm(1.0), "check_zigzag_locked": cf.F_x_max_eV_per_nm(1.0),
            "check_armchair_free": float(np.max(cf.F_y_unconstrained_eV_per_nm(np.linspace(0, 0.2, 200001), 1.0)))}
    for name, (angle, kw) in CASES.items():
        if name.startswith("check") and not a.checks:
            continue
        t0 = time.perf_counter()
        r = wide_sheet_peak(angle, h_nm=a.h, length_nm=a.L, **kw)
        ref = f"  (closed form {N_per_m_from_eV_per_nm2(refs[name]):.4f})" if name in refs else ""
        print(f"{name:26s} first peak {r.peak_per_width_N_per_m:.4f} N/m at {r.end_displacement_nm:.5f} nm, "
              f"h {a.h:g} nm, {r.newton_iterations} Newton iterations, {time.perf_counter() - t0:.1f} s{ref}",
              flush=True)


if __name__ == "__main__":
    main()
