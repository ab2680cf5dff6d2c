"""The edge term of the rod (continuum.ribbon.edges) from the edge references of docs/edges/measure.py.

Input: the raw records of :func:`docs/edges/measure.py` (KC energies of rigid, axially periodic ribbons translated along
two lines of registries and in height, for the built and the relaxed shape; the relaxed shape's rows).  For each record
the *excess* is the MD interlayer energy minus the bulk continuum's for the same carbons: ``N_C A0 U(u_mean + t,
w_mean + t_z)``, U the bundled fit interface_CC.KC-full_md, u_mean and w_mean the ribbon's mean carbon registry and
height; per unit edge length it is that divided by 2 L.

:func:`edge_tables` gives the tables of docs/edges/README.md (excess per edge length at b = 1, 2, 4 nm; its Fourier
content along each line; the relaxed shapes; the rigid-translation stiffnesses of MD, the edge-free continuum and the
continuum with the fitted edge term).  :func:`fit_edges` fits the strips of one edge type (zigzag or armchair) to the
relaxed records of every width at once and returns the :class:`~continuum.ribbon.edges.EdgeParams` with a ``checks``
table (reference, model, rel_error), as the interface fits do.
"""

from __future__ import annotations

import json

import numpy as np
from scipy.optimize import minimize

from gnrvdw.continuum.parameters import InterfaceParams, load_parameter_file
from gnrvdw.continuum.potential import InterfacePotential, rotation, star_vectors
from gnrvdw.continuum.ribbon import RibbonModel, RibbonSpec
from gnrvdw.continuum.ribbon.edges import EdgeHarmonics, EdgeParams, EdgeStrip, energy_per_length
from gnrvdw.fitting.bundled import BUNDLED_FITS
from gnrvdw.units import EV_IN_MEV, N_per_m_from_eV_per_nm2

INTERFACE_FIT = BUNDLED_FITS / "interface_CC.KC-full_md" / "interface.toml"
#: the fitted edge energies (docs/edges/measure.py writes them): {kind: {"harmonics": {...}, "checks": {...}}}
EDGES_FIT = BUNDLED_FITS / "edges_CC.KC-full_md" / "edges.json"
KINDS = {0: "zigzag", 90: "armchair"}


def bulk_interface() -> InterfaceParams:
    return load_parameter_file(INTERFACE_FIT)[0]


def _a0_nm2(bond_nm: float) -> float:
    return 3.0 * np.sqrt(3.0) / 4.0 * bond_nm ** 2


def _points(raw: dict, rec: dict, state: str, ip: InterfaceParams) -> dict:
    """Registries (ribbon frame, from AB at the fit's z0) of every evaluation of one record, and its energies (eV)."""
    g = raw["grid"]
    sh = rec[state]["shape"]
    R = rotation(rec["angle_deg"])                   # u_paper = R u_ribbon
    mean = np.array([sh["shift_axial_nm"], sh["shift_lateral_nm"], sh["mean_height_nm"] - ip.z0_nm])
    out = {}
    lines = {"x_line": [(t, 0.0, 0.0) for t in g["x_line_nm"]], "y_line": [(0.0, t, 0.0) for t in g["y_line_nm"]],
             "stencil_x": [(t, 0.0, 0.0) for t in g["stencil_nm"]], "stencil_y": [(0.0, t, 0.0) for t in g["stencil_nm"]]}
    if "plane" in rec[state]:
        lines["plane"] = [(x, y, 0.0) for x, y in g["plane_nm"]]
    for site, (x, y) in g["height_sites_nm"].items():
        lines[f"height_{site}"] = [(x, y, dz) for dz in g["dz_nm"]]
    for name, pts in lines.items():
        t_rib = np.asarray(pts) @ R                  # R^T t_paper, row form
        E = rec[state]["heights"][name[7:]] if name.startswith("height_") else rec[state][name]
        out[name] = (mean + t_rib, np.asarray(E, float))
    return out


