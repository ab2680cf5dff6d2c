"""The interface refitted to a first-principles stacking-fault (GSFE) table: energies at stackings x spacings.

A table row is one rigid bilayer: a stacking (AB, SP, Mid, AA) or a disregistry (the shift of the upper layer
along the armchair direction in units of the AB -> AB period sqrt3 x lattice constant = 3 a: AB 0, SP 1/6,
Mid 1/2, AA 2/3), an interlayer spacing, an energy and its error.  The bundled table is the diffusion Monte Carlo
(DMC) one of Krongchon et al. (fitting/data/README.md).

Energy convention.  A DMC or DFT table holds *total* energies (the layers' own binding included) divided by the
atoms of the cell; the layers are rigid and identical in every row, so their intralayer part is one constant.
The fit takes it as a free offset E_inf (the energy of the separated layers), since a table ending at 7 A has
not reached it (the model's s^4 tail carries the rest): E_interlayer = E_row - E_inf.  ``per_atom_of = 'bilayer'``
(energy per atom of the whole cell, as the DMC table) is doubled into the continuum's energy per atom of one
layer; ``'layer'`` is taken as it is.  Differences between stackings at one spacing need neither choice.

``fit_gsfe`` returns the n-shell :class:`~gnrvdw.continuum.InterfaceParams` with its covariance; ``gsfe_checks``
compares the fit with the table's own stacking differences at the tabulated spacing of lowest AB energy, and
``predictions_with_sigma`` carries the covariance into the continuum's closed forms.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gnrvdw.continuum import InterfaceParams, MaterialParams, write_parameter_file
from gnrvdw.continuum import closed_form as cf
from gnrvdw.continuum import potential as cpot

from gnrvdw.files import atomic_write_json, json_safe
from gnrvdw.units import EV_IN_MEV, NM_PER_ANGSTROM

from .errors import FitError
from .interface.checks import model_checks
from .shellfit import LandscapeData, ShellFit, fit_landscape, propagate, registry_functions

#: disregistry (fraction of the AB -> AB armchair period 3 a) of the named stackings
GSFE_STACKINGS = {"AB": 0.0, "SP": 1.0 / 6.0, "Mid": 0.5, "AA": 2.0 / 3.0}
ENERGY_UNITS_IN_MEV = {"eV": 1e3, "meV": 1.0, "Ha": 27211.386245988, "Ry": 13605.693122994}
SPACING_UNITS_IN_ANGSTROM = {"angstrom": 1.0, "nm": 10.0, "bohr": 0.529177210903}
PER_ATOM_OF = {"bilayer": 2.0, "layer": 1.0}
COLUMN_NAMES = {"stacking": ("stacking",), "disregistry": ("disregistry",), "spacing": ("spacing", "d"),
                "energy": ("energy",), "error": ("energy_err", "error", "energy_error")}
#: a disregistry given beside a stacking name must match it within this (the DMC table writes 1/6 as 0.16667)
DISREGISTRY_TOLERANCE = 1e-4
BUNDLED_DMC_TABLE = Path(__file__).resolve().parent / "data" / "qmc_dmc_bilayer.csv"
DEFAULT_GSFE_HARMONICS = 3


@dataclass(frozen=True)
class GsfeTable:
    """A stacking-fault table in the continuum's units: meV per atom of one layer, Angstrom."""

    stacking: tuple[str, ...]
    disregistry: np.ndarray
    spacing_A: np.ndarray
    energy_meV_per_atom: np.ndarray
    error_meV_per_atom: np.ndarray
    source: str = ""

    def shifts_A(self, bond_A: float) -> tuple[np.ndarray, np.ndarray]:
        """u from AB in the substrate frame: the armchair shift 3 a x disregistry goes along -y (AB -> SP -> BA)."""
        return np.zeros_like(self.disregistry), -3.0 * bond_A * self.disregistry

    def landscape_data(self, bond_A: float = 1.42) -> LandscapeData:
        ux, uy = self.shifts_A(bond_A)
        return LandscapeData(ux, uy, self.spacing_A, self.energy_meV_per_atom, self.error_meV_per_atom,
                             offset=True, bond_A=bond_A, source=self.source)

    def scaled_errors(self, factor: float) -> GsfeTable:
        """The same table with every error multiplied by ``factor``."""
        return GsfeTable(self.stacking, self.disregistry, self.spacing_A, self.energy_meV_per_atom,
                         self.error_meV_per_atom * factor, self.source)


