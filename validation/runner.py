"""One runner for every engine: checks, the output folder, checkpoints, resume, progress and the result.

An engine (``validation.engines.ENGINES``) is an object with this narrow protocol::

    name, table                      CLI name and the scene table it owns ("continuum", "atomistic")
    parse_options(table) -> dict     its scene table, defaults filled in (SceneError on a bad key/value)
    check(scene)                     its own limits; refuses (SceneError) before anything is touched
    resume_key(scene) -> dict        what must not change between a run and its resume
    checkpoint_every(scene) -> int   recorded steps between checkpoints
    open(scene, workdir, writer) -> EngineSession

and a session (one prepared run; the engine's state lives in it; ``validation.engines.protocol``, with the
:class:`~validation.engines.protocol.Step` it returns)::

    start(wants) -> Step             step 0 (the unloaded, or lifted, equilibrium)
    advance(wants) -> Step           the next recorded load step
    finished -> bool
    progress() -> (done, total, unit)
    state() -> dict                  plain arrays / numbers: everything to continue after the last step
    restore(state, n_steps)          continue from a checkpoint holding n_steps recorded steps
    after_record(out_dir, k, step)   per-step engine files (the LAMMPS dump, the plate's 2D snapshots)
    finish(recorder) -> (model, extra_metrics)
    close()

``wants(k, slip)`` says whether step k's fields are to be stored (``[output] fields_every``, every slip).

The runner owns everything else, the same for every engine:

* every check (scene, engine limits, memory and time estimate, the output folder) runs before the output folder
  is touched;
* a new run writes into ``DIR/.running/`` and replaces the previous run in ``DIR`` only when it has finished: a
  refused, failed or killed run never costs the previous results (``DIR/run.json`` lists what a run wrote, so
  nothing else in ``DIR`` is ever removed: only plain names inside ``DIR``, a symlink as a link; a run.json that
  is not a run's manifest is ignored with a warning, and a name in ``DIR`` it does not list stays);
* checkpoints ``checkpoint.npz`` (temp file + rename) every ``checkpoint_every`` steps and at a failure, the one
  before it kept as ``checkpoint.prev.npz`` until the run has finished;
  ``--resume`` continues ``DIR/.running`` from its checkpoint, refuses a changed scene naming what changed, and says
  when there is nothing to resume; ``wall_s`` counts every session of a resumed run;
* damaged resume state: a torn or garbled tail of ``progress.jsonl`` is dropped with a note, a checkpoint that does
  not load or that is past the whole steps falls back to the previous checkpoint, and with neither the run restarts
  from step 0 saying so (``_resume_point``); never silently;
* the progress bar, the recorder (``progress.jsonl``, fields, ``result.json``, ``curve.csv``, ``curve.png``);
* the error estimate of the engines that have one (ERROR_ESTIMATES: the continuum's, ``validation.accuracy``).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import sys
import tempfile
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gnrvdw.continuum.loading import mode
from gnrvdw.files import DEVICE_ERRNOS, atomic_write_bytes, atomic_write_text, remove_temporaries

import gnrvdw.validation.accuracy as accuracy
from .budget import check_budget
from .engines import engine as get_engine
from .engines.protocol import Step
from .recorder import RunRecorder
from .scene import Scene, SceneError

RUNNING = ".running"
MANIFEST = "run.json"
CHECKPOINT = "checkpoint.npz"
#: the checkpoint before the last one: what --resume falls back to when the last one is damaged
CHECKPOINT_PREVIOUS = "checkpoint.prev.npz"
#: engine name -> the discretisation error of its headline metrics, ``(scene, metrics, curve) -> dict``: what
#: ``result.json["error_estimate"]`` holds (docs/result.md); engines without one have none
ERROR_ESTIMATES = {"continuum": accuracy.error_estimate}


class RunRefused(SceneError):
    """--resume with nothing to resume, or of a changed scene (exit status 2 in the CLI)."""


class RunFailed(RuntimeError):
    """A run that could not go on (a full disk): exit status 1 in the CLI, the finished steps kept."""


def _say(text: str) -> None:
    print(f"gnrvdw: {text}", file=sys.stderr, flush=True)


# --- what changed between a run and its resume ------------------------------------------------------------------

def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out.update(_flatten(v, key))
        else:
            out[key] = v
    return out


def changes(old: dict, new: dict, limit: int = 3) -> str:
    """'[loading] end_displacement_nm 0.3 -> 0.5; ...': the keys whose values differ (at most ``limit`` named)."""
    a, b = _flatten(old), _flatten(new)
    diff = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]

    def name(k):
        table, _, key = k.partition(".")
        return f"[{table}] {key}" if key else k
    parts = [f"{name(k)} {a.get(k, '(unset)')!r} -> {b.get(k, '(unset)')!r}" for k in diff[:limit]]
    return "; ".join(parts) + (f"; and {len(diff) - limit} more" if len(diff) > limit else "")


# --- checkpoints -------------------------------------------------------------------------------------------------

def save_checkpoint(path: Path, n_steps: int, wall_s: float, state: dict, recorder: RunRecorder | None = None) -> None:
    """Atomic npz: the recorded step count, the wall time spent so far and the engine's state (plain arrays);
    the recorder's steps are synced first, so a checkpoint never refers to steps a power cut could lose."""
    if recorder is not None:
        recorder.sync()
    buf = io.BytesIO()
    np.savez(buf, _n_steps=n_steps, _wall_s=wall_s, **{k: np.asarray(v) for k, v in state.items()})
    path = Path(path)
    if os.path.lexists(path):      # the last one becomes the fallback of a resume that finds the new one damaged
        os.replace(path, _previous(path))
    atomic_write_bytes(path, buf.getvalue())


