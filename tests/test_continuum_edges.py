"""``[continuum] edges``: "none" is today's continuum bit for bit, "fitted" softens the matched b = 1 nm zigzag slide
by the fitted amount, "auto" follows the estimated effect, the refusals are one line, and compare shows both."""

import json

import numpy as np
import pytest

from gnrvdw.continuum.potential import InterfacePotential
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec
from gnrvdw.continuum.ribbon.edges import rest_registry
from gnrvdw.fitting.edges import EDGES_FIT, bulk_interface, bundled_edges
from gnrvdw.validation import runner
from gnrvdw.validation.compare import compare
from gnrvdw.validation.engines import continuum_engine as ce
from gnrvdw.validation.scene import SceneError, scene_from_mapping

MATCHED = {k: (list(v) if isinstance(v, tuple) else v) for k, v in bulk_interface().to_mapping().items()}
#: the matched width of the 1 nm zigzag ribbon (N_C A0 / L, docs/compare.md) and its MD grip
B_MATCHED, GRIP = 1.0546, 0.554


def _scene(b=B_MATCHED, edges=None, orientation="zigzag", interface=MATCHED, fidelity=None, mode="slide", **ribbon):
    cont = {"grip_nm": GRIP} | ({"edges": edges} if edges else {}) | ({"fidelity": fidelity} if fidelity else {})
    d = {"name": f"edges_{edges}", "ribbon": {"length_nm": 2.5, "width_nm": b, "orientation": orientation, **ribbon},
         "loading": {"mode": mode, "end_displacement_nm": 0.08, "step_nm": 0.0025},
         "constraints": {"lateral": "fixed", "normal": "fixed"} if mode == "slide" else {},
         "continuum": cont, "output": {"fields_every": 100}}
    if interface is not None:
        d["interface"] = interface
    return scene_from_mapping(d)


def test_a_registry_offset_is_the_substrate_seen_from_there():
    """RibbonSpec.registry_nm = r: E(Q) is the offset-free model's E(Q + r) - E(r) (the elastic terms see only
    differences), with the edge term as well."""
    kw = dict(fields=("axial", "lateral", "normal"), prescribed=("axial",), interface=bulk_interface(),
              edges=bundled_edges("zigzag"))
    nodes = np.linspace(0.0, 3.0, 9)
    r = (0.001, 0.0075, -0.0004)
    m, m0 = RibbonModel(RibbonSpec(3.0, 1.0, nodes, **kw, registry_nm=r)), RibbonModel(RibbonSpec(3.0, 1.0, nodes, **kw))
    Q = np.sin(np.arange(3 * m.n_nodes).reshape(-1, 3)) * 0.02
    R = np.tile(r, (m.n_nodes, 1))
    assert m._energy_full(Q) == pytest.approx(m0._energy_full(Q + R) - m0._energy_full(R), rel=1e-10, abs=1e-12)


def test_none_reproduces_the_continuum_without_the_key(tmp_path):
    plain = runner.run(_scene(), "continuum", tmp_path / "plain", progress=False)
    none = runner.run(_scene(edges="none"), "continuum", tmp_path / "none", progress=False)
    assert none["metrics"] == plain["metrics"] and none["curve"] == plain["curve"]
    assert plain["model"]["edges"] == none["model"]["edges"] == "none"
    assert "edge-free" in plain["model"]["edges_why"]


@pytest.mark.slow
def test_fitted_softens_the_matched_zigzag_slide_by_the_fitted_amount(tmp_path):
    """The rigid rod with the fit at b = 1 nm: axial stiffness 7.52 for 9.56 N/m edge-free (edges.json's checks),
    x 0.787.  The L = 2.5 nm slide is not rigid (its stretch and grip segment add compliance): measured x 0.790."""
    checks = json.loads(EDGES_FIT.read_text())["zigzag"]["checks"]["b1_stiffness_x_N_per_m"]
    fitted_ratio = checks["model"] / checks["edge_free"]
    free = runner.run(_scene(edges="none"), "continuum", tmp_path / "none", progress=False)
    edged = runner.run(_scene(edges="fitted"), "continuum", tmp_path / "fitted", progress=False)
    k = edged["metrics"]["initial_stiffness_N_per_m"] / free["metrics"]["initial_stiffness_N_per_m"]
    assert k == pytest.approx(fitted_ratio, rel=0.01), (k, fitted_ratio)
    assert edged["model"]["edges"] == "fitted" and "edges_CC.KC-full_md (zigzag)" in edged["model"]["edges_why"]
    # it starts at its edges' rest registry, as the MD ribbon relaxes to it (lateral +7.5 pm, docs/edges/README.md)
    r = rest_registry(bundled_edges("zigzag"), InterfacePotential(bulk_interface(), 0.0), B_MATCHED)
    assert 0.006 < r[1] < 0.009 and "rest registry" in edged["model"]["why"]