def excess(raw: dict, rec: dict, state: str, ip: InterfaceParams, *, sheet_corrected: bool = True) -> dict:
    """{line: (registries (n, 3), MD - bulk continuum per unit edge length (n,), meV/nm)}.

    sheet_corrected: also subtract, per carbon, the edge-free MD sheet's own difference from the bulk continuum at the
    same translation (the bulk fit's error, ~0.14 meV per atom over z0 +- 0.3 A, which grows with the area and is no
    edge effect); the sheet record of the same orientation, built at AB, on the same grid."""
    pot = InterfacePotential(ip, rec["angle_deg"])
    a0 = _a0_nm2(raw["grid"]["bond_nm"])
    area = rec["n_carbon"] * a0
    edge_length = 2.0 * rec["axial_length_nm"]
    sheet = raw[f"{KINDS[rec['angle_deg']]}_sheet"]
    sheet_pts = _points(raw, sheet, "built", ip) if sheet_corrected else None
    out = {}
    for k, (u, E) in _points(raw, rec, state, ip).items():
        ex = E - area * pot.energy(u)
        if sheet_pts is not None:
            us, Es = sheet_pts[k]
            ex = ex - rec["n_carbon"] * (Es / sheet["n_carbon"] - a0 * pot.energy(us))
        out[k] = (u, ex / edge_length * EV_IN_MEV)
    return out


def _second_derivative(E, h):
    E = np.asarray(E, float)
    return (-E[0] + 16 * E[1] - 30 * E[2] + 16 * E[3] - E[4]) / (12 * h * h)


def edge_energy_per_length(params: EdgeParams, pot: InterfacePotential, u: np.ndarray) -> np.ndarray:
    """The edge energy of both edges per unit ribbon length (eV/nm) at rigid registries u (n, 3), ribbon frame: the
    strips sum_m l_m [e_m(u + d_m) - e_m(u)], e_m = U + sigma_m Ũ, plus the harmonic energy (continuum.ribbon.edges)."""
    return energy_per_length(params, pot, u)


def row_strips(rec: dict, n_rows: int, bond_nm: float = 0.142) -> tuple[EdgeParams, np.ndarray]:
    """The measured relaxed rows of one record as strips, and the interior's offset from the mean shift (3,) nm.

    The strips: l = a row's carbons per nm x A0, d = the row's offset from the interior (the carbons beyond the n_rows
    outer rows of each edge, their mean), sigma = the row's sublattice, at the row's edge; nothing is fitted.  Relative
    to the interior, because then the rigid ribbon's energy is exactly N_C A0 U(u_interior) + the strips when every
    interior carbon moves with the interior (site energies of flat rigid layers, continuum.potential.sublattice_asymmetry).
    """
    a0 = _a0_nm2(bond_nm)
    rows = [r for r in rec["relaxed"]["shape"]["rows"] if r["index"] < n_rows]
    L = rec["axial_length_nm"]
    n_edge = sum(r["carbons_per_nm"] * L for r in rows)
    if n_edge >= rec["n_carbon"]:
        raise ValueError(f"{n_rows} rows per edge cover the whole {rec['width_nm']:g} nm ribbon")
    d = np.array([[r[f"shift_{c}_nm"] for c in ("axial", "lateral", "normal")] for r in rows])
    w = np.array([r["carbons_per_nm"] * L for r in rows])
    interior = -(w[:, None] * d).sum(axis=0) / (rec["n_carbon"] - n_edge)
    params = EdgeParams(tuple(EdgeStrip(r["side"], r["carbons_per_nm"] * a0, tuple(d[k] - interior), r["sublattice"])
                              for k, r in enumerate(rows)),
                        source=f"measured rows, {KINDS[rec['angle_deg']]} b = {rec['width_nm']:g} nm")
    return params, interior


def _fit_data(raw, recs, ip):
    """Registries (n, 3) and the sheet-corrected excess of both edges per unit length (n,), eV/nm, of the relaxed
    records: the two lines and the heights (the stiffness stencils are left for the checks)."""
    rows = []
    for rec in recs:
        for name, (u, ex) in excess(raw, rec, "relaxed", ip).items():
            if not name.startswith("stencil"):
                rows.append((u, 2.0 * ex / EV_IN_MEV))
    return np.vstack([r[0] for r in rows]), np.concatenate([r[1] for r in rows])


def _harmonic_basis(u_rib, pot, shells):
    """The columns of EdgeHarmonics' linear form at ribbon-frame points: cos, sin per star vector, s^4, s^10."""
    M = len(star_vectors(shells, pot.params.bond_nm)[0])
    cols = []
    for k in range(2 * M + 2):
        x = np.zeros(2 * M + 2)
        x[k] = 1.0
        h = EdgeHarmonics(shells, tuple(x[:M]), tuple(x[M:2 * M]), x[2 * M], x[2 * M + 1])
        cols.append(h.evaluate(u_rib @ pot.R.T, pot.params, 0)[0])
    return np.column_stack(cols), M