def _previous(path: Path) -> Path:
    return path.with_name(CHECKPOINT_PREVIOUS) if path.name == CHECKPOINT else path.with_suffix(".prev.npz")


def read_checkpoint(path: Path) -> tuple[tuple[int, float, dict] | None, str | None]:
    """(checkpoint, None), (None, None) when there is none, or (None, what is wrong with it) when it does not load
    (truncated, not a zip, a member cut short, the step count missing)."""
    if not os.path.lexists(path):
        return None, None
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        return (int(data.pop("_n_steps")), float(data.pop("_wall_s")), data), None
    except (OSError, EOFError, KeyError, ValueError, TypeError, zipfile.BadZipFile, zlib.error) as exc:
        return None, f"{exc.__class__.__name__}: {' '.join(str(exc).split())}".rstrip(": ")


def load_checkpoint(path: Path) -> tuple[int, float, dict] | None:
    """The checkpoint at ``path``, or None when there is none or it does not load (``read_checkpoint`` says why)."""
    return read_checkpoint(path)[0]


def _resume_point(work: Path, n_whole: int, writer: bool) -> tuple[tuple[int, float, dict] | None, str]:
    """The checkpoint a resume continues from and what to say about it: the last checkpoint, else the previous
    one, the first that loads and that the ``n_whole`` whole steps of progress.jsonl reach (a checkpoint past them
    would skip steps no file records).  None: restart from step 0.  A rejected checkpoint is removed (writer), so
    that the next checkpoint's fallback is a whole one."""
    problems, rejected = [], []
    for path, which in ((work / CHECKPOINT, "its last checkpoint"), (work / CHECKPOINT_PREVIOUS,
                                                                       "its previous checkpoint")):
        ck, problem = read_checkpoint(path)
        if ck is not None and 0 < ck[0] <= n_whole:
            if writer and rejected:
                os.replace(path, work / CHECKPOINT)
            return ck, "; ".join([which] + problems)
        if problem is not None:
            problems.append(f"{path.name} is damaged ({problem})")
        elif ck is not None:
            problems.append(f"{path.name} is at step {ck[0]}, " + (f"past the {n_whole} whole steps of progress.jsonl"
                                                                   if ck[0] > 0 else "before the first step"))
        if ck is not None or problem is not None:
            rejected.append(path)
    if writer:
        for path in rejected:
            path.unlink(missing_ok=True)
    if not problems:
        return None, "no checkpoint yet, restarting from step 0"
    return None, (f"{'; '.join(problems)}: no whole checkpoint to continue from, restarting from step 0 (what a "
                  "run without --resume, which starts over, does too)")


