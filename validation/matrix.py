"""The continuum-vs-MD compare matrix: matched scenes for ``gnrvdw compare``, as scene-file TOML text.

Zigzag, armchair and 45-degree chiral ribbons x constrained (lateral and normal fixed) and unconstrained slides at
each length; a 90-degree peel at L = 5 nm lifted 2 nm; a peel-fixed 5 nm ribbon.  The peels run on the first KC
file only (every scene on the first file, the slides on the others too).  The report's standard and full tiers
and benchmarks/bench_compare.py run it.
"""

from __future__ import annotations

SLIDES = [("zigzag", None), ("armchair", None), ("chiral", 45.0)]
SLIDE_END_NM = {"zigzag": 0.3, "armchair": 0.45, "chiral": 0.35}


def scenes(kc_files: list[str], lengths: list[float], step_nm: float = 0.0125, atomistic: str = "") -> dict[str, str]:
    """name -> scene TOML text; atomistic: extra [atomistic] lines."""
    out = {}
    for ki, kc in enumerate(kc_files):
        tag = kc.replace(".", "")
        atom = f'[atomistic]\ninterlayer_file = "{kc}"\n' + atomistic
        for L in lengths:
            for orient, angle in SLIDES:
                for cons in ("constrained", "unconstrained"):
                    name = f"{tag}_{orient}_{cons}_L{L:g}"
                    fixed = "fixed" if cons == "constrained" else "free"
                    out[name] = (f'name = "{name}"\n[ribbon]\nlength_nm = {L!r}\nwidth_nm = 1.0\norientation = "{orient}"\n'
                                 + (f"chiral_angle_deg = {angle!r}\n" if angle is not None else "")
                                 + f'[loading]\nmode = "slide"\nend_displacement_nm = {SLIDE_END_NM[orient]!r}\n'
                                 f'step_nm = {step_nm!r}\n[constraints]\nlateral = "{fixed}"\nnormal = "{fixed}"\n' + atom)
        if ki == 0:
            out[f"{tag}_peel_L5"] = (f'name = "{tag}_peel_L5"\n[ribbon]\nlength_nm = 5.0\nwidth_nm = 1.0\n'
                                     'orientation = "zigzag"\n[loading]\nmode = "peel"\nend_displacement_nm = 2.0\n'
                                     'step_nm = 0.025\n' + atom)
            out[f"{tag}_peel_fixed_L5"] = (f'name = "{tag}_peel_fixed_L5"\n[ribbon]\nlength_nm = 5.0\nwidth_nm = 1.0\n'
                                           'orientation = "zigzag"\n[loading]\nmode = "peel-fixed"\n'
                                           'end_displacement_nm = 1.0\nstep_nm = 0.025\n' + atom)
    return out
