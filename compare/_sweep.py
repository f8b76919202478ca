"""Running the cases of a sweep: one case per core locally, or on a Dask cluster.

A case is a ``Case`` (which solver, which scene, which resolution and overrides); ``run_case``
runs it in its own folder ``ROOT/cases/<id>/`` and writes ``result.json`` there, atomically, as its
last act.  A folder with a ``result.json`` is a finished case: it is read back, not run again, so an
interrupted sweep resumes where it stopped.  Unless its scene has changed since: the scene a case
ran (the ``scene.toml`` its run folder keeps) is compared with the scene the case resolves to now,
and a case run on an older scene is moved to ``ROOT/stale/`` (kept, not deleted) and run again.
A case that fails writes a result too, with ``status = "failed"`` and the error, so the report
shows it instead of dropping it (``retry_failed`` runs those again).

Wall time: every MPS case runs with one numba thread, after an untimed first step of a throw-away
copy of the same scene (the numba compile or cache load stays out of the figure); the time is the
run's own (frames written included).  Every interFoam case runs serially (one rank); the time is
interFoam's (meshing excluded).  Locally the pool has as many workers as cores (or ``workers``), so
each case has one core to itself.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as local_as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from fishway import (
    RunFileError,
    atomic_write,
    dump_toml,
    now_utc,
    provenance,
    read_json,
    scene_file_tree,
    write_provenance,
)

ROOT = Path(__file__).resolve().parent.parent
RESULT = "result.json"
THREADS_PER_CASE = 1


@dataclass(frozen=True)
class Case:
    """One point of a sweep."""

    group: str
    """What it belongs to: 'dam_break', 'plunging', 'streaming' or 'options'."""
    solver: str
    """'mps' or 'interFoam'."""
    scene: str
    """Scene file, relative to the repository root."""
    resolution: float
    """d0 (MPS) or dx (interFoam), m."""
    end_time: float
    """Simulated time, s."""
    sets: tuple[str, ...] = ()
    """Scene overrides (``section.key=value``) besides the resolution and the end time."""
    option: str = ""
    """For an option case (the dam break's 'options' group, or a fishway group's MPS options at the
    scene's d0): the option's name and value, e.g. 'numerics.courant=0.2' ('' = default)."""
    label: str = ""
    frames: bool = False
    """Keep the scene's frames (a fishway group always does; the others run without unless asked)."""
    max_steps: int = 0
    """Steps the run may take at most (0: no limit): a run past them is stopped as a runaway (a flow
    gone unstable without blowing up crawls at a tiny time step for hours)."""
    max_speed: float = 0.0
    """m/s: a run whose fastest particle passes this at an output time is stopped as a runaway (0: no
    limit); a blow-up passes it well before its time step collapses."""

    @property
    def id(self) -> str:
        parts = [self.group, self.solver, f"{self.resolution:.6g}"]
        if self.option:
            parts.append(self.option.replace("numerics.", "").replace("=", "-").replace(".", "_"))
        return "__".join(p.replace("/", "_") for p in parts)

    def to_json(self) -> dict:
        return asdict(self)


def run_case(case: Case, root: str | Path) -> dict:
    """Run one case (or read back its finished result); never raises for a failed run."""
    folder = Path(root) / "cases" / case.id
    done = folder / RESULT
    if folder.exists() and scene_changed(case, folder):  # a run of an older scene: kept aside, not lost
        stale = Path(root) / "stale" / f"{case.id}__{time.strftime('%Y%m%dT%H%M%S')}"
        stale.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(folder), str(stale))
    finished = read_result(done)
    if finished is not None:
        return finished
    folder.mkdir(parents=True, exist_ok=True)  # new, or an interrupted attempt: its run resumes
    start = time.perf_counter()
    try:
        measured = _run_mps(case, folder) if case.solver == "mps" else _run_vof(case, folder)
        result = {"status": "completed", **measured}
    except Exception as e:  # noqa: BLE001 - every failure is reported in the table, none is dropped
        result = {"status": "failed", "error": f"{type(e).__name__}: {e}".splitlines()[0][:300],
                  "traceback": traceback.format_exc()[-2000:]}
    result.update(case=case.to_json(), id=case.id, folder=str(folder),
                  elapsed_s=time.perf_counter() - start, host=os.uname().nodename)
    atomic_write(done, json.dumps(result, indent=2))
    return result


