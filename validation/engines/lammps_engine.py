"""The LAMMPS (atomistic) engine adapter: scene -> ASE geometry -> quasi-static LAMMPS run -> recorder.

``[atomistic]`` scene table (every key optional; defaults in ``validation.scene.ATOMISTIC_DEFAULTS``):

  intralayer        "rebo" | "airebo" | "tersoff"     potential inside the ribbon
  intralayer_file   ""  (the style's default: CH.rebo, CH.airebo, BNC.tersoff) or a file name/path
  interlayer_file   "CC.KC-full" (or "CH_taper.KC", "CH.KC", a file name or path)   kolmogorov/crespi/full
  hydrogen_interlayer false   whether edge H atoms take part in KC (needs a file with C-H rows); off, they only
                    passivate the edges -- KC's C-H repulsion acts only along the normals, so a tilted edge H
                    falls into the substrate (see atomistic.quasistatic.interactions.Interactions.hydrogen_interlayer)
  cutoff_nm         1.6      KC cutoff
  substrate         "atoms" (default): the rigid substrate's atoms, KC between the layers | "dc": no substrate
                    atoms, the ribbon's carbons in the analytic field of the flat rigid sheet (atomistic-dc:
                    atomistic.substrate_field, its numbers from fitting.dc for the same KC file, cutoff and taper,
                    cached like the fits); exact for a flat ribbon, it ignores the ribbon's normals in KC's
                    repulsion beyond first order in their tilt; one MPI rank, no hydrogen_interlayer
  dc_normals        true     with substrate = "dc": KC's dependence on the ribbon's normals to first order in their
                             tilt (atomistic.substrate_field.LammpsField); false: the field of a flat ribbon only
  taper             true     KC Tap(r) smoothing (see atomistic.quasistatic.interactions.Interactions: off, CG
                             stalls near 1e-3 eV/A and runs are not reproducible; on, the adhesion
                             is ~15 % weaker than untapered KC at 1.6 nm)
  edges             "hydrogen" (default) | "bare": bare REBO edges carry a large edge stress that stretches a
                    1 nm ribbon by ~1.9 % along its axis as it relaxes (hydrogen edges: < 0.1 %), which makes a
                    20 nm ribbon incommensurate with the substrate (misfit > one lattice period) and nearly
                    superlubric -- not the scene the continuum model describes (the paper ignores edge effects)
  grip_nm           0.5      ribbon atoms within this of the pulled end form the grip
  spacing_nm        0.0      initial ribbon-substrate spacing; 0 = the KC minimum for these options
  min_style         "newton" (atomistic.newton: L-BFGS preconditioned by a finite-difference stiffness, LAMMPS
                    evaluating; its state is in the checkpoint) | "cg" | "fire" | "sd" (LAMMPS's own);
                    min_fallback "fire" | "cg" | "sd" | "none"
  slip_min_style    "newton" | "cg"   under min_style "newton", who takes the steps at a slip (the redo of a
                    slipped step and the step after it, from the plain start): Newton, or CG as a fixed-step run
  ftol_eV_per_nm    0.01     largest force left on any atom (LAMMPS ftol, norm max, etol = 0)
  max_iterations    20000;   max_evaluations 200000
  dump_every        1        ribbon dump frame every k load steps (dump.lammpstrj)
  restart_every     10       checkpoint every N load steps (--resume loses at most N)
  slip_threshold_eV 0.01     a step releasing more energy than this is a slip
  substrate_margin_nm 0.2    substrate beyond footprint + cutoff + travel
  bin_nm            0.0      field bin length along the axis; 0 = one lattice period
  max_step_nm       0.05     largest load step (a bigger rigid grip jump breaks REBO bonds)
  line_search       "quadratic" | "backtrack" | "forcezero"   CG's line search
  net_ftol_nN       0.002    grip-force rule: minimise until the free atoms' net residual force along the
                             controlled direction is below (0: off)
  predictor         "quadratic" | "secant" | "none"   start of each step (atomistic.quasistatic.driver.QuasiStaticRun)
  adaptive_steps    false    steps of 1, 2, 4, ... scene steps where the curve is smooth (QuasiStaticRun.advance)
  adaptive_max_step_nm 0.02; adaptive_force_tol_nN 0.2
  start_steps       6        the first load steps are start_step_nm long and minimised to start_ftol_eV_per_nm:
  start_step_nm     0.0025   the initial stiffness is the tangent at the start of a convex curve, read from its
  start_ftol_eV_per_nm 0.001 first <= 6 points (validation.metrics); start_steps 0 or start_step_nm 0 keep
                             step_nm, start_ftol_eV_per_nm 0 keeps ftol_eV_per_nm (the relaxation uses it too)
  saddle_exit       false    (min_style "newton") check each accepted state's lowest stiffness mode and leave a
                             saddle along it, as the continuum does (a mirror-symmetric start climbs past its
                             bifurcation otherwise: the unconstrained armchair slide)

``ENGINE``'s sessions (``validation.runner``) drive ``atomistic.quasistatic.driver.QuasiStaticRun`` step by step; the
dump ``dump.lammpstrj`` gets a frame every ``dump_every`` steps.  Only MPI rank 0 writes (the runner's
``writer``); LAMMPS itself writes its dump on rank 0.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from ase import Atoms
from ase.io import write as write_structure

from gnrvdw.atomistic import analysis
from gnrvdw.atomistic.builder import KC_AB_SPACINGS_NM, write_groups, write_lammps_data
from gnrvdw.atomistic.errors import AtomisticSetupError
from gnrvdw.atomistic.lammps_loader import lammps_module
from gnrvdw.atomistic.quasistatic.driver import QuasiStaticRun
from gnrvdw.atomistic.quasistatic.interactions import Interactions
from gnrvdw.atomistic.quasistatic.options import AdaptiveSteps, Loading, Minimiser
from gnrvdw.atomistic.quasistatic.simulation import RibbonSimulation
from gnrvdw.atomistic.quasistatic.spacing import kc_equilibrium_spacing_nm
from gnrvdw.atomistic.structure import build as build_atoms, system_from_atoms
from gnrvdw.atomistic.substrate_field import SubstrateField, for_system, without_substrate
from gnrvdw.continuum.loading import mode
from gnrvdw.units import ANGSTROM_PER_NM as NM, EV_PER_ANGSTROM_IN_NN as EV_PER_A_IN_NN

from ..fit_cache import fitted_substrate_field
from ..recorder import StepFields
from ..scene import SceneError, atomistic_options
from .protocol import Step

DUMP = "dump.lammpstrj"


def parse_options(table: dict) -> dict:
    """The [atomistic] table with defaults filled (``validation.scene.atomistic_options``)."""
    return atomistic_options(table)


def _interactions(opts: dict) -> Interactions:
    return Interactions(intralayer=opts["intralayer"], interlayer_file=opts["interlayer_file"],
                        hydrogen_interlayer=opts["hydrogen_interlayer"],
                        cutoff_nm=opts["cutoff_nm"], taper=opts["taper"],
                        intralayer_file=opts["intralayer_file"] or None)


def _minimiser(opts: dict) -> Minimiser:
    fb = None if opts["min_fallback"] == "none" else opts["min_fallback"]
    return Minimiser(style=opts["min_style"], ftol_eV_per_nm=opts["ftol_eV_per_nm"],
                     max_iterations=opts["max_iterations"], max_evaluations=opts["max_evaluations"], fallback=fb,
                     line_search=opts["line_search"], net_ftol_nN=opts["net_ftol_nN"] or None,
                     slip_style=opts["slip_min_style"])


def _adaptive(opts: dict) -> AdaptiveSteps | None:
    if not opts["adaptive_steps"]:
        return None
    return AdaptiveSteps(max_step_nm=opts["adaptive_max_step_nm"], force_tol_nN=opts["adaptive_force_tol_nN"])


def _loading(scene) -> Loading:
    """The scene's loading mode (continuum.loading's table) as the atomistic engine's explicit grip control."""
    ld, c, opts = scene.loading, scene.constraints, scene.atomistic
    m = mode(ld.mode)
    return Loading(controlled=m.controlled, prescribed=m.prescribed, end_displacement_nm=ld.end_displacement_nm,
                   step_nm=ld.step_nm, lift_nm=(ld.lift_nm or 0.0) if m.lift_phase else 0.0,
                   lateral=c.lateral, normal=c.normal,
                   start_steps=opts["start_steps"], start_step_nm=opts["start_step_nm"])