def test_auto_follows_the_estimated_effect_of_the_edges():
    """b = 1 nm: fitted.  b = 8 nm: still fitted, its zigzag stiffness effect is -6.2 % (b x effect grows from 0.23 at
    1 nm to 0.49 at 8: the rest shift's own softening), above a quarter of the 5 % tolerance; none from b ~ 44 nm
    (-0.92 % at 60 nm).  The plate (fidelity = "plate", or "auto" for a slide wider than ~5.6 nm) has no edges."""
    case, word, why = ce.edges_of(_scene(edges="auto"))
    assert word == "fitted" and case.edges is not None and "exceeds" in why
    case, word, why = ce.edges_of(_scene(b=8.0, edges="auto"))
    assert word == "fitted" and "initial_stiffness -6.18 %" in why
    case, word, why = ce.edges_of(_scene(b=60.0, edges="auto", fidelity="rod"))
    assert word == "none" and case.edges is None and "within a quarter" in why
    case, word, why = ce.edges_of(_scene(b=8.0, edges="auto", fidelity="plate"))
    assert word == "none" and case.edges is None and "plate" in why


def test_the_papers_interface_stays_edge_free_whatever_the_key_says():
    for word in ("auto", "fitted"):
        case, got, why = ce.edges_of(_scene(edges=word, interface=None))
        assert got == "none" and case.edges is None and "paper's one-harmonic interface" in why


@pytest.mark.parametrize("kw,words", [
    (dict(interface=MATCHED | {"epsilon1_meV": 0.5}), ["edges = 'fitted'", "edges_CC.KC-full_md", "interface"]),
    (dict(orientation="chiral", chiral_angle_deg=45.0), ["edges = 'fitted'", "chiral", "45"]),
    (dict(b=8.0, fidelity="plate"), ["edges = 'fitted'", "plate"])])
def test_fitted_refusals_are_one_line(kw, words):
    with pytest.raises(SceneError) as exc:
        ce.check(_scene(edges="fitted", **kw))
    msg = str(exc.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_armchair_gets_its_own_fit_and_a_peel_its_own_estimate():
    _, word, why = ce.edges_of(_scene(edges="fitted", orientation="armchair"))
    assert word == "fitted" and "(armchair)" in why and "initial_stiffness -14" in why
    _, word, why = ce.edges_of(_scene(edges="auto", mode="peel"))
    assert "steady_force" in why


@pytest.mark.slow
def test_compare_defaults_to_auto_and_runs_the_edge_free_continuum_beside(tmp_path, monkeypatch):
    monkeypatch.setenv("GNRVDW_CACHE", str(tmp_path / "cache"))
    p = tmp_path / "s.toml"
    p.write_text('name = "tiny"\n[ribbon]\nlength_nm = 2.5\nwidth_nm = 1.0\norientation = "zigzag"\n[loading]\n'
                 'mode = "slide"\nend_displacement_nm = 0.05\nstep_nm = 0.0125\n[constraints]\nlateral = "fixed"\n'
                 'normal = "fixed"\n')
    out = compare(p, tmp_path / "cmp", engines=("continuum",), progress=False)
    assert out["runs"]["continuum"]["model"]["edges"] == "fitted"
    assert out["continuum_no_edges"]["reused"] is False and set(out["runs"]) == {"continuum"}
    free = json.loads((tmp_path / "cmp" / "continuum_no_edges" / "result.json").read_text())
    assert free["model"]["edges"] == "none" and free["scene"]["continuum"]["edges"] == "none"
