"""A run's start as a plain LAMMPS input: in.lammps, which ``lmp -in in.lammps`` (or ``lammps.lammps().file``) runs
in the simulation's folder, beside the data file.

The deck repeats the run's setup (the data file, the pair styles and coefficients, the groups, the substrate's
freeze, the neighbour lists) and then minimises with LAMMPS CG (norm max, the run's line search, force tolerances
and iteration limits) the start state and the first load step: the relaxation with the grip free, the lift (if
any), the minimisation under the load phase's fixes, the grip moved by the first step.  It keeps in variables,
and prints, the relaxed start's energy (the run's reference energy), the loaded start's and the first step's grip
potential force (eV/A; the grip applies minus it).  The run itself may take those minimisations with the Newton
minimiser, extra grip-force rounds or a FIRE fallback: the deck's states agree with the run's within the
minimiser's tolerance, not to the bit.
"""

from __future__ import annotations

from gnrvdw.units import ANGSTROM_PER_NM, EV_PER_ANGSTROM_IN_NN

from ..errors import AtomisticSetupError
from .phases import phase_fixes


def _minimize(ftol_eV_per_A: float, max_iterations: int, max_evaluations: int) -> str:
    # the command of LammpsSession.minimize
    return f"minimize 0.0 {ftol_eV_per_A:.6g} {int(max_iterations)} {int(max_evaluations)}"


def input_deck(run) -> str:
    """The deck of run (a QuasiStaticRun, before or after its start) as text; AtomisticSetupError with a
    substrate field (a Python callback that plain LAMMPS cannot run)."""
    sim, ld, m = run.sim, run.loading, run.minimiser
    if sim.setup_commands is None:
        raise AtomisticSetupError("a run with a substrate field has no plain LAMMPS input (the field is a Python "
                                  "callback)")

    def minimize(k: int | None) -> list[str]:
        """The minimisation of step k (0 the start) with the run's tolerance there (None: without the start
        tolerance, the lift), then the grip-force rule's rounds (QuasiStaticRun._minimise): while the free atoms'
        net residual force along the controlled direction exceeds net_ftol_nN, minimise on with ftol / 4, / 16,
        ... (at most 4 rounds)."""
        ftol = m.ftol_eV_per_A
        if k is not None:
            with run._start_tolerance(k):
                ftol = run.minimiser.ftol_eV_per_A
        out = [_minimize(ftol, m.max_iterations, m.max_evaluations)]
        if m.net_ftol_nN is not None:
            net = f"abs(fcm(free,{'xyz'[run.axis]}))"
            out += [f'if "$({net}) > {m.net_ftol_nN / EV_PER_ANGSTROM_IN_NN:.6g} && $(fmax) <= {ftol:.6g}" then '
                    f'"{_minimize(ftol / 4 ** r, m.max_iterations, m.max_evaluations)}"' for r in range(1, 5)]
        return out

    def phase(name: str, before: list[str]) -> list[str]:
        return [f"unfix {c.split()[1]}" for c in before] + phase_fixes(ld, name)

    out = ["# gnrvdw: the start and the first load step of a quasi-static run, minimised by LAMMPS CG",
           "# (atomistic.quasistatic.deck); run in this folder: lmp -in in.lammps", "",
           *sim.setup_commands, "", "min_style cg",
           f"min_modify norm max line {m.line_search}", "", "# step 0: the relaxation, grip and ribbon free"]
    fixes = phase_fixes(ld, "relax")
    out += [*fixes, *minimize(0), "variable start_energy_eV equal $(pe:%.12g)",
            'print "gnrvdw start_energy_eV ${start_energy_eV}"']
    if ld.lift_nm:
        out += ["", f"# the lift to {ld.lift_nm:g} nm, every grip component held"]
        out += phase("lift", fixes)
        fixes = phase_fixes(ld, "lift")
        for k in range(1, ld.n_lift_steps + 1):
            dz = min(k * ld.step_nm, ld.lift_nm) - min((k - 1) * ld.step_nm, ld.lift_nm)
            out += [f"displace_atoms grip move 0 0 {dz * ANGSTROM_PER_NM:.10f} units box", *minimize(None)]
    out += ["", "# the start under the load phase's grip conditions and the scene constraints"]
    out += phase("load", fixes)
    out += [*minimize(0), "variable loaded_start_energy_eV equal $(pe:%.12g)",
            'print "gnrvdw loaded_start_energy_eV ${loaded_start_energy_eV}"']
    move = [0.0, 0.0, 0.0]
    move[run.axis] = ld.displacement_nm(1) * ANGSTROM_PER_NM
    out += ["", f"# step 1: the grip moved {ld.displacement_nm(1):g} nm {ld.controlled}",
            f"displace_atoms grip move {move[0]:.10f} {move[1]:.10f} {move[2]:.10f} units box", *minimize(1)]
    out += [f"variable first_step_grip_{c} equal $(f_gsum[{i + 1}]:%.12g)" for i, c in enumerate("xyz")]
    out += [f"variable first_step_free_net_{c} equal $(fcm(free,{c}):%.12g)" for c in "xyz"]
    out += ['print "gnrvdw first_step_grip_potential_force_eV_per_A ${first_step_grip_x} ${first_step_grip_y} '
            '${first_step_grip_z}"']
    return "\n".join(out) + "\n"