def _travel_nm(scene) -> tuple[float, float, float]:
    """Planned travel (axial, lateral, normal): sets the substrate's extent and the LAMMPS box."""
    ld = scene.loading
    lat = 0.0 if scene.constraints.lateral == "fixed" else 0.3
    if mode(ld.mode).controlled == "normal":
        # the peeled strand rises over the ribbon's own footprint: no extra substrate along the axis
        return (0.0, lat, ld.end_displacement_nm)
    return (ld.end_displacement_nm + 0.1, lat, (ld.lift_nm or 0.0) + 0.5)


def _spacing_nm(opts: dict) -> float:
    if opts["spacing_nm"] > 0:
        return opts["spacing_nm"]
    key = (opts["interlayer_file"], float(opts["cutoff_nm"]), bool(opts["taper"]))
    if key in KC_AB_SPACINGS_NM:
        return KC_AB_SPACINGS_NM[key]      # precomputed (a test recomputes it), saves a LAMMPS scan per run
    inter = _interactions(opts)
    kc = str(inter.files()[1])
    return kc_equilibrium_spacing_nm(kc, float(opts["cutoff_nm"]), bool(opts["taper"]))


def check(scene) -> None:
    """The atomistic engine's own limits (SceneError), before anything runs."""
    opts = scene.atomistic
    if scene.loading.step_nm > opts["max_step_nm"]:
        raise SceneError(f"[loading] step_nm = {scene.loading.step_nm!r}: the atomistic engine needs "
                         f"<= [atomistic] max_step_nm = {opts['max_step_nm']!r} (a larger rigid grip jump breaks bonds)")
    if opts["substrate"] == "dc" and opts["hydrogen_interlayer"]:
        raise SceneError("[atomistic] substrate = 'dc' acts on the ribbon's carbons only: it needs "
                         "hydrogen_interlayer = false")
    if opts["saddle_exit"] and opts["min_style"] != "newton":
        raise SceneError(f"[atomistic] saddle_exit = true needs min_style = 'newton' (not {opts['min_style']!r}): "
                         "the lowest-mode search is preconditioned by its stiffness matrix")
    if opts["adaptive_steps"] and opts["adaptive_max_step_nm"] > opts["max_step_nm"]:
        raise SceneError(f"[atomistic] adaptive_max_step_nm = {opts['adaptive_max_step_nm']!r}: must be "
                         f"<= max_step_nm = {opts['max_step_nm']!r}")


