"""The ``gnrvdw`` console script.

Subcommands: ``report`` (the main job), ``analytic``, ``plot``, ``run``, ``compare``, ``build``,
``fit interface``, ``fit elastic``.  Bad input exits with status 2 and one line on stderr; a run
that fails part-way exits with status 1 and keeps every finished step.
"""

from __future__ import annotations

import argparse
import json
import os
import stat
import sys
from pathlib import Path

from gnrvdw.continuum import InterfaceParams, MaterialParams, ParameterError, load_parameter_file
from gnrvdw.files import DEVICE_ERRNOS

from .analytic import as_json, as_table, quantities

# Each subcommand imports what it runs, inside it: `gnrvdw analytic` and `--help` start in 0.3 s, where importing
# every engine, LAMMPS, ASE, MDAnalysis and matplotlib up front took 1.6 s (measured).  The house's circle check
# (tests/test_house.py, grimp) reads these imports too, so they hide no circle.

EXIT_USAGE = 2
EXIT_RUN = 1


class UsageError(ValueError):
    """Bad command-line input."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        raise UsageError(f"{self.prog}: {message}")


def _positive_float(name):
    def conv(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a number") from None
        if not value > 0 or value == float("inf"):
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a positive number")
        return value
    return conv


def _params(path: str | None) -> tuple[InterfaceParams, MaterialParams, bool]:
    """Parameters from --params (missing tables keep the defaults); the flag says 'all defaults'."""
    if path is None:
        return InterfaceParams(), MaterialParams(), True
    ip, mp = load_parameter_file(path)
    ip, mp = ip or InterfaceParams(), mp or MaterialParams()
    return ip, mp, ip == InterfaceParams() and mp == MaterialParams()


def cmd_analytic(args) -> int:
    ip, mp, defaults = _params(args.params)
    qs = quantities(args.width_nm, args.length_nm, ip, mp)
    if args.json:
        print(json.dumps(as_json(qs, args.width_nm, args.length_nm), indent=1))
    else:
        print(as_table(qs, args.width_nm, args.length_nm, defaults))
    return 0


def cmd_plot(args) -> int:
    from . import plots  # noqa: PLC0415 - loaded by the subcommand that runs it
    ip, _, _ = _params(args.params)
    out = Path(args.out)
    if args.out.endswith(("/", os.sep)) or out.is_dir():
        raise UsageError(f"--out {args.out!r} names a folder; give a .png file")
    if not out.parent.is_dir():
        raise UsageError(f"--out {args.out!r}: directory {str(out.parent)!r} does not exist")
    {"tractions": plots.plot_tractions, "landscape": plots.plot_landscape}[args.what](out, ip)
    print(f"wrote {out}")
    return 0


def _check_out_dir(out: str) -> None:
    """--out must be a folder we can write (an existing one, or one we can create); '' is no folder (not the
    current one)."""
    if out == "":
        raise UsageError("--out '': name the output folder")
    path = probe = Path(out)
    while True:     # the folder, or the nearest of its parents that exists
        try:
            st = os.stat(probe)
            break
        except FileNotFoundError:
            if os.path.islink(probe):
                raise UsageError(f"--out {out!r}: {str(probe)!r} is a symlink to {os.readlink(probe)!r}, which does "
                                 "not exist") from None
            probe = probe.parent
        except OSError as exc:      # a name too long, a symlink loop, a file where a folder should be
            raise UsageError(f"--out {out!r}: {exc.strerror}") from None
    if not stat.S_ISDIR(st.st_mode):
        what = "a file" if stat.S_ISREG(st.st_mode) else "a FIFO, a device or a socket"
        where = "" if probe == path else f": {str(probe)!r}"
        raise UsageError(f"--out {out!r}{where} is {what}, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"--out {out!r}: {str(probe)!r} is not writable")


def cmd_run(args) -> int:
    from . import api  # noqa: PLC0415 - loaded by the subcommand that runs it
    from .scene import load_scene  # noqa: PLC0415 - loaded by the subcommand that runs it
    scene = load_scene(args.scene)
    _check_out_dir(args.out)
    result = api.run(scene, args.engine, args.out, resume=args.resume, progress=not args.no_progress,
                     max_memory_gb=args.max_memory_gb, max_time_h=args.max_time_h)
    if api.mpi_rank() == 0:
        k, u = result.initial_stiffness_N_per_m, result.initial_stiffness_uncertainty_N_per_m
        stiffness = "none" if k is None else f"{k:.6g}" + ("" if u is None else f" +- {u:.2g}")
        print(f"{scene.name}: {args.engine} ({result.model.get('fidelity', '')}), {len(result.end_displacement_nm)} "
              f"steps in {result.wall_s:.2f} s; peak {result.peak_force_nN:.4g} nN, initial stiffness {stiffness} N/m "
              f"-> {Path(args.out) / 'result.json'}", flush=True)
    return 0


def cmd_report(args) -> int:
    from . import api  # noqa: PLC0415 - loaded by the subcommand that runs it
    from .report.runs import cpu_count  # noqa: PLC0415 - loaded by the subcommand that runs it
    if args.workers is None:
        args.workers = cpu_count()
    if args.workers < 1:
        raise UsageError(f"--workers {args.workers}: must be an integer >= 1")
    _check_out_dir(args.out)
    doc = api.report(args.out, tier=args.tier, workers=args.workers, kc=args.kc, intralayer=args.intralayer,
                     progress=not args.no_progress, only=tuple(args.only) if args.only else None)
    c = doc["counts"]
    print(f"{args.tier} tier: {c['runs']} runs ({c['ran']} ran, {c['reused']} from the cache, {c['failed']} failed) "
          f"in {doc['wall_s']:.0f} s")
    print(f"report: {(Path(args.out) / 'index.html').resolve()}")
    for sec in ("md", "paper", "hard"):      # each failing verdict with its reason, above the headline
        for f in doc["verdicts"][sec]["failing"]:
            print(f"  FAIL {f['id']}: {f['reason']}")
    print(doc["headline"])
    if args.strict and doc["verdicts"]["failed"]:
        return EXIT_RUN
    return EXIT_RUN if c["failed"] else 0


def cmd_compare(args) -> int:
    from . import api  # noqa: PLC0415 - loaded by the subcommand that runs it
    from .compare import verdict_lines  # noqa: PLC0415 - loaded by the subcommand that runs it
    engines = tuple(e.strip() for e in args.engines.split(",") if e.strip())
    if args.np < 1:
        raise UsageError(f"--np = {args.np}: must be an integer >= 1")
    _check_out_dir(args.out)
    comparison = api.compare(args.scene, args.out, engines=engines, np_=args.np, progress=not args.no_progress)
    print("\n".join(comparison.summary()))
    print(f"-> {Path(args.out) / 'compare.json'}")
    print("\n".join(verdict_lines(comparison.data)))
    return EXIT_RUN if args.strict and comparison.passed is False else 0


def cmd_build(args) -> int:
    from .engines import adapter  # noqa: PLC0415 - loaded by the subcommand that runs it
    from .scene import load_scene  # noqa: PLC0415 - loaded by the subcommand that runs it
    scene = load_scene(args.scene)
    _check_out_dir(args.out)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    info = adapter("lammps").build(scene, out)
    print(f"{scene.name}: wrote {out / 'structure.extxyz'}, {out / 'structure.data'} and {out / 'groups.json'} "
          f"({info['n_ribbon']} ribbon atoms, {info['n_grip']} in the grip, {info['n_substrate']} substrate atoms)")
    return 0


def _harmonics(text: str):
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 13:
        raise argparse.ArgumentTypeError(f"--harmonics {text!r}: allowed: auto or an integer from 1 to 13")
    return n


def cmd_fit(args) -> int:
    from gnrvdw.fitting.elastic import fit_elastic  # noqa: PLC0415 - loaded by the subcommand that runs it
    from gnrvdw.fitting.gsfe import fit_gsfe_table  # noqa: PLC0415 - loaded by the subcommand that runs it
    from gnrvdw.fitting.interface.driver import fit_interface  # noqa: PLC0415 - loaded by the subcommand that runs it
    _check_out_dir(args.out)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.what == "interface" and args.gsfe:
        summary, toml_name = fit_gsfe_table(args.gsfe, out, harmonics=args.harmonics), "interface.toml"
    elif args.what == "interface":
        summary = fit_interface(kc=args.kc, variant=args.variant, out_dir=out, progress=not args.no_progress,
                                lammps_rcut_A=None if args.cutoff_nm is None else 10.0 * args.cutoff_nm,
                                lammps_taper=None if args.taper is None else bool(args.taper),
                                harmonics=args.harmonics)
        toml_name = "interface.toml"
    else:
        summary = fit_elastic(intralayer=args.intralayer, out_dir=out, progress=not args.no_progress)
        toml_name = "material.toml"
    print(f"wrote {out / toml_name} and {out / 'fit.json'}")
    if isinstance(summary, dict) and "summary" in summary and isinstance(summary["summary"], str):
        print(summary["summary"])
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="gnrvdw", description="Peeling and sliding of graphene nanoribbons on graphene: "
                "periodic-vdW continuum model, LAMMPS/KC reference, refits and validation.")
    p.add_argument("--debug", action="store_true", help="a traceback instead of the one-line error (for bug reports)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    rp = sub.add_parser("report", help="the validation report: the paper reproduced, continuum vs MD, speed against "
                        "error, as DIR/index.html and DIR/report.json")
    rp.add_argument("--tier", choices=("quick", "standard", "full"), default="quick",
                    help="quick (default, minutes), standard (+ the L = 5 nm MD compare matrix, about an hour), full")
    rp.add_argument("--out", default="report", metavar="DIR", help="output folder (default report/); runs are "
                    "cached in DIR/cache, so a rerun only runs what is missing")
    rp.add_argument("--workers", type=int, default=None,
                    help="local processes for independent runs (default: the usable cores)")
    rp.add_argument("--kc", metavar="FILE", default=None, help="KC file of the MD scenes (default: each scene's, "
                    "CC.KC-full)")
    rp.add_argument("--intralayer", choices=("rebo", "airebo", "tersoff"), default=None,
                    help="MD ribbon potential (default rebo)")
    rp.add_argument("--no-progress", action="store_true")
    rp.add_argument("--only", action="append", metavar="PREFIX", default=None,
                    help="keep just the runs whose name starts with PREFIX (repeatable: a reduced report)")
    rp.add_argument("--strict", action="store_true", help="exit 1 when any verdict fails: a paper row, a matched "
                    "compare, a hard case or a run (for CI)")
    rp.set_defaults(func=cmd_report)

    a = sub.add_parser("analytic", help="closed-form quantities of Secs 3 and 5, beside the paper's values")
    a.add_argument("--width-nm", type=_positive_float("--width-nm"), default=1.0, help="ribbon width b (default 1)")
    a.add_argument("--length-nm", type=_positive_float("--length-nm"), default=150.0, help="ribbon length L (default 150)")
    a.add_argument("--params", metavar="FILE", help="TOML with [interface] and/or [material] tables")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.set_defaults(func=cmd_analytic)

    pl = sub.add_parser("plot", help="figures of the interlayer potential (Figs 2 and 9)")
    pl.add_argument("what", choices=("tractions", "landscape"))
    pl.add_argument("--out", required=True, metavar="FILE.png")
    pl.add_argument("--params", metavar="FILE")
    pl.set_defaults(func=cmd_plot)

    r = sub.add_parser("run", help="run a scene file with an engine and write DIR/result.json")
    r.add_argument("scene", metavar="SCENE.toml")
    r.add_argument("--engine", choices=("continuum", "lammps"), default="continuum")
    r.add_argument("--out", required=True, metavar="DIR")
    r.add_argument("--resume", action="store_true", help="continue the unfinished run in DIR (DIR/.running) from "
                   "its last checkpoint; refused, naming what changed, if the scene changed")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--max-memory-gb", type=_positive_float("--max-memory-gb"), default=None, metavar="GB",
                   help="refuse a run estimated to need more memory (default: half this machine's RAM)")
    r.add_argument("--max-time-h", type=_positive_float("--max-time-h"), default=None, metavar="H",
                   help="refuse a run estimated to take longer (default 24 h)")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("compare", help="run a scene with the continuum and LAMMPS engines on matched terms")
    c.add_argument("scene", metavar="SCENE.toml")
    c.add_argument("--out", required=True, metavar="DIR")
    c.add_argument("--engines", default="continuum,lammps", help="comma-separated (default continuum,lammps)")
    c.add_argument("--np", type=int, default=1, help="MPI ranks for the LAMMPS run (default 1)")
    c.add_argument("--no-progress", action="store_true")
    c.add_argument("--strict", action="store_true", help="exit 1 when a metric fails (for CI)")
    c.set_defaults(func=cmd_compare)

    b = sub.add_parser("build", help="build the atomistic structure of a scene (extxyz + LAMMPS data)")
    b.add_argument("scene", metavar="SCENE.toml")
    b.add_argument("--out", required=True, metavar="DIR")
    b.set_defaults(func=cmd_build)

    f = sub.add_parser("fit", help="refit continuum parameters from the atomistic potentials")
    fsub = f.add_subparsers(dest="what", required=True, parser_class=_Parser)
    fi = fsub.add_parser("interface", help="eps0, eps1, beta from Kolmogorov-Crespi (Appendix)")
    fi.add_argument("--kc", default="CC.KC-full", metavar="FILE", help="KC parameter file (default CC.KC-full)")
    fi.add_argument("--variant", choices=("paper", "lammps"), default="paper")
    fi.add_argument("--cutoff-nm", type=_positive_float("--cutoff-nm"), default=None,
                    help="kolmogorov/crespi/full cutoff for the lammps variant and the LAMMPS references (default 1.6)")
    fi.add_argument("--taper", type=int, choices=(0, 1), default=None,
                    help="its taper flag (default 0, the pair style's; CH_taper.KC was parametrised with 1, and `gnrvdw run --engine lammps` uses 1 unless the scene says taper = false)")
    fi.add_argument("--harmonics", type=_harmonics, default=None, metavar="auto|N",
                    help="reciprocal-lattice shells of the written potential: 'auto' (the fewest whose checks are "
                         "within 2 %%), or N (1-13), z-forms fitted near z0; default: the paper's one-shell "
                         "direct A9 fit over 3-5 A")
    fi.add_argument("--gsfe", metavar="FILE.csv", default=None, help="fit a stacking-fault table instead (docs/gsfe.md: "
                    "stacking/disregistry, d, energy in eV per atom of the bilayer, energy_err); --kc is then unused")
    fi.add_argument("--out", required=True, metavar="DIR")
    fi.add_argument("--no-progress", action="store_true")
    fi.set_defaults(func=cmd_fit)
    fe = fsub.add_parser("elastic", help="Et, nu, D of the MD ribbon potential")
    fe.add_argument("--intralayer", choices=("rebo", "airebo", "tersoff"), default="rebo")
    fe.add_argument("--out", required=True, metavar="DIR")
    fe.add_argument("--no-progress", action="store_true")
    fe.set_defaults(func=cmd_fit)
    return p


def main(argv: list[str] | None = None) -> int:
    """Exit status 0 done, 2 refused input (one line on stderr), 1 a run that failed (one line), 130 interrupted."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv     # anywhere on the line: gnrvdw --debug run ... or gnrvdw run ... --debug
    try:
        args = build_parser().parse_args([a for a in argv if a != "--debug"])
        return args.func(args)
    except BrokenPipeError:  # `gnrvdw analytic --json | head`: the reader left, nothing is wrong
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("gnrvdw: interrupted; finished steps are kept (use --resume)", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - every failure becomes one line (a traceback with --debug)
        if debug:
            raise
        if isinstance(exc, OSError) and exc.errno in DEVICE_ERRNOS:    # a full disk: the run failed, not the input
            print(f"gnrvdw: run failed: {_os_line(exc)}", file=sys.stderr)
            return EXIT_RUN
        path_error = isinstance(exc, OSError) and exc.filename is not None
        refused = path_error or isinstance(exc, (UsageError, ParameterError, FileNotFoundError, PermissionError,
                                                 ValueError))
        # ValueError: SceneError, AtomisticSetupError, FitError (set-up); an OSError naming a path (too long, a
        # symlink loop, a folder where a file should be): the path given is wrong; RuntimeError: SolverError,
        # LammpsRunError, FitConvergenceError (run failures); anything else is a bug: say so, exit 1
        if refused:
            print(f"gnrvdw: error: {_os_line(exc) if path_error else _one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        kind = "run failed" if isinstance(exc, RuntimeError) else f"internal error ({exc.__class__.__name__})"
        hint = "" if isinstance(exc, RuntimeError) else "; rerun with --debug for the traceback"
        print(f"gnrvdw: {kind}: {_one_line(exc)}{hint}", file=sys.stderr)
        return EXIT_RUN


def _os_line(exc: OSError) -> str:
    """'PATH: No space left on device' (the path, or both of a rename, and the system's words for the errno)."""
    if exc.filename is None:
        return _one_line(exc)
    names = repr(str(exc.filename)) + ("" if exc.filename2 is None else f" -> {str(exc.filename2)!r}")
    return f"{names}: {exc.strerror or exc.__class__.__name__}"


def _one_line(exc: BaseException) -> str:
    text = str(exc) or exc.__class__.__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