# --- the output folder -------------------------------------------------------------------------------------------

class RunFolder:
    """DIR and its staging folder DIR/.running (see the module docstring)."""

    def __init__(self, out_dir: Path, writer: bool):
        if out_dir == "":      # Path("") would be the current folder
            raise RunRefused("--out '': name the output folder")
        self.final = Path(out_dir)
        self.work = self.final / RUNNING
        self.writer = writer

    def _say(self, text: str) -> None:
        if self.writer:
            _say(text)

    def _check_staging(self) -> None:
        """DIR/.running must be a run's staging folder (or absent): a file, a symlink or a device of that name is
        someone's, and neither removed nor written through."""
        try:
            st = os.lstat(self.work)
        except FileNotFoundError:
            return
        except OSError as exc:
            raise RunRefused(f"--out {str(self.final)!r}: {exc.strerror}") from None
        if stat.S_ISDIR(st.st_mode):
            return
        what = "a symlink" if stat.S_ISLNK(st.st_mode) else "a file" if stat.S_ISREG(st.st_mode) else "not a folder"
        raise RunRefused(f"--out {str(self.final)!r}: {str(self.work)!r} is {what}, not a run's staging folder; "
                         "move it away or choose another --out")

    def fresh(self, manifest: dict) -> Path:
        self._check_staging()
        if self.writer:
            if (self.work / "progress.jsonl").exists():
                n = sum(1 for _ in open(self.work / "progress.jsonl"))
                self._say(f"replacing the unfinished run in {self.work} ({n} steps; --resume would have continued it)")
            shutil.rmtree(self.work, ignore_errors=True)
            self.work.mkdir(parents=True)
            atomic_write_text(self.work / MANIFEST, json.dumps(manifest, indent=1) + "\n")
        return self.work

    def resumable(self, manifest: dict):
        """What --resume does: ("resume", work), ("finished", result) or ("fresh", None)."""
        self._check_staging()
        old = self._manifest(self.work)
        if old is None:
            done = self._manifest(self.final)
            if done is None or not (self.final / "result.json").is_file():
                self._say(f"--resume: nothing to resume in {self.final} (no unfinished run there); starting a new run")
                return "fresh", None
            if done.get("engine") != manifest["engine"] or done.get("key") != manifest["key"]:
                what = (f"a {done.get('engine')!r} run" if done.get("engine") != manifest["engine"]
                        else f"another scene ({changes(done['key'], manifest['key'])})")
                raise RunRefused(f"--resume: nothing to resume, and the finished run in {self.final} is {what}; "
                                 "run without --resume to replace it")
            self._say(f"--resume: nothing to resume, {self.final} holds the finished run of this scene (result.json)")
            return "finished", json.loads((self.final / "result.json").read_text())
        if old.get("engine") != manifest["engine"]:
            raise RunRefused(f"--resume: the unfinished run in {self.work} is a {old.get('engine')!r} run, not "
                             f"{manifest['engine']!r}; run without --resume to replace it")
        if old.get("key") != manifest["key"]:
            raise RunRefused(f"--resume: the scene changed since the unfinished run in {self.work} "
                             f"({changes(old['key'], manifest['key'])}); run without --resume to start over")
        if self.writer:     # settings that may change between sessions (output cadence) are the new ones
            remove_temporaries(self.work)     # a kill mid-write leaves its temporary file: the run it was for is dead
            keep = {k: old[k] for k in ("resumed_from_steps",) if k in old}
            atomic_write_text(self.work / MANIFEST, json.dumps({**manifest, **keep}, indent=1) + "\n")
        return "resume", self.work

    @staticmethod
    def _manifest(folder: Path) -> dict | None:
        try:
            m = json.loads((folder / MANIFEST).read_text())
        except (OSError, ValueError):
            return None
        return m if isinstance(m, dict) else None

    def _listed(self) -> set[str]:
        """The names the previous run in DIR wrote there (its run.json's "files"): what a new run may remove.

        A run.json that is not a run's manifest (not a JSON object read through no symlink, "files" not a list of
        plain names) is ignored with a one-line warning: nothing it lists is removed."""
        path = self.final / MANIFEST
        if not os.path.lexists(path):
            return set()
        m = None if path.is_symlink() else self._manifest(self.final)
        files = m.get("files", []) if m is not None else None
        if not isinstance(files, list) or not all(_plain_name(n) for n in files):
            self._say(f"ignoring {path}: not a run's manifest (a list of the plain file names a run wrote in "
                      f"{self.final}); nothing it lists is removed")
            return set()
        return set(files)

    def publish(self) -> None:
        """Replace the previous run's files in DIR by the finished run's (each entry by a rename).

        Only what the previous run's run.json lists goes (a symlink as a link, never what it points to); a name
        in DIR that it does not list is someone else's (a user's ``fields/``): it stays, and this run's entry of
        that name stays in DIR/.running, with a one-line note."""
        if not self.writer:
            return
        for name in sorted(self._listed() - {MANIFEST}):
            p = self.final / name
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink(missing_ok=True)
        names = sorted(p.name for p in self.work.iterdir() if p.name != MANIFEST)
        placed = [n for n in names if not os.path.lexists(self.final / n)]
        kept = [n for n in names if n not in placed]
        dest = self.final / MANIFEST
        if dest.is_dir() and not dest.is_symlink():
            kept.append(MANIFEST)
        manifest = {**json.loads((self.work / MANIFEST).read_text()), "files": placed + [MANIFEST]}
        atomic_write_text(self.work / MANIFEST, json.dumps(manifest, indent=1) + "\n")
        for name in placed:
            os.replace(self.work / name, self.final / name)
        if kept:
            self._say(f"kept {', '.join(kept)} in {self.final}: not the previous run's (its run.json does not list "
                      f"them); this run's are in {self.work}")
            if MANIFEST not in kept:
                os.replace(self.work / MANIFEST, dest)
            return
        os.replace(self.work / MANIFEST, dest)
        shutil.rmtree(self.work, ignore_errors=True)