def _resolved(scene) -> dict:
    """scene.atomistic with potential files given as relative paths resolved against the scene's folder."""
    opts = dict(scene.atomistic)
    base = Path(scene.source_path).parent if scene.source_path else None
    for key in ("intralayer_file", "interlayer_file"):
        name = opts[key]
        if name and base is not None and not Path(name).is_absolute() and (base / name).is_file():
            opts[key] = str(base / name)
    return opts


def builder_spec(scene, opts: dict) -> dict:
    """The scene as the keywords of ``atomistic.structure.build`` (opts: its resolved [atomistic] table)."""
    r = scene.ribbon
    spec = {"angle_deg": r.angle_deg, "spacing_nm": _spacing_nm(opts), "grip_nm": opts["grip_nm"],
            "cutoff_nm": opts["cutoff_nm"], "travel_nm": _travel_nm(scene), "margin_nm": opts["substrate_margin_nm"]}
    if r.atoms is not None:
        return {**spec, "structure": r.atoms}       # length, width and edges are the structure's
    return {**spec, "length_nm": r.length_nm, "width_nm": r.width_nm, "edges": opts["edges"]}


def _edges(scene, opts: dict) -> str:
    atoms = scene.ribbon.atoms
    if atoms is None:
        return opts["edges"]
    return "hydrogen" if "H" in atoms.get_chemical_symbols() else "bare"


