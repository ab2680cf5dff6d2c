"""Section 1's rows without a model run: the closed forms at the paper's parameters and the Appendix fit."""

from __future__ import annotations

import json
import math

from gnrvdw.continuum import closed_form as cf
from gnrvdw.fitting.bundled import BUNDLED_FITS

from ..analytic import quantities
from .claims import ANALYTIC_KEYS, CLAIMS, FX, FY, IP
from .results import check, row

#: the closed forms of validation.analytic the paper states a number for, in the order of the rows
_CLOSED = {"run": "closed form", "scene_file": "", "result_file": ""}


def closed_form_rows() -> list[dict]:
    q = {x.key: x for x in quantities()}
    rows = [check(f"closed:{key}", q[key].value, run=dict(_CLOSED)) for key in ANALYTIC_KEYS]
    rows.append(check("closed:Fy_over_Fx", FY / FX, run=dict(_CLOSED)))
    g0, kz = IP.gamma0_eV_per_nm2, cf.k_z_eV_per_nm4()
    printed = math.sqrt(4 * g0 / kz)
    rows.append(check("closed:z0_inversion", cf.z0_nm_from_stiffness(g0, kz), run=dict(_CLOSED),
                      note=f"the paper prints z0 = sqrt(4 Gamma0/k_z) = {printed:.4f} nm (3.2x too small); its own "
                           f"Eq 12 k_z = 40 Gamma0/z0^2 needs sqrt(40 Gamma0/k_z) = "
                           f"{cf.z0_nm_from_stiffness(g0, kz):.4f} nm, which is what we use"))
    return rows


def appendix_rows() -> list[dict]:
    """The Appendix fit: our DC fit of CC.KC-full beside the paper's numbers, and the paper against itself."""
    fit = BUNDLED_FITS / "interface_CC.KC-full" / "fit.json"
    if not fit.is_file():
        return [row("appendix:missing", "Appendix", "interface fit", None, None, status="not available",
                    note=f"{fit} is missing")]
    d = json.loads(fit.read_text())["comparison"]
    ovp, sc = d["ours_vs_paper"], d["paper_self_consistency"]
    src = {"run": "gnrvdw fit interface --kc CC.KC-full (docs/make_fits.py)", "scene_file": "",
           "result_file": str(fit)}
    w0, w1 = CLAIMS["appendix:W0"].paper, CLAIMS["appendix:W1"].paper
    rows = [
        check("appendix:W0", ovp["W0_3p34_meV"][0], run=src,
              note=f"the paper's own A6 with its a0, b0 gives {sc['A6_at_z0_from_a0_b0_meV']:.2f} meV "
                   f"({sc['A6_at_z0_from_a0_b0_meV'] / w0 - 1:+.1%}): the Appendix disagrees with itself"),
        check("appendix:W1", ovp["W1_3p34_meV"][0], run=src,
              note=f"the paper's A7 with its a1, b1 gives {sc['A7_at_z0_from_a1_b1_meV']:.3f} meV "
                   f"({sc['A7_at_z0_from_a1_b1_meV'] / w1 - 1:+.1%}); its eps1 = 0.133, beta = 28.7 "
                   "follow a1, b1 (A14), not the stated W1"),
    ]
    for key in ("A11_epsilon0_from_fits_meV", "A11_epsilon0_from_stated_W0_W1_meV",
                "A13_epsilon0_from_z4_coefficients_meV", "A13_epsilon0_from_z10_coefficients_meV"):
        rows.append(check(f"appendix:{key}", sc[key], run=src,
                          note="the paper's stated numbers against each other (no model run): "
                               + "; ".join(sc["findings"][3:4] if "A11" in key else sc["findings"][4:5])))
    rows.append(check("appendix:AB_minimum", sc["AB_minimum_of_paper_fits_A"], run=src))
    b1e = ovp["beta_minus_1_times_epsilon1_meV_direct"]
    rows.append(check("appendix:corrugation", b1e[0], paper=b1e[1], run=src,
                      note="eps1 and beta separately depend strongly on the fit (ours "
                           f"{ovp['epsilon1_meV_direct'][0]:.3g} meV and {ovp['beta_direct'][0]:.3g}, the paper's "
                           "0.133 and 28.7); their combination is stable; no tolerance is claimed"))
    return rows