def fit_edges(raw: dict, angle: int, ip: InterfaceParams | None = None, shells: int = 1,
              stiffness_weight_nm2: float = 0.02, rest_weight_nm: float = 0.0) -> tuple[EdgeParams, dict]:
    """Fit the harmonic edge energy of one edge type to the relaxed records of every width at once; (EdgeParams, fit
    record with its checks table).

    Linear least squares on the sheet-corrected excess (both lines, the plane grid, the heights) and on the rigid-translation
    stiffness along x and y at the MD rest registry (the sheet-corrected MD stiffness minus the bulk's, per unit
    length), the latter weighted by ``stiffness_weight_nm2``: 0.02 nm^2 makes a 5 % stiffness error at b = 1 nm
    (~1 eV/nm^3) weigh as a 20 meV/nm profile error (the profile rms is ~8 meV/nm), so the fit does not trade the
    initial stiffness, the number the sliding scenes start from, for the profile (docs/edges/README.md: 0.005 gives
    the zigzag b = 1 nm axial stiffness +15.6 % and a 1.39 meV/nm profile residual, 0.02 +10.4 % and 1.73).
    ``rest_weight_nm`` > 0 adds the MD ribbon's equilibrium at its rest registry (the edge gradient cancels the
    bulk's there).  One shell by default: 2 and 3 shells move the rigid rod's rest registry off the measured one
    (zigzag 5.2 and 2.9 pm against 7.8) unless the rest rows pin it, and pinned they are no better at b = 1."""
    ip = ip or bulk_interface()
    pot = InterfacePotential(ip, angle)
    kind = KINDS[angle]
    recs = records(raw, kind)
    u, y = _fit_data(raw, recs, ip)
    X, M = _harmonic_basis(u, pot, shells)
    Xk, yk = _stiffness_rows(raw, recs, ip, pot, shells)
    Xg, yg = _rest_rows(raw, recs, ip, pot, shells)
    c = np.linalg.lstsq(np.vstack([X, stiffness_weight_nm2 * Xk, rest_weight_nm * Xg]),
                        np.concatenate([y, stiffness_weight_nm2 * yk, rest_weight_nm * yg]), rcond=None)[0]
    harm = EdgeHarmonics(shells, tuple(c[:M]), tuple(c[M:2 * M]), float(c[2 * M]), float(c[2 * M + 1]))
    params = EdgeParams(harmonics=harm, source=f"fitting.edges.fit_edges, {kind}, {shells} shell(s), docs/edges")
    return params, {"coefficients": c.tolist(), "residual": residuals(raw, recs, params, ip),
                    "checks": _checks(raw, recs, params, ip)}


def _stiffness_rows(raw, recs, ip, pot, shells):
    """Rows of the stiffness equations: d2 gamma / dt2 along paper x, y at the MD rest registry = the MD excess
    stiffness per unit length (eV/nm^3), the bulk fit's error taken out with the sheet as in :func:`excess`."""
    h = raw["grid"]["stencil_nm"][1] - raw["grid"]["stencil_nm"][0]
    M = len(star_vectors(shells, pot.params.bond_nm)[0])
    rows, rhs = [], []
    for rec in recs:
        ex = excess(raw, rec, "relaxed", ip)
        for name, c in (("stencil_x", 0), ("stencil_y", 1)):
            u, e = ex[name]                                 # meV per nm of edge, registries of the stencil
            rhs.append(2.0 * _second_derivative(e, h) / EV_IN_MEV)
            cols = []
            for k in range(2 * M + 2):
                x = np.zeros(2 * M + 2)
                x[k] = 1.0
                H = EdgeHarmonics(shells, tuple(x[:M]), tuple(x[M:2 * M]), x[2 * M], x[2 * M + 1]).evaluate(
                    u[2] @ pot.R.T, pot.params, 2)[2]
                cols.append(H[c, c])
            rows.append(cols)
    return np.array(rows), np.array(rhs)