def atoms_for(scene, opts: dict | None = None) -> Atoms:
    """The ribbon on its substrate of a scene as an ase.Atoms (paper frame, Angstrom; the arrays and info of
    ``atomistic.structure``); opts: its resolved [atomistic] table, if at hand."""
    opts = _resolved(scene) if opts is None else opts
    try:
        inter = _interactions(opts)
        inter.pair_commands(_edges(scene, opts) == "hydrogen")     # file and element checks before building
        return build_atoms(builder_spec(scene, opts))
    except AtomisticSetupError as exc:
        raise SceneError(f"[atomistic] {exc}") from None


def system_for(scene, opts: dict | None = None):
    """The ribbon-on-substrate System of a scene (paper frame): :func:`atoms_for`'s Atoms, converted."""
    return system_from_atoms(atoms_for(scene, opts))


def ribbon_record(system) -> dict:
    """The built ribbon as a matched continuum run needs it (docs/scene.md, "The built ribbon")."""
    i = system.info
    return {"start_stacking": system.registry, "n_carbon": int((system.ribbon & (system.symbols == "C")).sum()),
            "nominal_length_nm": system.length_nm, "nominal_width_nm": system.width_nm,
            "axial_extent_nm": i["extent_s_nm"], "axial_spacing_nm": i["axial_spacing_nm"],
            "built_length_nm": i["built_length_nm"], "effective_width_nm": i["effective_width_nm"]}


def build(scene, out_dir) -> dict:
    """``gnrvdw build``: out_dir/structure.extxyz (paper frame), structure.data (ribbon frame), groups.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atoms = atoms_for(scene)
    write_structure(out / "structure.extxyz", atoms, format="extxyz")
    system = system_from_atoms(atoms)
    write_lammps_data(system, out / "structure.data")
    write_groups(system, out / "groups.json")
    return system.summary()


def resume_key(scene) -> dict:
    """What a resumed run must share with the run it continues: the scene but its name, its output cadence and
    the other engine's table."""
    d = scene.to_dict()
    for k in ("output", "name", "continuum"):
        d.pop(k, None)
    d["atomistic"] = {k: v for k, v in d["atomistic"].items() if k not in ("dump_every", "restart_every")}
    return d


def checkpoint_every(scene) -> int:
    return scene.atomistic["restart_every"]


def _fields(ref_c, x_c, bin_nm):
    f = analysis.binned_fields(ref_c, x_c, bin_nm)
    return StepFields(f.s_nm, f.u_nm, f.axial_strain)


def _substrate_field(opts: dict, system):
    """(the SubstrateField in the run's ribbon frame, where its numbers came from) for substrate = 'dc'."""
    kc = _interactions(opts).files()[1]
    mapping, source = fitted_substrate_field(kc, float(opts["cutoff_nm"]), bool(opts["taper"]))
    if not opts["dc_normals"]:
        mapping = {k: v for k, v in mapping.items() if k != "tilt_eV"}
    return for_system(SubstrateField.from_mapping(mapping), system.angle_deg, system.bond_nm), source


def open_session(scene, workdir: Path, *, writer: bool = True) -> "Session":
    return Session(scene, Path(workdir), writer)


