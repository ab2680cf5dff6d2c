"""Section 1's sweeps: the peel and slide peaks against length (Figs 3b, 5, 7, 12) and against width (Fig 13)."""

from __future__ import annotations

import functools

import numpy as np

from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum.plate import wide_sheet_peak
from gnrvdw.units import N_per_m_from_eV_per_nm2, nN_from_eV_per_nm

from .claims import CLAIMS, FX, FY, G0B, TAU_X, TAU_Y
from .results import Results, check, fig, line, pts, sweep


def fig3b(R: Results, figs: list) -> list[dict]:
    """Fig 3b: peel stiffness and peak against length (a figure, and the rows of its flat and short ends)."""
    peel = sweep(R, "fig3b_peel_L")
    if not peel:
        return []
    Ls = sorted(peel)
    K = [R.get(peel[L])["metrics"]["initial_stiffness_N_per_m"] for L in Ls]
    P = [R.get(peel[L])["metrics"]["peak_force_nN"] for L in Ls]
    Lc = np.geomspace(min(Ls), max(Ls), 200)
    figs.append(fig("fig3b", "Fig 3b: peel stiffness and peak force vs length (b = 1 nm)", "L (nm)",
                    "K_z (N/m) / peak (nN)", xscale="log", series=[
                        pts("K_z, ours", Ls, K),
                        line("Eq 14 K_z(L)", Lc, [N_per_m_from_eV_per_nm2(cf.K_z_eV_per_nm2(1.0, x)) for x in Lc]),
                        pts("peak, ours", Ls, P), line("2 Gamma0 b", Lc, [2 * G0B] * len(Lc), dashed=True)]))
    byL = dict(zip(Ls, zip(K, P)))
    src = R.src(*(peel[L] for L in Ls))
    rows = []
    if 5.0 in byL and 10.0 in byL:
        rows += [check("fig3b:K_flat", byL[5.0][0] / byL[10.0][0], run=src),
                 check("fig3b:peak_flat", byL[5.0][1] / byL[10.0][1], run=src)]
        if 0.5 in byL:
            rows += [check("fig3b:K_short", byL[0.5][0] / byL[10.0][0], run=src),
                     check("fig3b:peak_short", byL[0.5][1] / byL[10.0][1], run=src)]
    return rows


#: the slide sweeps: run-name prefix, figure id, title, normalisation, rigid-flake slope (nN/nm), constraint,
#: plateau line (label, nN)
_SLIDE_SWEEPS = (
    ("fig5_zigzag_constrained_L", "fig5", "Fig 5: constrained zigzag slide vs length", FX, TAU_X,
     "constrained", ("F_x^max (Eq 22)", FX)),
    ("fig7_armchair_constrained_L", "fig7", "Fig 7: constrained armchair slide vs length", FY, TAU_Y,
     "constrained", ("F_y^max (Eq 32)", FY)),
    ("fig12_zigzag_unconstrained_L", "fig12zz", "Fig 12: unconstrained zigzag slide vs length", FX,
     0.5 * TAU_X, "unconstrained", ("0.485 F_x^max (paper)", CLAIMS["fig8:peak"].paper * FX)),
    ("fig12_armchair_unconstrained_L", "fig12ac", "Fig 12: unconstrained armchair slide vs length", FY,
     nN_from_eV_per_nm(cf.rigid_flake_peak_eV_per_nm(1.0, 1.0, "unconstrained-armchair")), "unconstrained",
     ("0.458 F_y^max (paper)", CLAIMS["fig12ac:plateau"].paper * FY)))
_RIGID_LABEL = {"fig5": "rigid flake tau_xm b L", "fig7": "rigid flake tau_ym b L",
                "fig12zz": "rigid flake 0.5 tau_xm b L (Eq 35)", "fig12ac": "rigid flake 0.568 tau_ym b L (Eq 38)"}