def read_result(path: Path) -> dict | None:
    """A finished case's result.json, or None where there is none or it is damaged (run again)."""
    if not path.exists():
        return None
    try:
        return read_json(path, "a sweep case's result", keys=("status",))
    except RunFileError:
        return None


def _mps_sets(case: Case) -> list[str]:
    sets = _scene_sets(case) + [f"geometry.d0={case.resolution!r}"]
    if case.group not in ("plunging", "streaming") and not case.frames:
        sets.append("run.frames=false")
    return sets


def _ran_scene(case: Case, folder: Path) -> Path:
    """Where a finished case keeps the scene it ran (the MPS run folder's or the interFoam case's)."""
    return folder / ("run" if case.solver == "mps" else "case") / "scene.toml"


def scene_changed(case: Case, folder: Path) -> bool:
    """Whether the scene the finished case in ``folder`` ran differs from the one it resolves to
    now (the scene file with the case's overrides), compared as resolved scenes, so edits of
    comments or layout do not count; for interFoam also whether its case was generated in an older
    format (``openfoam_cases._case.CASE_FORMAT``: the generator changed what it computes).  A failed
    case, which may have no run folder, is never stale (``retry_failed`` runs it again)."""
    from fishway import SceneError, load_scene
    from openfoam_cases import CASE_FORMAT

    ran = _ran_scene(case, folder)
    if not ran.exists():
        return False
    if case.solver == "interFoam":
        settings = ran.parent / "case.json"
        try:
            info = read_json(settings, "the case's settings") if settings.exists() else {}
        except RunFileError:
            return True  # a damaged case: run it again
        if info.get("case_format", 1) != CASE_FORMAT[info.get("kind", "periodic")]:  # the periodic pool has no kind
            return True
    sets = _mps_sets(case) if case.solver == "mps" else list(case.sets)
    try:
        now = solved_scene(load_scene(ROOT / case.scene, sets), case.solver)
        then = solved_scene(load_scene(ran), case.solver)
    except SceneError:
        return True  # the old scene no longer even loads: it is certainly not today's
    return now != then


def solved_scene(scene, solver: str) -> str:
    """The scene as ``solver`` ('mps' or 'interFoam') solves it, as TOML text: two runs solve the same
    scene when these agree (comments, layout, a closure the other solver alone runs and, for
    interFoam, MPS's numerics do not count)."""
    tree = scene_file_tree(scene)
    if solver == "interFoam":
        tree.pop("numerics", None)  # MPS's numerics: the interFoam case is generated without them
    turb = tree.get("effects", {}).get("turbulence")
    # The closure as the solver runs it: none if it is the other's alone; who else runs it is not its.
    if isinstance(turb, dict) and solver not in turb.pop("solvers", ("mps", "interFoam")):
        tree["effects"].pop("turbulence")
    return dump_toml(tree)


def _scene_sets(case: Case) -> list[str]:
    return [*case.sets, f"run.end_time={case.end_time!r}"]


def _run_mps(case: Case, folder: Path) -> dict:
    import numba

    from fishway import RELEASE_SHIFT_T, front_error
    from mps import Simulation, load_scene

    numba.set_num_threads(THREADS_PER_CASE)
    fishway = case.group in ("plunging", "streaming")
    scene = load_scene(ROOT / case.scene, _mps_sets(case))
    warm = Simulation(scene, log=lambda m: None)
    warm.step(warm.nominal_dt())  # compile / cache load, untimed
    del warm
    run = folder / "run"
    with open(folder / "log.mps", "a") as logf:
        log = lambda m: print(m, file=logf, flush=True)  # noqa: E731
        if (run / "scene.toml").exists():  # an interrupted attempt of this scene: resumed (wall time summed)
            sim = Simulation.resume(run, log=log)
        else:
            sim = Simulation.start(scene, run, force=True, log=log)
        summary = _run_within(sim, case.max_steps, case.max_speed)
    if summary["status"] != "completed":
        raise RuntimeError(f"MPS run ended {summary['status']}")
    out = {
        "wall_time_s": summary["wall_time_s"],
        "particles": summary["particles"]["fluid"],
        "steps": summary["steps"],
        "threads": numba.get_num_threads(),
        "ppe_mean_iterations": summary["ppe"]["mean_iterations"],
        "ppe_failures": summary["ppe"]["failures"],
        "run": str(folder / "run"),
        **soundness(sim.rows),
    }
    if fishway:
        from mps import analyse_run

        fw = analyse_run(folder / "run", log=lambda m: None)
        out.update(_fishway_measures(fw))
    elif "front_x" in sim.rows[0]:
        rows = sim.rows
        t = [r["t"] for r in rows]
        front = [r["front_x"] for r in rows]
        a = _column_width(scene)
        g = math.hypot(*scene.effects.gravity.acceleration)
        out.update(front_error_rms_a=front_error(t, front, a, g)["rms"],
                   front_error_rms_a_shifted=front_error(t, front, a, g, shift=RELEASE_SHIFT_T)["rms"],
                   front_t=t, front_Z=[f / a for f in front])
    return out