class Session:
    """One LAMMPS run of a scene (the runner's engine session; see ``validation.runner``)."""

    def __init__(self, scene, workdir: Path, writer: bool):
        self.t_start = time.perf_counter()
        self.scene = scene
        opts = self.opts = _resolved(scene)
        system = self.system = system_for(scene, opts)
        try:
            inter, mini, self.loading = _interactions(opts), _minimiser(opts), _loading(scene)
        except AtomisticSetupError as exc:
            raise SceneError(f"[atomistic] {exc}") from None
        field = None
        self.field_source = None
        if opts["substrate"] == "dc":
            field, self.field_source = _substrate_field(opts, system)
            system = self.system = without_substrate(system)
        try:
            self.sim = RibbonSimulation(system, inter, workdir=workdir / "lammps", substrate_field=field)
        except AtomisticSetupError as exc:
            raise SceneError(f"[atomistic] {exc}") from None
        self.writer = bool(writer) and self.sim.writer
        self.built_A = self.sim.positions_A()          # the built lattice (collective gather: every rank)
        try:
            self.qs = QuasiStaticRun(self.sim, self.loading, mini, slip_threshold_eV=opts["slip_threshold_eV"],
                                     start_ftol_eV_per_nm=opts["start_ftol_eV_per_nm"] or None,
                                     predictor=opts["predictor"], adaptive=_adaptive(opts),
                                     saddle_exit=opts["saddle_exit"])
        except AtomisticSetupError as exc:
            self.sim.close()
            raise SceneError(f"[atomistic] {exc}") from None
        self.bin_nm = opts["bin_nm"] or analysis.lattice_period_nm(system.angle_deg, system.bond_nm)
        self.carbon = system.symbols[self.sim.ribbon_idx] == "C"
        self.dump = workdir / DUMP
        self.prev_x = None
        self.started = False
        self.ribbon_atom_steps, self.min_wall, self.max_net = 0, 0.0, 0.0

    def start(self, wants):
        if self.writer:
            self.dump.unlink(missing_ok=True)
        self.started = True
        self.qs.start_files(self.sim.workdir)      # in.lammps and log.lammps (collective: the log is LAMMPS's)
        return self._step(self.qs.relax(), 0, wants, 1)

    def advance(self, wants):
        g0 = self.qs.grid_index
        res = self.qs.advance()
        return self._step(res, None, wants, max(self.qs.grid_index - g0, 1))

    @property
    def finished(self) -> bool:
        return self.started and self.qs.finished

    def progress(self):
        return (self.qs.grid_index + (1 if self.started else 0)), self.loading.n_steps + 1, "step"

    def state(self) -> dict:
        return self.qs.state()

    def restore(self, state: dict, n_steps: int) -> None:
        self.qs.restore(state)
        self.prev_x = np.asarray(state["positions_A"])
        self.started = True
        if self.writer:
            analysis.truncate_dump(self.dump, n_steps)

    def after_record(self, out_dir: Path, k: int, st) -> None:
        if k % self.opts["dump_every"] == 0 or self.qs.finished:
            self.sim.write_dump(self.dump, k)       # collective: every rank calls it, LAMMPS writes on rank 0

    def _step(self, res, k, wants, grid_steps):
        k = res.step if k is None else k
        ref_c = self.qs.ref_A[self.sim.ribbon_idx][self.carbon]
        x = res.positions_A
        fields = _fields(ref_c, x[self.carbon], self.bin_nm) if wants(k, res.slip) else None
        pre = (_fields(ref_c, self.prev_x[self.carbon], self.bin_nm)
               if (res.slip and self.prev_x is not None) else None)
        self.prev_x = x
        self.ribbon_atom_steps += len(self.sim.ribbon_idx) * grid_steps
        self.min_wall += res.wall_s
        self.max_net = max(self.max_net, float(np.linalg.norm(res.net_force_free_eV_per_A)) * EV_PER_A_IN_NN)
        return Step(end_displacement_nm=res.end_displacement_nm, force_nN=res.force_nN, end_nm=res.end_nm,
                    tail_nm=res.tail_nm, energy_eV=res.energy_eV, stable=res.converged, slip=res.slip,
                    released_eV=res.released_eV, iterations=res.iterations, force_calls=res.force_calls,
                    fields=fields, pre_slip_fields=pre)

    def finish(self, recorder):
        sim, system, opts, loading, qs = self.sim, self.system, self.opts, self.loading, self.qs
        grip_conditions = ("controlled " + loading.controlled + "; held: " + ", ".join(loading.prescribed)
                           + ("" if len(loading.prescribed) == 3 else "; free (rigid, fix aveforce): "
                              + ", ".join(c for c in ("axial", "lateral", "normal") if c not in loading.prescribed))
                           + (f"; lifted to {loading.lift_nm:g} nm (all held) first" if loading.lift_nm else ""))
        dc = opts["substrate"] == "dc"
        model = {
            "fidelity": ("atomistic-dc: REBO-family ribbon in the analytic field of a flat rigid graphene sheet "
                         "(Kolmogorov-Crespi summed over the sheet, Fourier series"
                         + ("; the ribbon's normals to first order in their tilt" if opts["dc_normals"] else
                            "; the ribbon's normals taken along z")
                         + "), quasi-static energy minimisation per load step" if dc else
                         "atomistic: REBO-family ribbon on a rigid graphene substrate, Kolmogorov-Crespi between "
                         "the layers, quasi-static energy minimisation per load step"),
            "fields": ["s_nm", "u_nm", "axial_strain"],
            "dofs": int(3 * len(sim.ribbon_idx)),
            "mesh_nm": float(self.bin_nm),
            "why": "the atomistic reference the continuum model is checked against",
            "lammps_version": int(sim.lmp.version()), "lammps_module": getattr(lammps_module(), "__version__", ""),
            "nprocs": sim.nprocs,
            "atoms": system.summary(),
            "ribbon": ribbon_record(system),
            "potentials": {"intralayer": opts["intralayer"], "intralayer_file": str(sim.interactions.files()[0].name),
                           "interlayer_file": str(sim.interactions.files()[1].name), "cutoff_nm": opts["cutoff_nm"],
                           "taper": opts["taper"], "edges": system.edges,
                           "hydrogen_interlayer": opts["hydrogen_interlayer"], "substrate": opts["substrate"],
                           **({"substrate_field": {"source": self.field_source, "shells": sim.field.field.n_shells,
                                                   "vectors": int(len(sim.field.field.g_per_A)),
                                                   "normals_first_order": bool(sim.field.normals),
                                                   "callbacks": sim.field.calls}} if dc else {})},
            "minimiser": {**qs.describe(), "max_net_residual_force_nN": self.max_net},
            "start": {"steps": loading.start_steps, "step_nm": loading.displacement_nm(1),
                      "energy_eV": qs.energy_ref_eV,       # the relaxed start's potential energy (in.lammps)
                      "ftol_eV_per_nm": opts["start_ftol_eV_per_nm"] or opts["ftol_eV_per_nm"],
                      "why": "the initial stiffness is the tangent of a convex curve at zero displacement",
                      **self._start_registry()},
            "grip": {"grip_nm": opts["grip_nm"], "grip_atoms": int(system.grip.sum()),
                     "grip_carbons": int((system.grip & (system.symbols == "C")).sum()),
                     "grip_length_nm": system.info["grip_length_nm"], "conditions": grip_conditions},
            "dump": DUMP, "dump_every": opts["dump_every"], "restart_every": opts["restart_every"],
            "ribbon_atom_steps_per_s": float(self.ribbon_atom_steps / self.min_wall) if self.min_wall > 0 else None,
            "force_calls": int(sum(recorder.curve().get("force_calls") or [])),
            "engine_wall_s": float(time.perf_counter() - self.t_start),
        }
        return model, {}

    def _start_registry(self) -> dict:
        """Where the relaxed start sits against the built lattice, and what that does to the interface: the
        carbons' mean relaxation (ribbon frame: axial, lateral, normal) and the rigid-translation stiffness along
        the axis of the built and of the relaxed ribbon.  The ribbon's edges relax it off the ideal registry
        (an edge-free continuum has no such offset), and a sharp AB well (full KC) feels picometres: the 1 nm
        zigzag ribbon sits 7.2 pm sideways, which halves that stiffness (docs/compare.md).  Not for a periodic
        box (its gathered coordinates are wrapped)."""
        sim, qs = self.sim, self.qs
        if sim.system.periodic_nm is not None or qs.ref_A is None:
            return {}
        c = sim.ribbon_idx[self.carbon]
        offset = (qs.ref_A[c] - self.built_A[c]).mean(axis=0) / NM
        return {"registry_offset_nm": [float(v) for v in offset],
                "rigid_axial_stiffness_N_per_m": {"built": sim.rigid_translation_stiffness_N_per_m(self.built_A),
                                                  "relaxed": sim.rigid_translation_stiffness_N_per_m(qs.ref_A)}}

    def close(self) -> None:
        # ranks other than 0 wait here until rank 0 has written the result: a rank that left early ended the
        # job under mpirun before rank 0 wrote curve.png and printed its summary line
        self.sim.barrier()
        self.sim.close()
