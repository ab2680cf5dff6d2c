"""The continuum engine's ``[continuum] edges`` choice: "none", "fitted" or "auto", and why (``model.edges_why``).

The rod's edge term (:mod:`continuum.ribbon.edges`) is fitted once, to MD references of full KC
(``fitting.fits/edges_CC.KC-full_md``, docs/edges/README.md): it applies to a scene whose interface is that fit's
interface (the one ``gnrvdw compare`` matches to CC.KC-full at 16 A with the taper) and whose ribbon is zigzag or
armchair.  What each value does:

* ``"none"``: the paper's edge-free ribbon (Sec. 2), every number as without the key;
* ``"fitted"``: the bundled edge fit of the scene's orientation; refused (one line) for another interface than the
  fit's, for a chiral ribbon, and for the plate;
* ``"auto"``: the fitted edges where their estimated effect on the scene's metrics exceeds a quarter of the matched
  tolerance (:data:`THRESHOLDS`), else none.

The paper's own interface (``InterfaceParams()``, one harmonic, no atomistic potential behind it) has no edge to fit:
a run on it stays edge-free whatever the key says.  Chiral ribbons are refused rather than interpolated: a chiral
edge is a sequence of zigzag and armchair segments with kinks, and the two fits' harmonic coefficients (substrate
frame) differ in sign and size (cosines -2.2, +4.7 against +1.3, -2.8; sines +7.3 against +2.2 meV/nm), so no mixing rule of theirs has been
measured.
"""

from __future__ import annotations

import numpy as np

from gnrvdw.continuum import InterfaceParams
from gnrvdw.continuum.loading import MODES as LOADING_MODES
from gnrvdw.continuum.plan import uses_plate
from gnrvdw.continuum.potential import InterfacePotential
from gnrvdw.continuum.ribbon.edges import energy_per_length, rest_registry
from gnrvdw.fitting.edges import EDGES_FIT, bulk_interface, bundled_edges

from ..scene import SceneError

#: the edge fit's ribbons: axis angle from zigzag -> the fit's edge kind
KINDS = {0.0: "zigzag", 90.0: "armchair"}
#: "auto" includes the edges where their estimated effect exceeds a quarter of compare's matched tolerance
#: (validation.compare.TOLERANCES: peak 3 %, initial stiffness 5 %)
THRESHOLDS = {"initial_stiffness": 0.25 * 0.05, "peak_force": 0.25 * 0.03, "steady_force": 0.25 * 0.03}
FIT_NAME = EDGES_FIT.parent.name


def _same_interface(a: InterfaceParams, b: InterfaceParams) -> bool:
    ma, mb = a.to_mapping(), b.to_mapping()
    if ma.keys() != mb.keys():
        return False
    for k in ma:
        x, y = ma[k], mb[k]
        if isinstance(x, str) or isinstance(y, str):
            if x != y:
                return False
        elif not np.allclose(np.asarray(x, float), np.asarray(y, float), rtol=1e-9, atol=0.0):
            return False
    return True