def slide_sweeps(R: Results, figs: list) -> list[dict]:
    """Figs 5, 7, 12: slide peaks against length; flat for long ribbons, rigid flakes for short ones (Sec 5.2)."""
    rows = []
    for prefix, figid, title, norm, rigid, cmode, plateau in _SLIDE_SWEEPS:
        sw = sweep(R, prefix)
        if not sw:
            continue
        Ls = sorted(sw)
        P = [R.get(sw[L])["metrics"]["peak_force_nN"] for L in Ls]
        K = [R.get(sw[L])["metrics"]["initial_stiffness_N_per_m"] for L in Ls]
        Lc = np.geomspace(min(Ls), max(Ls), 200)
        series = [pts("peak, ours", Ls, P), line(_RIGID_LABEL[figid], Lc, rigid * Lc, dashed=True),
                  line(plateau[0], Lc, [plateau[1]] * len(Lc), dashed=True)]
        if cmode == "constrained":
            series += [pts("K_x (N/m), ours", Ls, K),
                       line("Eq 27 K_x(L) (N/m)", Lc, [N_per_m_from_eV_per_nm2(cf.K_x_eV_per_nm2(1.0, x)) for x in Lc])]
        figs.append(fig(figid, title + " (b = 1 nm)", "L (nm)",
                        "peak (nN) / K_x (N/m)" if cmode == "constrained" else "peak (nN)", xscale="log",
                        yscale="log", series=series))
        by = dict(zip(Ls, P))
        src = R.src(*(sw[L] for L in Ls))
        if 20.0 in by and 40.0 in by:
            rows.append(check(f"{figid}:flat", by[20.0] / by[40.0], run=src))
        if figid == "fig12ac" and 40.0 in by:
            rows.append(check("fig12ac:plateau", by[40.0] / FY, run=src))
        if f"{figid}:rigid5" in CLAIMS and 5.0 in by:
            rows.append(check(f"{figid}:rigid5", by[5.0] / (rigid * 5.0), run=src))
        if figid == "fig5" and 2.0 in by:
            rows.append(check("fig5:rigid2", by[2.0] / (TAU_X * 2.0), run=src))
    return rows


def fig13(R: Results, figs: list) -> list[dict]:
    """Fig 13: peak per width against width on the plate model (a figure, and a row per orientation)."""
    rows, series = [], []
    for orient in ("zigzag", "armchair"):
        paper = CLAIMS[f"fig13:{orient}"].paper
        by = {}
        for n in R.o:
            if n.startswith(f"fig13_{orient}_b") and R.get(n) is not None:
                by[float(n.rsplit("_b", 1)[1])] = (n, R.get(n)["metrics"]["peak_force_nN"])
        if not by:
            continue
        bs = sorted(by)
        per_b = [by[b][1] / b for b in bs]
        limit = _wide_sheet_limit_N_per_m(orient)
        series += [pts(f"{orient}, ours (nN/nm = N/m)", bs, per_b),
                   line(f"{orient}, paper ~{paper} N/m", bs, [paper] * len(bs), dashed=True),
                   line(f"{orient}, b -> infinity limit {limit:.3g} N/m", bs, [limit] * len(bs), dashed=True)]
        rows.append(check(f"fig13:{orient}", per_b[-1], run=R.src(*(by[b][0] for b in bs)), b=f"{bs[-1]:g}",
                          note="the paper: ~2.7 (zigzag) and ~3.83 N/m (armchair), quasi-linear in b; "
                               f"ours over b = {', '.join(f'{b:g}' for b in bs)} nm: "
                               + ", ".join(f"{v:.3g}" for v in per_b)
                               + f"; the infinitely wide sheet's limit (continuum.plate.wide_sheet_peak): {limit:.3g}"))
    if series:
        figs.append(fig("fig13", "Fig 13: peak force per width vs width (plate model, L = 100 nm)", "b (nm)",
                        "peak / b (N/m)", series=series))
    return rows


@functools.lru_cache(maxsize=None)
def _wide_sheet_limit_N_per_m(orient: str) -> float:
    """Fig. 13's b -> infinity: the first peak per width of the sheet uniform across its width (~3 s armchair)."""
    return wide_sheet_peak(0.0 if orient == "zigzag" else 90.0, h_nm=0.5, tol_nm=1e-5).peak_per_width_N_per_m
