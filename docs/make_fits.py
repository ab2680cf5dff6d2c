"""Regenerate the parameter fits kept in fitting/fits/ (parameter TOML, fit.json and plots of each).

    python docs/make_fits.py [--only interface_CC.KC-full,elastic_rebo]

Each entry is one `gnrvdw fit` command; its output folder is replaced only when the command succeeds
(it writes into a temporary folder first), so an interrupted regeneration leaves the old fits in place.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

from gnrvdw.fitting.bundled import BUNDLED_FITS

HERE = Path(__file__).resolve().parent
FITS = {
    # the paper's DC variant (r_cut 20 A, 2 A smoothing, continuum tail) on KC-full: compare with the Appendix
    "interface_CC.KC-full": ["fit", "interface", "--kc", "CC.KC-full", "--variant", "paper", "--harmonics", "auto"],
    # the hydrogen-passivated set as pair kolmogorov/crespi/full runs it (taper on, 1.6 nm): the MD engine's edges
    "interface_CH_taper.KC": ["fit", "interface", "--kc", "CH_taper.KC", "--variant", "lammps", "--taper", "1",
                              "--harmonics", "auto"],
    # the MD engine's default interface (CC.KC-full, taper on, 1.6 nm): the parameters to cross-check MD with
    "interface_CC.KC-full_md": ["fit", "interface", "--kc", "CC.KC-full", "--variant", "lammps", "--taper", "1",
                                "--harmonics", "auto"],
    # the same without the taper (a scene's [atomistic] taper = false)
    "interface_CC.KC-full_md_notaper": ["fit", "interface", "--kc", "CC.KC-full", "--variant", "lammps", "--taper",
                                        "0", "--harmonics", "auto"],
    "elastic_rebo": ["fit", "elastic", "--intralayer", "rebo"],
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="", help="comma-separated names of " + ", ".join(FITS))
    args = ap.parse_args()
    names = [n for n in FITS if not args.only or n in args.only.split(",")]
    for name in names:
        final, tmp = BUNDLED_FITS / name, BUNDLED_FITS / f".{name}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        t = time.perf_counter()
        cmd = [sys.executable, "-m", "gnrvdw.validation.cli", *FITS[name], "--out", str(tmp), "--no-progress"]
        p = subprocess.run(cmd, cwd=HERE.parent, capture_output=True, text=True)
        if p.returncode != 0:
            print(f"{name}: FAILED ({p.stderr.strip().splitlines()[-1:]})", file=sys.stderr)
            return 1
        shutil.rmtree(final, ignore_errors=True)
        tmp.rename(final)
        print(f"{name}: {time.perf_counter() - t:.0f} s -> {final}")
        print("  " + p.stdout.strip().replace(str(tmp), str(final)).replace("\n", "\n  "))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
