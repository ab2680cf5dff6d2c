"""The loading modes, one table that the continuum model, the scene, the metrics and the engine adapters read.

Each mode says which end-displacement component the grip controls (the recorded curve's abscissa and the force
of ``peak_force_nN``), which end components it prescribes (the rest are free), whether a lift phase comes before
the recorded travel, whether the ribbon leaves the substrate (so ``[constraints] normal = "fixed"`` is not
allowed), the defaults of ``[loading]``, and which metrics the mode defines.  ``continuum.ribbon`` reads it
directly; the atomistic engine, which imports no sibling, receives a mode's attributes (controlled and
prescribed components, lift) from its adapter in ``validation.engines`` as ``atomistic.quasistatic.options.Loading``.
"""

from __future__ import annotations

from dataclasses import dataclass

from gnrvdw.constants import COMPONENTS


@dataclass(frozen=True)
class LoadingMode:
    name: str
    controlled: str                 # the component under displacement control
    prescribed: tuple[str, ...]     # end components the grip prescribes (controlled one included); others free
    lift_phase: bool                # the end is lifted to lift_nm (all held) before the recorded axial travel
    leaves_substrate: bool          # part of the ribbon detaches: the normal field is needed, normal = "fixed" refused
    default_end_nm: float           # [loading] end_displacement_nm default
    default_step_nm: float          # [loading] step_nm default
    steady_force: bool = False      # steady_force_nN is defined (a peel with a free in-plane end, Eq 15)
    critical_angle: bool = False    # critical_angle_deg is defined (an in-plane-held lifted end, Eq 42)
    description: str = ""

    @property
    def controlled_index(self) -> int:
        return COMPONENTS.index(self.controlled)

    @property
    def allowed_normal(self) -> tuple[str, ...]:
        return ("free",) if self.leaves_substrate else ("free", "fixed")


MODES: dict[str, LoadingMode] = {m.name: m for m in (
    LoadingMode("peel", "normal", ("normal",), False, True, 3.0, 0.01, steady_force=True,
                description="the end lifted normal to the substrate, free in plane (Sec 3.1, Fig 3)"),
    LoadingMode("peel-fixed", "normal", ("axial", "lateral", "normal"), False, True, 3.0, 0.01, critical_angle=True,
                description="the end lifted with its in-plane position held (Sec 5.1, Fig 10)"),
    LoadingMode("slide", "axial", ("axial",), False, False, 1.0, 0.0025,
                description="the end pulled along the axis on the substrate (Secs 3.2-3.4, 4)"),
    LoadingMode("slide-lifted", "axial", ("axial", "lateral", "normal"), True, True, 1.0, 0.0025, critical_angle=True,
                description="the end lifted to lift_nm, then pulled along the axis at that height (Sec 5.2, Fig 11)"),
)}


def mode(name: str) -> LoadingMode:
    try:
        return MODES[name]
    except KeyError:
        raise KeyError(f"mode = {name!r}: allowed {', '.join(map(repr, MODES))}") from None
