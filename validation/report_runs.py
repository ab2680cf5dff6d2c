"""The runs behind ``gnrvdw report``: content-addressed, cached, run once, in parallel if asked.

A job is one engine run of one scene (``kind = "run"``) or one matched comparison (``kind = "compare"``,
:func:`validation.compare.compare`).  Its key hashes what decides the answer: the scene with every default
filled in (its name excluded), the engine, the package version and the source of the code that computes it
(so an edited solver reruns, an edited report does not).  A finished job lives in ``CACHE/<kind>/<key>/``;
an unfinished one in ``CACHE/<kind>/.<key>.running/``, renamed only when it has finished, so a killed
report keeps every finished run and a rerun redoes only what is missing.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import resource
import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from gnrvdw.files import atomic_write_text

from .provenance import code_of
from .scene import dumps_scene, scene_from_mapping


@dataclass
class Job:
    """One run (scene + engine) or one compare (scene, both engines)."""

    name: str
    scene: dict          # scene mapping (as a scene file would hold it)
    kind: str = "run"    # "run" | "compare"
    engine: str = "continuum"
    key: str = field(default="", init=False)

    def __post_init__(self):
        full = scene_from_mapping(self.scene).to_dict()
        full.pop("name", None)
        what = self.engine if self.kind == "run" else "compare"
        # the code's version and source hash, as the result.json of such a run records it
        payload = {"kind": self.kind, "engine": what, "scene": full, **code_of(what)}
        self.key = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:20]

    def folder(self, cache: Path) -> Path:
        return Path(cache) / self.kind / self.key


def finished(job: Job, cache: Path) -> dict | None:
    """The job's stored answer (result.json or compare.json), or None."""
    f = job.folder(cache) / ("result.json" if job.kind == "run" else "compare.json")
    if not f.is_file():
        return None
    try:
        return json.loads(f.read_text())
    except (OSError, ValueError):
        return None


def execute(job: Job, cache: str) -> dict:
    """Run a job to completion in this process (also the worker entry point); returns its timing record."""
    cache = Path(cache)
    final = job.folder(cache)
    work = final.with_name(f".{final.name}.running")
    t0 = time.perf_counter()
    rec_t = {}
    if job.kind == "run":
        from .runner import run  # noqa: PLC0415
        from .scene import load_scene  # noqa: PLC0415
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        atomic_write_text(work / "scene.toml", f"# {job.name}, written by gnrvdw report\n" + dumps_scene(job.scene))
        scene = load_scene(work / "scene.toml")
        c_run = time.process_time()
        # no curve.png: the report draws its own figures; the cache's own swap replaces `final`
        run(scene, job.engine, work, progress=False, staging=False, plots=False)
        # CPU seconds beside the wall time: on a shared machine the wall time of a 1 s run is mostly the load
        rec_t["cpu_s"] = time.process_time() - c_run
    else:
        from .compare import compare  # noqa: PLC0415 - keeps the LAMMPS import out of continuum-only reports
        work.mkdir(parents=True, exist_ok=True)   # a killed compare resumes its LAMMPS run from here
        scene_path = work / "scene.toml"
        if not scene_path.is_file():
            atomic_write_text(scene_path, f"# {job.name}, written by gnrvdw report\n" + dumps_scene(job.scene))
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        ans = compare(scene_path, work, progress=False)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        # the engines run as child processes: their CPU seconds together (None when both were reused)
        ran = [e for e, r in ans["runs"].items() if not r["reused"]]
        rec_t["cpu_s_engines"] = ((c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)) if ran else None
        rec_t["engines_run"] = ran
    rec_t["job_wall_s"] = time.perf_counter() - t0
    atomic_write_text(work / "report_timing.json", json.dumps(rec_t) + "\n")
    shutil.rmtree(final, ignore_errors=True)
    work.rename(final)
    return rec_t


def timing(job: Job, cache: Path) -> dict:
    """CPU seconds of a finished job (report_timing.json), {} if not recorded."""
    try:
        return json.loads((job.folder(cache) / "report_timing.json").read_text())
    except (OSError, ValueError):
        return {}


@dataclass
class Outcome:
    job: Job
    answer: dict | None
    reused: bool
    error: str | None = None


def run_all(jobs: list[Job], cache: Path, *, workers: int = 1, progress: bool = True) -> dict[str, Outcome]:
    """Run every job that has no stored answer; name -> Outcome.  One failure does not stop the others."""
    cache = Path(cache)
    by_key: dict[str, Job] = {}
    for j in jobs:
        by_key.setdefault(j.key, j)
    done: dict[str, Outcome] = {}
    todo = []
    for key, j in by_key.items():
        ans = finished(j, cache)
        if ans is not None:
            done[key] = Outcome(j, ans, True)
        else:
            todo.append(j)
    bar = None
    if progress:
        from tqdm import tqdm  # noqa: PLC0415
        bar = tqdm(total=len(by_key), initial=len(done), unit="run", desc="gnrvdw report", mininterval=0.5)

    def _finish(j: Job, err: BaseException | None):
        if err is not None:
            done[j.key] = Outcome(j, None, False, error=" ".join(str(err).split()) or type(err).__name__)
        else:
            done[j.key] = Outcome(j, finished(j, cache), False)
        if bar is not None:
            bar.set_postfix_str(j.name[:40])
            bar.update(1)

    # the slow jobs first, so that the pool's last worker is not left with one long run
    todo.sort(key=lambda j: (j.kind != "compare", -j.scene["ribbon"]["length_nm"]))
    try:
        if workers <= 1:
            for j in todo:
                try:
                    execute(j, str(cache))
                except Exception as exc:  # noqa: BLE001 - reported in its row
                    _finish(j, exc)
                else:
                    _finish(j, None)
        else:
            # spawn, not fork: the parent has threads (tqdm's monitor) and a fork can inherit a held lock
            with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
                futs = {pool.submit(execute, j, str(cache)): j for j in todo}
                for fut in as_completed(futs):
                    j = futs[fut]
                    try:
                        fut.result()
                    except Exception as exc:  # noqa: BLE001
                        _finish(j, exc)
                    else:
                        _finish(j, None)
    finally:
        if bar is not None:
            bar.close()
    return {j.name: done[j.key] for j in jobs}


def clean_stale(cache: Path) -> None:
    """Drop half-written run folders (a compare's is kept: its LAMMPS run resumes)."""
    for p in (Path(cache) / "run").glob(".*.running"):
        shutil.rmtree(p, ignore_errors=True)


def cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