def _plain_name(name) -> bool:
    """A name a run writes directly inside DIR: a non-empty string, not ".", ".." or the staging folder, with
    no path separator (nothing outside DIR, nothing below one of its folders)."""
    seps = [s for s in ("/", "\\", os.sep, os.altsep) if s]
    return (isinstance(name, str) and name not in ("", ".", "..", RUNNING) and "\0" not in name
            and not any(s in name for s in seps) and not Path(name).is_absolute())


# --- the run -----------------------------------------------------------------------------------------------------

def check(scene: Scene, engine_name: str, *, max_memory_gb: float | None = None, max_time_h: float | None = None,
          ranks: int = 1):
    """Every check of a scene for an engine that needs no output folder (SceneError with one line): the engine's
    own limits, then the memory and time estimate against its limits (``validation.budget``); returns the
    estimate."""
    get_engine(engine_name).check(scene)
    return check_budget(scene, engine_name, max_memory_gb=max_memory_gb, max_time_h=max_time_h, ranks=ranks)


def run(scene: Scene, engine_name: str, out_dir: str | Path, *, resume: bool = False, progress: bool = True,
        writer: bool = True, staging: bool = True, plots: bool = True,
        checkpoint_interval_s: float = 1.0, limits: dict | None = None, error_estimate: bool = True) -> dict:
    """Run a scene with an engine into ``out_dir``; returns the result (what result.json holds).

    staging: write into ``out_dir/.running`` and replace the previous run when finished (the CLI); False writes
    straight into ``out_dir`` (callers that own their folder swap, such as the report's run cache).
    writer: False on MPI ranks other than 0 (they compute, rank 0 writes).
    checkpoint_interval_s: a checkpoint is written every ``checkpoint_every`` steps but not sooner than this after
    the previous one (and at the end): a kill costs at most about a second of a fast run, and a sub-second
    continuum run does not spend its time in fsync.
    limits: ``max_memory_gb``, ``max_time_h``, ``ranks`` for the estimate (``check``); defaults half the RAM, 24 h.
    error_estimate: engines that can estimate the discretisation error of their headline metrics (the continuum:
    ``validation.accuracy``) add ``result["error_estimate"]``.
    """
    eng = get_engine(engine_name)
    est = check(scene, engine_name, **(limits or {}))
    manifest = {"schema": "gnrvdw.run/1", "engine": engine_name, "key": eng.resume_key(scene),
                "scene": scene.to_dict()}
    folder = RunFolder(out_dir, writer)
    if not staging:
        work = Path(out_dir)
        if writer:
            work.mkdir(parents=True, exist_ok=True)
            atomic_write_text(work / MANIFEST, json.dumps(manifest, indent=1) + "\n")
    elif resume:
        what, found = folder.resumable(manifest)
        if what == "finished":
            return found
        if what == "resume":
            work = found
        else:
            resume = False
            work = folder.fresh(manifest)
    else:
        work = folder.fresh(manifest)
    recorder = RunRecorder(work, scene, engine_name, resume=resume, writer=writer)

    t0 = time.perf_counter()
    wall_before, resumed_from = 0.0, None
    try:
        session = eng.open(scene, work, writer=writer)
    except SceneError:      # refused while setting up: leave the folder as it was (a fresh staging folder goes)
        recorder.close()
        if staging and not resume and writer:
            shutil.rmtree(work, ignore_errors=True)
        raise
    every = eng.checkpoint_every(scene)
    wants = recorder.wants_fields
    ckpt = work / CHECKPOINT
    try:
        bar = None
        try:
            wall_before, resumed_from = _resume_or_start(session, recorder, work, Path(out_dir), resume, writer, t0)
            bar = _bar(scene.name, engine_name, session, progress and writer)
            last_ck, last_ck_t = recorder.n_steps, time.perf_counter()
            while not session.finished:
                done0 = session.progress()[0]
                st = session.advance(wants)
                k = recorder.n_steps
                recorder.record(st)
                session.after_record(work, k, st)
                due = (recorder.n_steps - last_ck >= every
                       and time.perf_counter() - last_ck_t >= checkpoint_interval_s)
                if writer and (due or session.finished):
                    save_checkpoint(ckpt, recorder.n_steps, wall_before + time.perf_counter() - t0, session.state(),
                                    recorder)
                    last_ck, last_ck_t = recorder.n_steps, time.perf_counter()
                if bar is not None:
                    bar.update(session.progress()[0] - done0)
                    bar.set_postfix(F=f"{_controlled_force(scene, st):.3g} nN", it=st.iterations, refresh=False)
            model, extra = session.finish(recorder)
        except OSError as exc:
            if exc.errno not in DEVICE_ERRNOS:
                raise
            # the disk is full (or failing): no checkpoint can be written now; --resume later continues from the
            # last one, dropping a step line the failure cut short
            where = f"writing {str(exc.filename)!r}" if exc.filename else f"writing in {str(work)!r}"
            raise RunFailed(f"{exc.strerror} {where} (the steps written before it are kept in {work}; free some "
                            "space and rerun with --resume)") from None
        except RuntimeError as exc:      # a run that failed part-way: keep what it finished, say how to continue
            if writer and recorder.n_steps > 0:
                try:
                    save_checkpoint(ckpt, recorder.n_steps, wall_before + time.perf_counter() - t0, session.state(),
                                    recorder)
                except Exception:  # noqa: BLE001 - the state may be what failed; the last checkpoint stays
                    pass
            if recorder.n_steps == 0:
                raise type(exc)(f"{exc} (no step finished; the previous run in {Path(out_dir)} is kept)") from None
            raise type(exc)(f"{exc} (steps 0..{recorder.n_steps - 1} are kept in {work}; fix and rerun with "
                            "--resume)") from None
        finally:
            if bar is not None:
                bar.close()
        recorder.extra_metrics = extra
        model = {**model, "resumed_from_steps": _resumes(work, resumed_from, writer),
             "estimate": {"memory_GB": est.memory_gb, "time_s": est.time_s, "dominates": est.dominates}}
        estimator = ERROR_ESTIMATES.get(engine_name)

        def annotate(res):
            return {"error_estimate": estimator(scene, res["metrics"], res["curve"])}
        result = recorder.finish(model=model, wall_s=wall_before + time.perf_counter() - t0, plots=plots,
                                 annotate=annotate if error_estimate and estimator is not None and writer else None)
        if writer:      # a finished run resumes from nothing: the fallback checkpoint goes
            (work / CHECKPOINT_PREVIOUS).unlink(missing_ok=True)
        if staging:
            folder.publish()
        return result
    finally:
        recorder.close()
        session.close()     # last, after the files are written: an MPI session's close waits for rank 0