def estimated_effect(params, interface: InterfaceParams, angle_deg: float, width_nm: float, mode: str) -> dict:
    """The edges' relative effect on a rigid ribbon of this width, per metric: with edges at their rest registry
    against edge-free at AB.  Sliding modes: the rigid-translation stiffness along the axis and the largest axial
    force over one period (the short-ribbon peak); peeling modes: the normal stiffness at rest and the adhesion
    energy (the steady peel force).  Per unit length, so the length drops out; the share falls as 1/b for wide
    ribbons (zigzag stiffness -21 % at b = 1.065 nm, -17 % at 2, -11 % at 4, -6.2 % at 8: b x effect 0.23 -> 0.49,
    the rest shift's own softening decaying faster than the edge's curvature)."""
    pot = InterfacePotential(interface, angle_deg)
    r = rest_registry(params, pot, width_nm)

    def energy(u, edged):
        return width_nm * pot.energy(u) + (energy_per_length(params, pot, u) if edged else 0.0)
    c = 2 if LOADING_MODES[mode].controlled == "normal" else 0
    e = np.eye(3)[c]
    h = 1e-4
    k0, k1 = ((energy(u0 + h * e, ed) - 2 * energy(u0, ed) + energy(u0 - h * e, ed)) / h**2
              for u0, ed in ((np.zeros(3), False), (r, True)))
    out = {"initial_stiffness": float(k1 / k0 - 1.0)}
    if c == 2:
        far = np.array([0.0, 0.0, 5.0])
        a0, a1 = energy(far, False) - energy(np.zeros(3), False), energy(r + far, True) - energy(r, True)
        out["steady_force"] = float(a1 / a0 - 1.0)
    else:
        t = np.linspace(-0.3, 0.3, 1201)[:, None] * e
        f0 = np.gradient(energy(t, False), t[:, c]).max()
        f1 = np.gradient(energy(r + t, True), t[:, c]).max()
        out["peak_force"] = float(f1 / f0 - 1.0)
    return out


def choose(scene, case) -> tuple[object | None, str, str]:
    """(EdgeParams or None, "fitted" | "none", why) for a scene and its edge-free Case; SceneError (one line) where
    "fitted" cannot be had."""
    word = (scene.continuum or {}).get("edges", "none")
    if word == "none":
        return None, "none", "edges = 'none' (the default): the paper's edge-free ribbon (Sec. 2)"
    if _same_interface(scene.interface, InterfaceParams()):
        return None, "none", (f"edges = {word!r}, but the paper's one-harmonic interface has no atomistic edge to fit "
                              "(the edge fit is of full KC): edge-free")
    if not _same_interface(scene.interface, bulk_interface()):
        if word == "fitted":
            raise SceneError(f"[continuum] edges = 'fitted': only the {FIT_NAME} edge fit exists, for the "
                             "interface_CC.KC-full_md interface; the scene's [interface] is another")
        return None, "none", f"edges = 'auto': no edge fit for this interface (only {FIT_NAME})"
    kind = KINDS.get(float(scene.ribbon.angle_deg))
    if kind is None:
        if word == "fitted":
            raise SceneError(f"[continuum] edges = 'fitted': the edge fit has zigzag and armchair edges only, the "
                             f"ribbon is chiral ({scene.ribbon.angle_deg:g} deg; no mixing rule measured)")
        return None, "none", f"edges = 'auto': chiral ribbon ({scene.ribbon.angle_deg:g} deg), no edge fit for it"
    if uses_plate(case)[0]:
        if word == "fitted":
            raise SceneError("[continuum] edges = 'fitted': the edge term is the rod's; this scene runs the plate "
                             "(set fidelity = 'rod', or edges = 'none')")
        return None, "none", "edges = 'auto': the plate has no edge term (the rod's only)"
    params = bundled_edges(kind)
    eff = estimated_effect(params, case.interface, case.angle_deg, case.width_nm, case.mode)
    said = ", ".join(f"{k} {100 * v:+.2f} %" for k, v in eff.items())
    src = f"{FIT_NAME} ({kind})"
    if word == "fitted":
        return params, "fitted", f"edges = 'fitted': {src}; estimated effect at b = {case.width_nm:.4g} nm: {said}"
    big = [k for k, v in eff.items() if abs(v) > THRESHOLDS[k]]
    limits = ", ".join(f"{k} {100 * THRESHOLDS[k]:.2f} %" for k in eff)
    if big:
        return params, "fitted", (f"edges = 'auto': {src}, estimated effect at b = {case.width_nm:.4g} nm {said} "
                                  f"exceeds a quarter of the matched tolerance ({limits})")
    return None, "none", (f"edges = 'auto': estimated effect of {src} at b = {case.width_nm:.4g} nm {said} is "
                          f"within a quarter of the matched tolerance ({limits})")
