"""``fit_interface``: the refit of the interlayer potential from a KC file, stage by stage (``gnrvdw fit interface``).

The stages are those of :mod:`.stages`; see the package's docstring for the route and which parameters are written.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from gnrvdw.continuum import write_parameter_file
from gnrvdw.files import json_safe

from ..dc import AtomMonolayer, make_variant
from ..errors import FitError
from ..kc import KCParams, read_kc_file
from .appendix import DEFAULT_WINDOW_A, Z_GRID_A, bilayer_dataset, fit_bilayer_direct, sensitivity, window_mask
from .output import fit_report, summary, write_fit_json
from .plots import plot_fits
from .references import Z_REF_A, lammps_references
from .shells import MAX_AUTO_HARMONICS
from .stages import appendix_route, checks_table, dc_landscape, interface_parameters, reference_checks


def _check_harmonics(harmonics) -> None:
    if not (harmonics is None or harmonics == "auto" or (isinstance(harmonics, int) and not isinstance(harmonics, bool)
                                                         and 1 <= harmonics <= MAX_AUTO_HARMONICS)):
        raise FitError(f"harmonics = {harmonics!r}: allowed: 'auto' or an integer from 1 to {MAX_AUTO_HARMONICS}")


def fit_interface(kc: str = "CC.KC-full", variant: str = "paper", out_dir: Path | str = Path("fit_interface"),
                  progress: bool = True, window_A=DEFAULT_WINDOW_A, weighting: str = "uniform",
                  lammps_rcut_A: float | None = None, lammps_taper: bool | None = None, harmonics=None) -> dict:
    """Refit eps0, eps1, beta (and z0) from a KC parameter file; write interface.toml, fit.json and plots.

    kc      : KC file (path, or a name in LAMMPS's potentials dir); its C-C row is used
    variant : 'paper' (r_cut 20 A, d 2 A, continuum tail) or 'lammps' (pair kolmogorov/crespi/full itself)
    lammps_rcut_A, lammps_taper : the pair style's cutoff and taper flag for the lammps variant and for the
              LAMMPS reference numbers (default 16 A and taper 0, the pair style's own default; CH_taper.KC was
              parametrised with taper 1, and the MD engine runs with taper 1 by default -- see
              atomistic.quasistatic.interactions.Interactions -- so refit with lammps_taper=True to match those runs)
    harmonics : None (the paper's route: the direct A9 fit over ``window_A`` goes into interface.toml), an
              integer n (the n-shell potential of :func:`~gnrvdw.fitting.interface.shells.fit_shells`, z-forms
              fitted over z0 +- 0.3 A), or "auto": the fewest shells whose checks are all within 2 %
              (:func:`~gnrvdw.fitting.interface.shells.choose_harmonics`)
    fit.json's ``checks`` compares the written potential with the reference: LAMMPS (pair
    kolmogorov/crespi/full at the lammps settings) for the lammps variant, the DC lattice sum for the paper
    variant (LAMMPS cannot run its 20 A smoothing and continuum tail; its LAMMPS numbers are beside).
    Returns the fit.json content (plus a one-line 'summary').  FitError on bad
    input (malformed KC file, unknown variant, empty z-window),
    FitConvergenceError if a nonlinear fit does not converge.
    """
    t_start = time.perf_counter()
    _check_harmonics(harmonics)
    lmp_variant = make_variant("lammps", rcut_A=lammps_rcut_A, taper=lammps_taper)
    dc_variant = lmp_variant if variant == "lammps" else make_variant(variant)
    window_mask(Z_GRID_A, window_A)
    p: KCParams = read_kc_file(kc)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    W = AtomMonolayer(p, dc_variant)

    def say(msg):
        if progress:
            print(f"[fit interface] {msg}", file=sys.stderr, flush=True)

    say(f"{p.source}: DC ({variant}) W0(z), W1(z) on {Z_GRID_A.size} spacings")
    route = appendix_route(W, window_A, weighting, p.z0_A)
    say("direct A9 fit to the DC bilayer energies")
    data = bilayer_dataset(W, window_A)
    direct = fit_bilayer_direct(*data, z0_A=None, bond_A=W.bond_A)
    direct_fixed = fit_bilayer_direct(*data, z0_A=p.z0_A, bond_A=W.bond_A)
    say("sensitivity to window and weighting")
    sens = sensitivity(route.z, route.w0, route.w1, p.z0_A, W)
    landscape = dc_landscape(W, route.w1_ref_meV)

    say("LAMMPS references")
    lmp_ref, lmp_note = lammps_references(str(p.source), W, Z_REF_A, lmp_variant)
    say("checks: rigid flat flake on the DC landscape" + ("" if lmp_ref is None else " and in LAMMPS"))
    ref = reference_checks(W, variant, lmp_variant, str(p.source), with_lammps=lmp_ref is not None)
    chosen = interface_parameters(W, direct, window_A, harmonics, ref.reference, say)
    write_parameter_file(out_dir / "interface.toml", interface=chosen.params,
                         comment=f"gnrvdw fit interface: kc = {p.source}, variant = {variant}\n{chosen.how}")
    checks = checks_table(ref, chosen.model_checks)

    report = fit_report(variant=variant, dc_variant=dc_variant, p=p, W=W, route=route, direct=direct,
                        direct_fixed=direct_fixed, sens=sens, landscape=landscape, lmp_ref=lmp_ref,
                        lmp_note=lmp_note, ref=ref, chosen=chosen, checks=checks, window_A=window_A,
                        weighting=weighting)
    report["plots"] = plot_fits(out_dir, route.z, route.w0, route.w1, route.f0, route.f1, route.alts, W,
                                direct["z0_A"], direct)
    report["seconds"] = time.perf_counter() - t_start
    report = json_safe(report)
    write_fit_json(out_dir / "fit.json", report)
    report["summary"] = summary(p, variant, route, direct, chosen.how, ref.source)
    say(report["summary"])
    return report
