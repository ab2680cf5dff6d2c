"""The stacking a ribbon starts in, the one convention the continuum model and the MD builder share (imports
nothing of gnrvdw): both engines read it here, so their starts cannot disagree."""

from __future__ import annotations

import math


def start_stacking(angle_deg: float) -> str:
    """The stacking a ribbon at ``angle_deg`` from zigzag x starts in: "AB" or "BA".

    In the paper's frame (x zigzag, y armchair, u from AB, AA at u = (0, +a), Eq 3) a ribbon starts in AB when
    sin(3 theta) <= 1e-9 and in the other minimum, BA, otherwise.  Why: a +axial pull then meets the same
    sequence of stackings at every orientation that is the same lattice direction -- 30 deg runs
    AB -> AA -> BA -> SP -> AB as 90 does (Fig. 6), and 0 and 60 deg (zigzag) stay as they are.  Without it
    30 and 90 deg, the same armchair direction of the lattice, would be half a period apart.
    """
    return "AB" if math.sin(3.0 * math.radians(angle_deg)) <= 1e-9 else "BA"
