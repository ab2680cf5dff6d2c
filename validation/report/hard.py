"""Section 4, the hard cases: what the continuum runs show where the physics changes character (Sec 5.1, 5.2),
next to what each case expects; the thresholds shared with Section 1 are its claims' (:mod:`.claims`)."""

from __future__ import annotations

import numpy as np

from ..compare import KNOWN_CAUSES, NO_CAUSE
from .claims import CLAIMS, G0B, TAU_X
from .results import Results, sweep


def _snap_reason(consistent, ks, k, d, F, i) -> str:
    """Why a constrained slide's slip does not match what its length expects: the quantity the row compares is the
    force just before the largest drop at a slip, against 20 % of the peak."""
    if consistent:
        return ""
    if consistent is None:
        return ("no verdict: between 5 and 10 nm and beyond 50 nm the row reads no criterion from the curve (a "
                "gliding soliton shows in the profiles, which it does not read)")
    if not ks:
        return f"no slip within the run's {d[-1]:.3g} nm, so no snap; {NO_CAUSE}"
    share = F[k - 1] / F[i]
    if share <= 0.2:
        return (f"the largest slip comes at {d[k]:.3g} nm, where the force has fallen to {F[k - 1]:.3g} nN, "
                f"{share:.1%} of the {F[i]:.3g} nN peak (a snap: > 20 %): the ribbon follows the softening branch "
                f"almost to zero force before it slips; why this length already does: "
                f"{NO_CAUSE}")
    return (f"a slip at {d[k]:.3g} nm while the force is {share:.1%} of the peak (> 20 %: a snap) where a rigid flake "
            f"slides smoothly; {NO_CAUSE}")


def section_hard(R: Results) -> dict:
    rows = []
    for L, name in sorted(sweep(R, "fig5_zigzag_constrained_L").items()):
        d, f, slip, r = R.curve(name)
        F = f["axial"]
        i = int(np.nanargmax(F))
        ks = [k for k in np.flatnonzero(slip) if k > 0]
        k_big = max(ks, key=lambda k: F[k - 1] - F[k], default=None)   # the largest drop at a slip
        snap = bool(ks) and F[k_big - 1] > 0.2 * F[i]
        expect = ("snap (Sec 5.2): the soliton meets the free end before it is fully formed - a slip while the "
                  "force is still > 20 % of the peak" if 10 <= L < 50
                  else "smooth, ~sinusoidal: slides like a rigid flake" if L <= 5 else "a soliton forms and glides")
        seen = (f"{len(ks)} slip{'s' if len(ks) > 1 else ''}; at {d[k_big]:.3g} nm the force drops from "
                f"{F[k_big - 1]:.3g} to {F[k_big]:.3g} nN" if ks else "no slip: smooth")
        consistent = snap if 10 <= L < 50 else (not snap if L <= 5 else None)
        rows.append({"id": f"hard:snap_L{L:g}", "case": f"constrained zigzag slide, L = {L:g} nm",
                     "expected": expect, "seen": seen + f"; peak {F[i]:.3g} nN at {d[i]:.3g} nm",
                     "status": {True: "consistent", False: "differs", None: "-"}[consistent],
                     "reason": _snap_reason(consistent, ks, k_big, d, F, i), **R.src(name)})
    if R.get("peel_L7_complete") is not None:
        d, f, slip, r = R.curve("peel_L7_complete")
        late = f["normal"][d >= 7.9]
        v = float(np.nanmax(np.abs(late))) / G0B if late.size else None
        rows.append({"id": "hard:peel_off", "case": "complete peel-off, L = 7 nm", "expected":
                     "the force falls from the plateau Gamma0 b to zero once the tail leaves the substrate",
                     "seen": f"|F| <= {v:.2%} of Gamma0 b beyond d = L + 0.9 nm; all states stable: "
                             f"{all(r['curve']['stable'])}",
                     "status": "consistent" if v is not None and v < CLAIMS["fig3a:peeled_off"].below else "differs",
                     **R.src("peel_L7_complete")})
    peel = sweep(R, "fig3b_peel_L")
    if 0.5 in peel and 10.0 in peel:
        a, b = R.get(peel[0.5])["metrics"], R.get(peel[10.0])["metrics"]
        rows.append({"id": "hard:very_short_peel", "case": "very short ribbon peeled, L = 0.5 nm",
                     "expected": "below ~1 nm the peel stiffness and the peak drop (Eq 14 with L < lambda_z)",
                     "seen": f"K_z {a['initial_stiffness_N_per_m']:.3g} vs {b['initial_stiffness_N_per_m']:.3g} N/m, "
                             f"peak {a['peak_force_nN']:.3g} vs {b['peak_force_nN']:.3g} nN (L = 10 nm)",
                     "status": ("consistent" if a["peak_force_nN"] < CLAIMS["fig3b:peak_short"].below * b["peak_force_nN"]
                                else "differs"),
                     **R.src(peel[0.5])})
    for prefix, tau, lab, tol in (("fig5_zigzag_constrained_L", TAU_X, "tau_xm b L",
                                   {2.0: CLAIMS["fig5:rigid2"].rel, 5.0: CLAIMS["fig5:rigid5"].rel}),
                                  ("fig12_zigzag_unconstrained_L", 0.5 * TAU_X, "0.5 tau_xm b L (Eq 35)",
                                   {5.0: CLAIMS["fig12zz:rigid5"].rel})):
        for L, name in sorted(sweep(R, prefix).items()):
            if L > 5:
                continue
            pk = R.get(name)["metrics"]["peak_force_nN"]
            t = tol.get(L)
            cons = "unconstrained" if "unconstrained" in prefix else "constrained"
            rows.append({"id": f"hard:rigid_{cons}_L{L:g}", "case": f"rigid-flake slide, L = {L:g} nm ({cons})",
                         "expected": f"peak = {lab} = {tau * L:.4g} nN" + (f" (±{t:.1%})" if t else ""),
                         "seen": f"peak {pk:.4g} nN ({pk / (tau * L) - 1:+.2%})",
                         "status": ("consistent" if abs(pk / (tau * L) - 1) <= t else "differs") if t else "-",
                         "reason": "" if t and abs(pk / (tau * L) - 1) <= t else KNOWN_CAUSES.get(
                             f"hard:rigid_{cons}_L{L:g}", f"the peak is {pk / (tau * L) - 1:+.2%} off, beyond "
                             f"±{t:.1%}; {NO_CAUSE}" if t else f"no tolerance is claimed at L = {L:g} nm"),
                         **R.src(name)})
    failed = [n for n, o in R.o.items() if o.answer is None]
    unstable = [n for n, o in R.o.items() if o.answer is not None and o.job.kind == "run"
                and not all(o.answer["curve"]["stable"])]
    rows.append({"id": "hard:stability", "case": "every run of this report", "expected":
                 "every run finishes; every recorded state is a stable equilibrium",
                 "seen": f"{len(failed)} failed" + (f" ({', '.join(failed)})" if failed else "")
                 + f"; {len(unstable)} with unstable states" + (f" ({', '.join(unstable)})" if unstable else ""),
                 "status": "consistent" if not failed and not unstable else "differs"})
    for r in rows:     # the rows whose reason is their own numbers: what was measured against what was expected
        if r["status"] != "consistent" and not r.get("reason"):
            r["reason"] = f"measured {r['seen']}, expected {r['expected']}; {NO_CAUSE}"
    return {"id": "hard", "title": "4. Hard cases", "rows": rows,
            "intro": "What the continuum runs show where the physics changes character, next to what each case "
                     "expects (Sec 5.1, 5.2)."}