def _resume_or_start(session, recorder: RunRecorder, work: Path, out_dir: Path, resume: bool, writer: bool,
                     t0: float) -> tuple[float, int | None]:
    """Restore the session from the checkpoint a resume continues from, else record step 0 and checkpoint it;
    says on stderr what a resume does.  Returns (wall time of the earlier sessions, the step resumed from)."""
    ck, note = _resume_point(work, recorder.n_steps, writer) if resume else (None, "")
    torn = f"; {recorder.dropped}" if resume and recorder.dropped else ""
    if ck is not None:
        n, wall_before, state = ck
        recorder.rewind(n)
        session.restore(state, n)
        if writer:
            _say(f"resuming {out_dir} from step {n} ({note}){torn}")
        return wall_before, n
    if resume and writer:
        _say(f"resuming {out_dir}: {note}{torn}")
    recorder.rewind(0)
    st = session.start(recorder.wants_fields)
    recorder.record(st)
    session.after_record(work, 0, st)
    if writer:
        save_checkpoint(work / CHECKPOINT, recorder.n_steps, time.perf_counter() - t0, session.state(), recorder)
    return 0.0, None


def _resumes(work: Path, resumed_from, writer) -> list[int]:
    """The step counts each earlier session of this run stopped at (kept in the manifest across sessions)."""
    path = work / MANIFEST
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError):
        return [] if resumed_from is None else [resumed_from]
    steps = list(m.get("resumed_from_steps", [])) + ([] if resumed_from is None else [int(resumed_from)])
    if writer:
        atomic_write_text(path, json.dumps({**m, "resumed_from_steps": steps}, indent=1) + "\n")
    return steps


def _controlled_force(scene: Scene, st: Step) -> float:
    return float(st.force_nN[mode(scene.loading.mode).controlled_index])


def _bar(name: str, engine_name: str, session, enabled: bool):
    if not enabled:
        return None
    done, total, unit = session.progress()
    fmt = "{l_bar}{bar}| {n:.3f}/{total:.3f} nm [{elapsed}<{remaining}{postfix}]" if unit == "nm" else None
    return tqdm(total=total, initial=done, unit=unit, desc=f"{engine_name} {name}", leave=False, mininterval=0.5,
                bar_format=fmt)


def run_in_memory(scene: Scene, engine_name: str = "continuum") -> dict:
    """Run a scene without writing anything lasting (a temporary folder); returns the result dict."""
    with tempfile.TemporaryDirectory(prefix="gnrvdw-") as tmp:
        return run(scene, engine_name, tmp, progress=False, staging=False, plots=False, error_estimate=False)