RUNAWAY = "runaway"


def _run_within(sim, max_steps: int, max_speed: float = 0.0) -> dict:
    """``sim.run()``, in fortieths of the run when ``max_steps`` or ``max_speed`` is set, stopped with a
    RuntimeError naming ``RUNAWAY`` once the steps pass ``max_steps`` or an output row's fastest
    particle passes ``max_speed``."""
    if not (max_steps or max_speed):
        return sim.run()
    end = sim.scene.run.end_time
    checked = 0
    while True:
        # at least one output interval: run() stops at the last output time before ``until``
        summary = sim.run(until=min(sim.t + max(end / 40, sim.scene.run.output_interval), end))
        rows, checked = sim.rows[checked:], len(sim.rows)
        fastest = max((r for r in rows if math.isfinite(r["max_speed"])), key=lambda r: r["max_speed"], default=None)
        if max_speed and fastest is not None and fastest["max_speed"] > max_speed:
            raise RuntimeError(f"{RUNAWAY}: the fastest particle at {fastest['max_speed']:.3g} m/s at t = "
                               f"{fastest['t']:.4g} s, past the case's {max_speed:.3g} m/s")
        if summary["status"] != "running":
            return summary
        if max_steps and sim.steps > max_steps:
            raise RuntimeError(f"{RUNAWAY}: {sim.steps} steps by t = {sim.t:.4g} s, past the case's {max_steps} "
                               f"(dt {sim._dt_last:.3g} s)")


def soundness(rows: list[dict]) -> dict:
    """A run's soundness from its output rows: the most particles lost (escaped) and inside walls at
    any output time, rows with a non-finite particle, and the time-mean particle-scale pressure noise
    (Pa, ``mps._diagnostics.pressure_noise``) over the rows after t = 0."""
    later = [r for r in rows if r["t"] > 0] or rows
    return {"lost_particles": max(int(r.get("escaped", 0)) for r in rows),
            "wall_penetrations": max(int(r.get("wall_penetrations", 0)) for r in rows),
            "nan_rows": sum(1 for r in rows if int(r.get("nonfinite", 0)) > 0),
            "pressure_noise_pa": float(sum(r.get("pressure_noise", 0.0) for r in later) / len(later))}


def _column_width(scene) -> float:
    return max(r.x[1] for r in scene.geometry.fluid) - min(r.x[0] for r in scene.geometry.fluid)


def _fishway_measures(s: dict) -> dict:
    keys = ("q_crest", "q_mid_pool", "q_spread_1s", "Qt", "regime", "R", "u_crest", "surface_x", "surface_mean",
            "surface_std", "x_impact")
    return {k: s.get(k) for k in keys}


def _run_vof(case: Case, folder: Path) -> dict:
    from openfoam_cases import build_case
    from openfoam_cases import run_case as run_foam

    c = folder / "case"
    if not (c / "case.json").exists():  # else an interrupted attempt of this scene: resumed
        if c.exists():
            shutil.rmtree(c)  # a build cut short
        c = build_case(ROOT / case.scene, case.resolution, c, list(case.sets), case.end_time)
    s = run_foam(c, np=1, progress=False, log=lambda m: None)
    out = {"wall_time_s": s["wall_time_s"], "cells": s["cells"], "threads": 1, "run": str(c)}
    if case.group in ("plunging", "streaming"):
        out.update(_fishway_measures(s))
    else:
        from ._report import _series

        rows = _series(c / "series.csv")
        a = s["column_width"]
        out.update(front_error_rms_a=s["front_error_rms_a"], front_error_rms_a_shifted=s["front_error_rms_a_shifted"],
                   front_t=[r["t"] for r in rows], front_Z=[r["front_x"] / a for r in rows])
    return out