def _rest_rows(raw, recs, ip, pot, shells):
    """Rows of the rest condition: the MD ribbon is in equilibrium at its relaxed registry, so there the edge energy's
    gradient (ribbon frame, per unit length) must cancel the bulk's, -N_C A0 / L grad U (eV/nm^2)."""
    M = len(star_vectors(shells, pot.params.bond_nm)[0])
    R = pot.R
    rows, rhs = [], []
    for rec in recs:
        u = excess(raw, rec, "relaxed", ip)["stencil_x"][0][2]            # the rest registry
        area = rec["n_carbon"] * _a0_nm2(raw["grid"]["bond_nm"])
        rhs.extend(-area / rec["axial_length_nm"] * pot.evaluate(u, 1)[1])
        cols = []
        for k in range(2 * M + 2):
            x = np.zeros(2 * M + 2)
            x[k] = 1.0
            g = EdgeHarmonics(shells, tuple(x[:M]), tuple(x[M:2 * M]), x[2 * M], x[2 * M + 1]).evaluate(
                u @ R.T, pot.params, 1)[1]
            cols.append(g @ R)
        rows.extend(np.array(cols).T)
    return np.array(rows), np.array(rhs)


def residuals(raw, recs, params, ip) -> dict:
    """Per width: rms of (model - measured excess) and of the measured excess, meV per nm of edge."""
    out = {}
    for rec in recs:
        pot = InterfacePotential(ip, rec["angle_deg"])
        ur, yr = _fit_data(raw, [rec], ip)
        r = edge_energy_per_length(params, pot, ur) - yr
        out[f"b{rec['width_nm']:g}"] = {"rms_meV_per_nm_edge": 0.5e3 * float(np.sqrt(np.mean(r ** 2))),
                                       "data_rms_meV_per_nm_edge": 0.5e3 * float(np.sqrt(np.mean(yr ** 2)))}
    return out


def records(raw, kind):
    """The ribbon records (not the sheet) of one edge type, by width."""
    return sorted((raw[k] for k in raw if k.startswith(kind + "_b")), key=lambda r: r["width_nm"])


def stiffnesses(raw: dict, rec: dict, ip: InterfaceParams, params: EdgeParams | None = None) -> dict:
    """Rigid-translation stiffness (N/m) along paper x and y: MD (relaxed), continuum at AB (edge-free), continuum
    with edges at the rigid rod's own rest registry (the minimum of N_C A0 U + L gamma near AB)."""
    h = raw["grid"]["stencil_nm"][1] - raw["grid"]["stencil_nm"][0]
    st = rec["relaxed"]
    L = rec["axial_length_nm"]
    area = rec["n_carbon"] * _a0_nm2(raw["grid"]["bond_nm"])
    out = {"md_x": N_per_m_from_eV_per_nm2(_second_derivative(st["stencil_x"], h)),
           "md_y": N_per_m_from_eV_per_nm2(_second_derivative(st["stencil_y"], h))}
    pot = InterfacePotential(ip, rec["angle_deg"])
    R = rotation(rec["angle_deg"])[:2, :2]

    def energy(u):
        e = area * pot.energy(u)
        if params is not None:
            e = e + L * edge_energy_per_length(params, pot, u)
        return e

    u_eq = np.zeros(3)
    if params is not None:      # the rigid rod's rest registry, searched in pm
        u_eq = minimize(lambda q_pm: 1e3 * float(np.ravel(energy(1e-3 * q_pm))[0]), np.zeros(3), method="BFGS",
                        options={"gtol": 1e-9}).x * 1e-3
    for c, name in ((0, "x"), (1, "y")):
        e_dir = np.zeros(3)
        e_dir[:2] = R.T @ np.eye(2)[c]
        Es = [energy(u_eq + t * e_dir) for t in raw["grid"]["stencil_nm"]]
        out[f"model_{name}"] = N_per_m_from_eV_per_nm2(_second_derivative(np.ravel(Es), h))
    out["model_equilibrium_shift_nm"] = u_eq.tolist()
    return out