def _column(header: list[str], what: str, path: str, required: bool = True) -> int | None:
    for name in COLUMN_NAMES[what]:
        if name in header:
            return header.index(name)
    if required:
        raise FitError(f"{path}: no {what} column; allowed names: {', '.join(COLUMN_NAMES[what])} "
                       f"(header has {', '.join(header)})")
    return None


def _number(row, col, header, path, line, positive=False) -> float:
    text = row[col].strip() if col < len(row) else ""
    try:
        v = float(text)
    except ValueError:
        raise FitError(f"{path} row {line}, column {header[col]!r}: {text!r} is not a number") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise FitError(f"{path} row {line}, column {header[col]!r}: {text!r} must be a finite number"
                       + (" > 0" if positive else ""))
    return v


def _unit(value, table: dict, key: str) -> float:
    if value not in table:
        raise FitError(f"{key} = {value!r}: allowed: {', '.join(table)}")
    return table[value]


def read_gsfe_table(path: str | Path, *, energy_unit: str = "eV", spacing_unit: str = "angstrom",
                    per_atom_of: str = "bilayer") -> GsfeTable:
    """Read a CSV with columns stacking and/or disregistry, spacing (or d), energy, energy_err (or error).

    energy_unit : eV, meV, Ha, Ry (energy and its error); spacing_unit : angstrom, nm, bohr;
    per_atom_of : 'bilayer' (energy per atom of the whole bilayer cell, doubled to per atom of one layer) or
    'layer'.  A malformed table raises FitError naming the row (1 = the first data row) and the column.
    """
    e_scale = _unit(energy_unit, ENERGY_UNITS_IN_MEV, "energy_unit") * _unit(per_atom_of, PER_ATOM_OF, "per_atom_of")
    z_scale = _unit(spacing_unit, SPACING_UNITS_IN_ANGSTROM, "spacing_unit")
    path = Path(path)
    if not path.is_file():
        raise FitError(f"GSFE table {str(path)!r} does not exist")
    with path.open(newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise FitError(f"{path}: needs a header and at least one data row")
    header = [h.strip() for h in rows[0]]
    c_st, c_dr = _column(header, "stacking", path, False), _column(header, "disregistry", path, False)
    if c_st is None and c_dr is None:
        raise FitError(f"{path}: needs a stacking or a disregistry column (header has {', '.join(header)})")
    c_z, c_e, c_err = (_column(header, w, path) for w in ("spacing", "energy", "error"))
    names, dis, z, e, err = [], [], [], [], []
    for line, row in enumerate(rows[1:], start=1):
        if len(row) != len(header):
            raise FitError(f"{path} row {line}: {len(row)} fields, the header has {len(header)}")
        name = row[c_st].strip() if c_st is not None else ""
        if c_st is not None and name not in GSFE_STACKINGS:
            raise FitError(f"{path} row {line}, column {header[c_st]!r}: {name!r} is not a stacking; "
                           f"allowed: {', '.join(GSFE_STACKINGS)}")
        d = _number(row, c_dr, header, path, line) if c_dr is not None else GSFE_STACKINGS[name]
        if c_st is not None and abs(d - GSFE_STACKINGS[name]) > DISREGISTRY_TOLERANCE:
            raise FitError(f"{path} row {line}, column {header[c_dr]!r}: {d!r} does not match stacking {name} "
                           f"(disregistry {GSFE_STACKINGS[name]:.5f})")
        names.append(name or f"d={d:g}")
        dis.append(GSFE_STACKINGS[name] if name else d)
        z.append(_number(row, c_z, header, path, line, positive=True) * z_scale)
        e.append(_number(row, c_e, header, path, line) * e_scale)
        err.append(_number(row, c_err, header, path, line, positive=True) * e_scale)
    return GsfeTable(tuple(names), np.array(dis), np.array(z), np.array(e), np.array(err), str(path))


def fit_gsfe(table: GsfeTable, harmonics: int = DEFAULT_GSFE_HARMONICS, scale_covariance: str = "auto",
             bond_A: float = 1.42) -> ShellFit:
    """Weighted least squares (weights 1/err^2) of the n-shell interface, with a free offset E_inf.

    The four stackings of the armchair line fix at most three shells (f_1..f_3 are independent there, f_4 is not:
    more shells raise FitError).  The covariance is (J^T W J)^-1, scaled by the reduced chi^2 when it exceeds 1
    (``scale_covariance='auto'``; 'never' keeps the stated errors)."""
    return fit_landscape(table.landscape_data(bond_A), harmonics, scale_covariance=scale_covariance)


def model_difference_meV(ip: InterfaceParams, disregistry: float, spacing_A: float) -> float:
    """E(stacking) - E(AB) per atom of one layer (meV) of the fitted potential at one spacing."""
    a = 10.0 * ip.bond_nm
    F = registry_functions(0.0, -3.0 * a * disregistry, ip.harmonics, a)
    amp = EV_IN_MEV * ip.cell_area_nm2 * np.atleast_1d(cpot.shell_amplitudes(NM_PER_ANGSTROM * spacing_A - ip.z0_nm, ip))
    return float(np.dot(F.ravel(), amp))


def table_differences(table: GsfeTable) -> tuple[float, dict]:
    """(spacing of lowest AB energy, {stacking: (E - E_AB, sigma)}) from the table itself (meV per atom)."""
    ab = np.flatnonzero(table.disregistry == 0.0)
    if ab.size == 0:
        raise FitError(f"{table.source}: no AB rows (disregistry 0): the stacking differences need AB")
    i0 = ab[np.argmin(table.energy_meV_per_atom[ab])]
    z = table.spacing_A[i0]
    out = {}
    for i in np.flatnonzero(np.isclose(table.spacing_A, z)):
        if table.disregistry[i] != 0.0:
            out[table.stacking[i]] = (float(table.energy_meV_per_atom[i] - table.energy_meV_per_atom[i0]),
                                      float(math.hypot(table.error_meV_per_atom[i], table.error_meV_per_atom[i0])))
    return float(z), {k: out[k] for k in out}


def gsfe_checks(table: GsfeTable, fit: ShellFit) -> dict:
    """The table's own stacking differences at its AB-minimum spacing against the fit's (with both sigmas).

    Rows ``<stacking>_minus_AB_meV_per_atom``: reference (table), reference_sigma, model, model_sigma (propagated),
    rel_error, n_sigma = |model - reference| / reference_sigma and within_error (n_sigma <= 1)."""
    z, diffs = table_differences(table)
    dis = {table.stacking[i]: table.disregistry[i] for i in range(len(table.stacking))}
    out = {}
    for name, (ref, sig) in diffs.items():
        val, msig = propagate(fit, lambda ip, d=dis[name]: model_difference_meV(ip, d, z))
        out[f"{name}_minus_AB_meV_per_atom"] = {
            "spacing_A": z, "reference": ref, "reference_sigma": sig, "model": val, "model_sigma": msig,
            "rel_error": val / ref - 1.0 if ref else math.nan, "n_sigma": abs(val - ref) / sig,
            "within_error": bool(abs(val - ref) <= sig)}
    return out


def predictions_with_sigma(fit: ShellFit, width_nm: float, material: MaterialParams = MaterialParams()) -> dict:
    """Continuum predictions of the fitted interface with their 1-sigma from the covariance (linearised).

    tau_xm (Eq 16, eV/nm^3; n shells: the largest zigzag-line traction), lambda_x (Eq 24, nm), the steady peel force
    Gamma0 b (Eq 15, eV/nm) for a ribbon of width ``width_nm``, and Gamma0 itself (eV/nm^2)."""
    preds = {"tau_xm_eV_per_nm3": cf.tau_xm_eV_per_nm3,
             "lambda_x_nm": lambda ip: cf.lambda_x_nm(ip, material),
             "steady_peel_force_eV_per_nm": lambda ip: cf.F_z_steady_eV_per_nm(width_nm, ip),
             "gamma0_eV_per_nm2": lambda ip: ip.gamma0_eV_per_nm2}
    out = {}
    for key, f in preds.items():
        v, s = propagate(fit, f)
        out[key] = {"value": v, "sigma": s}
    return out


def parameters_with_sigma(fit: ShellFit) -> dict:
    """The InterfaceParams' scalar fields with their propagated sigma, plus the fitted E_inf (meV per atom)."""
    out = {}
    for key in ("epsilon0_meV", "epsilon1_meV", "beta", "z0_nm", "curvature0_meV", "anharmonicity0_meV",
                "epsilon1_s16_meV"):
        v, s = propagate(fit, lambda ip, k=key: getattr(ip, k))
        out[key] = {"value": v, "sigma": s}
    if fit.offset:
        i = fit.names.index("E_inf_meV")
        out["E_inf_meV_per_atom"] = {"value": float(fit.theta[i]), "sigma": float(fit.sigma[i])}
    return out


def gsfe_report(table: GsfeTable, fit: ShellFit, width_nm: float = 2.0) -> dict:
    """Everything worth writing to fit.json: the fit's chi^2, parameters, checks and predictions with sigma."""
    return {"source": table.source, "points": int(table.spacing_A.size), "harmonics": fit.harmonics,
            "chi2": fit.chi2, "dof": fit.dof, "chi2_reduced": fit.chi2_reduced,
            "covariance_scaled_by_chi2_reduced": fit.covariance_scaled,
            "parameters": parameters_with_sigma(fit), "checks": gsfe_checks(table, fit),
            "model_checks": model_checks(fit.params),
            "predictions": {"width_nm": width_nm, **predictions_with_sigma(fit, width_nm)},
            "theta": dict(zip(fit.names, fit.theta.tolist())), "theta_sigma": dict(zip(fit.names, fit.sigma.tolist())),
            "max_abs_residual_over_error": float(np.max(np.abs(fit.residuals_meV) / table.error_meV_per_atom))}


def fit_gsfe_table(path: str | Path, out_dir: str | Path, harmonics=None, width_nm: float = 2.0, **units) -> dict:
    """Read a table (``units``: the keywords of :func:`read_gsfe_table`), fit it, write interface.toml and fit.json
    into ``out_dir``; returns the report with a one-line 'summary'.  harmonics None or 'auto': 3 shells."""
    n = DEFAULT_GSFE_HARMONICS if harmonics in (None, "auto") else harmonics
    table = read_gsfe_table(path, **units)
    fit = fit_gsfe(table, n)
    report = json_safe(gsfe_report(table, fit, width_nm))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_parameter_file(out / "interface.toml", interface=fit.params,
                         comment=f"gnrvdw fit interface --gsfe {path}\n{n} shells, weighted least squares over "
                                 f"{table.spacing_A.size} rows, reduced chi^2 {fit.chi2_reduced:.3g}")
    atomic_write_json(out / "fit.json", report)
    c = report["checks"]
    report["summary"] = (f"{n} shells; chi2/dof {fit.chi2_reduced:.3g}; " + "; ".join(
        f"{k.split('_')[0]}-AB {v['model']:.3f} +- {v['model_sigma']:.3f} (table {v['reference']:.3f} +- "
        f"{v['reference_sigma']:.3f}) meV/atom" for k, v in c.items()))
    return report