def execute(cases: list[Case], root: str | Path, workers: int | None = None, scheduler: str | None = None,
            retry_failed: bool = False, progress: bool = True, label: str = "sweep") -> list[dict]:
    """Run every case (finished ones are read back) and return their results in the cases' order.

    Locally: a process pool of ``workers`` (default: the number of cores).  With ``scheduler``
    (``tcp://host:port``): the cases go to that Dask cluster (``dask.distributed``); the folder
    ``root`` must then be one the workers see (a shared file system)."""
    root = Path(root)
    (root / "cases").mkdir(parents=True, exist_ok=True)
    started = now_utc()
    threads = {"numba_per_case": THREADS_PER_CASE, "workers": workers or os.cpu_count() or 1}

    def record(ended: str | None, done: int) -> None:  # the sweep's own; each case's run folder has its own
        write_provenance(root, provenance(label, started, ended, threads=threads, extra={
            "cases": len(cases), "finished": done, "scheduler": scheduler, "case_ids": [c.id for c in cases]}))

    record(None, 0)
    if retry_failed:
        for c in cases:
            f = root / "cases" / c.id / RESULT
            if (read_result(f) or {}).get("status") == "failed":
                f.unlink()
    results: dict[str, dict] = {}
    todo = []
    for c in cases:
        f = root / "cases" / c.id / RESULT
        finished = read_result(f)
        if finished is not None and not scene_changed(c, f.parent):
            results[c.id] = finished
        else:
            todo.append(c)  # run_case moves a finished case of an older scene to stale/ first
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(todo), unit="case", desc=label)
    # The costliest cases first, so that the pool does not end waiting on one long case.
    todo.sort(key=_cost_guess, reverse=True)

    def done(case: Case, result: dict) -> None:
        results[case.id] = result
        if bar is not None:
            bar.set_postfix_str(f"{case.id}: {result['status']}", refresh=False)
            bar.update(1)

    dispatch(run_case, todo, str(root), workers, scheduler, done, key=lambda c: f"fishway-{c.id}")
    if bar is not None:
        bar.close()
    record(now_utc(), len(results))
    return [results[c.id] for c in cases]


def dispatch(fn, items: list, root: str, workers: int | None, scheduler: str | None, done, key) -> None:
    """``fn(item, root)`` for every item, one process per core (``workers``: how many; 1 runs them
    here in turn) or on the Dask cluster at ``scheduler``; ``done(item, result)`` as each ends, in
    the order they end.  A worker lost (killed, out of memory) gives a failed result naming it."""
    def lost(item, e: Exception) -> dict:
        return {"status": "failed", "error": f"worker: {type(e).__name__}: {e}"[:300],
                "id": getattr(item, "id", key(item)), "case": item.to_json()}

    if not items:
        return
    if scheduler:
        from distributed import Client
        from distributed import as_completed as dask_as_completed

        with Client(scheduler) as client:
            futures = {client.submit(fn, it, root, pure=False, key=key(it)): it for it in items}
            for fut in dask_as_completed(futures):
                try:
                    done(futures[fut], fut.result())
                except Exception as e:  # noqa: BLE001 - still reported
                    done(futures[fut], lost(futures[fut], e))
        return
    n = workers or os.cpu_count() or 1
    if n == 1:
        for it in items:
            done(it, fn(it, root))
        return
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(fn, it, root): it for it in items}
        for fut in local_as_completed(futures):
            try:
                done(futures[fut], fut.result())
            except Exception as e:  # noqa: BLE001 - still reported
                done(futures[fut], lost(futures[fut], e))


def _cost_guess(c: Case) -> float:
    """Relative cost for the ordering only: cells or particles times steps ~ h^-3 in 2D."""
    return c.end_time / c.resolution ** 3 * (5.0 if c.solver == "interFoam" else 1.0)


def span(results: list[dict]) -> dict:
    """When the sweep's cases ran (from their result files): first start to last finish, and the
    sum of the cases' own times (core-seconds, meshing included), over every call that ran them."""
    done = [(Path(r["folder"]) / "result.json", r) for r in results if r.get("folder") and r.get("elapsed_s")]
    done = [(p.stat().st_mtime, r) for p, r in done if p.exists()]
    if not done:
        return {}
    start = min(m - r["elapsed_s"] for m, r in done)
    return {"sweep_span_s": max(m for m, _ in done) - start,
            "cases_elapsed_sum_s": sum(r["elapsed_s"] for _, r in done)}