def _checks(raw, recs, params, ip) -> dict:
    out = {}
    for rec in recs:
        b = f"b{rec['width_nm']:g}"
        s0, s1 = stiffnesses(raw, rec, ip), stiffnesses(raw, rec, ip, params)
        sh = rec["relaxed"]["shape"]
        for c in ("x", "y"):
            ref = s0[f"md_{c}"]
            out[f"{b}_stiffness_{c}_N_per_m"] = {"reference": ref, "model": s1[f"model_{c}"],
                                                 "rel_error": s1[f"model_{c}"] / ref - 1.0,
                                                 "edge_free": s0[f"model_{c}"], "edge_free_rel_error": s0[f"model_{c}"] / ref - 1.0}
        for k, c in (("axial", 0), ("lateral", 1), ("normal", 2)):
            ref = sh[f"shift_{k}_nm"] if k != "normal" else sh["mean_height_nm"] - rec["spacing_nm"]
            m = s1["model_equilibrium_shift_nm"][c]
            out[f"{b}_rest_shift_{k}_nm"] = {"reference": ref, "model": m, "rel_error": (m / ref - 1.0) if abs(ref) > 1e-4 else None}
    return out


def rod_rigid_check(raw: dict, rec: dict, ip: InterfaceParams, params: EdgeParams | None, n_nodes: int = 9) -> dict:
    """The rod itself (continuum.ribbon.model.RibbonModel, width b_eff, the record's periodic length, every node moved
    alike) against the MD record: its rigid-translation stiffness along paper x and y at its rest registry (from the
    rod's banded Hessian) and its energy profile along the x and y lines from there, relative to the MD's."""
    L, b = rec["axial_length_nm"], rec["effective_width_nm"]
    angle = rec["angle_deg"]
    spec = RibbonSpec(L, b, np.linspace(0.0, L, n_nodes), angle, ("axial", "lateral", "normal"), (), interface=ip,
                      edges=params)
    m = RibbonModel(spec)
    u_eq = np.array(stiffnesses(raw, rec, ip, params)["model_equilibrium_shift_nm"])
    R = rotation(angle)
    q_eq = m.reduce(np.tile(u_eq, (m.n_nodes, 1)))
    H = m.hessian_dense(q_eq, np.zeros(3))
    comp = np.array([m.red.reshape(-1, 3)[:, c] for c in range(3)])     # (3, n) reduced index of each node's component
    out = {}
    grid = raw["grid"]
    for c, name, line in ((0, "x", grid["x_line_nm"]), (1, "y", grid["y_line_nm"])):
        e_rib = R.T @ np.eye(3)[c]                  # the paper direction in the ribbon frame
        v = np.zeros(m.n_dofs)
        for k in range(3):
            v[comp[k]] += e_rib[k]
        out[f"stiffness_{name}_N_per_m"] = N_per_m_from_eV_per_nm2(float(v @ H @ v))
        E = np.array([m.energy(m.reduce(np.tile(u_eq + t * e_rib, (m.n_nodes, 1))), np.zeros(3)) for t in line])
        md = np.asarray(rec["relaxed"][f"{name}_line"])
        i0 = int(np.argmin(np.abs(np.asarray(line))))
        dE, dmd = E - E[i0], md - md[i0]
        out[f"profile_{name}_max_rel_error"] = float(np.abs(dE - dmd).max() / np.abs(dmd).max())
        out[f"profile_{name}_barrier_rel_error"] = float(dE.max() / dmd.max() - 1.0)
    out["md_stiffness_x_N_per_m"] = N_per_m_from_eV_per_nm2(_second_derivative(rec["relaxed"]["stencil_x"],
                                                                                 grid["stencil_nm"][1] - grid["stencil_nm"][0]))
    out["md_stiffness_y_N_per_m"] = N_per_m_from_eV_per_nm2(_second_derivative(rec["relaxed"]["stencil_y"],
                                                                                 grid["stencil_nm"][1] - grid["stencil_nm"][0]))
    return out


def bundled_edges(kind: str) -> EdgeParams:
    """The fitted edge term of 'zigzag' or 'armchair' ribbons for CC.KC-full, 16 A, taper on (:data:`EDGES_FIT`)."""
    data = json.loads(EDGES_FIT.read_text())
    if kind not in data:
        raise KeyError(f"edge kind {kind!r}: fitted {', '.join(data)}")
    h = data[kind]["harmonics"]
    return EdgeParams(harmonics=EdgeHarmonics(h["shells"], tuple(h["cos_eV_per_nm"]), tuple(h["sin_eV_per_nm"]),
                                              h["s4_eV_per_nm"], h["s10_eV_per_nm"]),
                      source=f"{EDGES_FIT.parent.name}/{EDGES_FIT.name} ({kind})")
