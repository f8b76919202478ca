"""The level sweeps of the regime map (issue 36): one branch is one solver's pool at one slope,
its water raised level by level from a plunging state to a streaming one and lowered back, each
level starting from the developed state of the one before (``mps.step_water``,
``openfoam_cases.build_level_case``: water added or removed in L/2 < x < L - t_w, away from the jet).

A branch's levels run in turn in ``ROOT/branches/<branch>/<nn>_<rising|falling>_<k>/``, each
writing ``result.json`` as its last act; a level with one is finished and read back, so an
interrupted sweep resumes at the level it stopped in (whose own run resumes from its checkpoint or
latest time folder).  A branch whose settings changed since its levels ran (``branch.json``) is
moved to ``ROOT/stale/`` and run again.  A level whose flow has not settled over its window (the
drift test of ``fishway.steady_window``) is continued at the same water, up to the branch's
``extensions`` times, and measured on its last continuation.  The branches are independent: one per core, or on
a Dask cluster (``compare._sweep.dispatch``).

Repeats: repeat r > 0 starts its first level with a random velocity of up to ``PERTURBATION`` m/s
on the water (seed r), so that the chaotic flow takes another path; the spread of the transition
over repeats is the run-to-run scatter hysteresis is judged against.
"""

from __future__ import annotations

import json
import math
import shutil
import time
import traceback
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path

import numpy as np

from fishway import RunDirectory, atomic_write, load_scene, read_csv_rows, read_json, surface_shape

from ._sweep import RESULT, ROOT, THREADS_PER_CASE, read_result

PERTURBATION = 1e-3
"""m/s: the largest random velocity of a repeat's start (a hundredth of the crest velocity's
scale would do; this is well below any flow speed and above round-off)."""


@dataclass(frozen=True)
class Branch:
    """One solver's level sweep at one slope (module docstring)."""

    solver: str
    """'mps' or 'interFoam'."""
    slope: float
    repeat: int = 0
    scene: str = "scenes/plunging.toml"
    resolution: float = 0.01
    """d0 (MPS) = dx (interFoam), m."""
    base_fill: float = 0.17
    """m: the still water of the first level, which starts from rest (the seed's plunging pool
    holds 0.18 m)."""
    area_step: float = 0.006
    """m^2 per unit width of water added (rising) or removed (falling) between levels (1 cm over
    the 0.6 m pool)."""
    levels: int = 8
    """Steps of each branch: the rising branch has levels 0..levels, the falling levels-1..0."""
    base_time: float = 18.0
    """s: the first level's run (from rest)."""
    base_developed: float = 10.0
    """s: the earliest averaging start of the first level."""
    level_time: float = 12.0
    """s: each later level's run (from the state before)."""
    level_developed: float = 3.0
    """s: the earliest averaging start of a later level (about one flow-through after the step)."""
    sets: tuple[str, ...] = ()
    """Scene overrides besides slope, fill, times and resolution."""
    extensions: int = 1
    """Continuations (each of ``level_time``) of a level that has not settled."""

    @property
    def id(self) -> str:
        return f"{self.solver}__slope_{self.slope:.6g}__repeat_{self.repeat}"

    def to_json(self) -> dict:
        return asdict(self)

    def plan(self) -> list[tuple[str, int]]:
        """(branch, level) in the order they run: rising 0..levels, then falling levels-1..0."""
        rising = [("rising", k) for k in range(self.levels + 1)]
        return rising + [("falling", k) for k in range(self.levels - 1, -1, -1)]

    def level_sets(self, first: bool) -> list[str]:
        end, dev = (self.base_time, self.base_developed) if first else (self.level_time, self.level_developed)
        return [*self.sets, f"fishway.slope={self.slope!r}", f"fishway.fill_depth={self.base_fill!r}",
                f"run.end_time={end!r}", f"fishway.developed_from={dev!r}"]


def same_settings(ran: dict, branch: Branch) -> bool:
    """Whether a branch folder's ``branch.json`` is of ``branch``: a setting added since, absent
    from it, counts at its default (the levels ran as the default says)."""
    defaults = {f.name: f.default for f in fields(Branch) if f.default is not MISSING}
    ran = {k: tuple(v) if isinstance(v, list) else v for k, v in ({**defaults, **ran}).items()}
    return ran == {k: tuple(v) if isinstance(v, list) else v for k, v in asdict(branch).items()}


def level_name(i: int, branch: str, k: int, extension: int = 0) -> str:
    return f"{i:02d}_{branch}_{k}" + (f"_more{extension}" if extension else "")


def run_branch(branch: Branch, root: str | Path) -> dict:
    """Run (or read back) every level of ``branch`` in turn; never raises for a failed level (the
    branch stops there and says so)."""
    import numba

    numba.set_num_threads(THREADS_PER_CASE)
    folder = Path(root).resolve() / "branches" / branch.id  # absolute: the results name their run folders
    spec = folder / "branch.json"
    if spec.exists() and not same_settings(json.loads(spec.read_text()), branch):
        stale = Path(root) / "stale" / f"{branch.id}__{time.strftime('%Y%m%dT%H%M%S')}"
        stale.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(folder), str(stale))
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write(spec, json.dumps(branch.to_json(), indent=2))
    levels, previous, status, error = [], None, "completed", None
    for i, (side, k) in enumerate(branch.plan()):
        area = 0.0 if i == 0 else branch.area_step * (1 if side == "rising" else -1)
        for ext in range(branch.extensions + 1):
            lf = folder / level_name(i, side, k, ext)
            res = run_level(branch, lf, previous, area if ext == 0 else 0.0, first=(i == 0 and ext == 0),
                            tags={"branch": side, "level": k, "index": i, "extension": ext})
            previous = res.get("run")
            if res["status"] != "completed" or (res.get("steady_state") or {}).get("settled", True):
                break
        levels.append(res)
        if res["status"] != "completed":
            status, error = "failed", f"{lf.name}: {res.get('error')}"
            break
    return {"status": status, "error": error, "branch": branch.to_json(), "id": branch.id, "levels": levels}


def run_level(branch: Branch, folder: Path, previous: str | None, area: float, first: bool, tags: dict) -> dict:
    """One level in ``folder`` (read back where finished): its run from ``previous``'s last state
    with ``area`` m^2 stepped (or, ``first``, from the scene's rest), then its measures, with
    ``tags`` (which side, level, place in the branch, continuation) recorded beside them."""
    finished = read_result(folder / RESULT)
    if finished is not None:
        return finished
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        run = _mps_level if branch.solver == "mps" else _vof_level
        result = {"status": "completed", **run(branch, folder, previous, area, first)}
    except Exception as e:  # noqa: BLE001 - the branch reports it and stops
        result = {"status": "failed", "error": f"{type(e).__name__}: {e}".splitlines()[0][:300],
                  "traceback": traceback.format_exc()[-2000:]}
    result.update(tags, folder=str(folder), elapsed_s=time.perf_counter() - start, area_step=area)
    atomic_write(folder / RESULT, json.dumps(result, indent=2))
    return result


def _perturbed(vel: np.ndarray, branch: Branch) -> np.ndarray:
    if branch.repeat == 0:
        return vel
    rng = np.random.default_rng(branch.repeat)
    return vel + PERTURBATION * rng.uniform(-1.0, 1.0, vel.shape)


def _mps_level(branch: Branch, folder: Path, previous: str | None, area: float, first: bool) -> dict:
    from mps import Simulation, analyse_run, step_water
    from mps import load_scene as load_mps_scene

    scene = load_mps_scene(ROOT / branch.scene, [*branch.level_sets(first), f"geometry.d0={branch.resolution!r}"])
    run = folder / "run"
    log_file = open(folder / "log.mps", "a")  # noqa: SIM115 - closed below
    log = lambda m: print(m, file=log_file, flush=True)  # noqa: E731
    try:
        if (run / "scene.toml").exists():  # an interrupted attempt: resumed
            sim = Simulation.resume(run, log=log)
        else:
            if first:
                rest = Simulation(scene, log=lambda m: None)
                pos, vel = rest.pos[: rest.n_fluid].copy(), rest.vel[: rest.n_fluid].copy()
                origin = "the scene's water at rest"
                del rest
            else:
                last = _last_frame(Path(previous))
                water = step_water(last, scene.fishway, branch.resolution, round(area / branch.resolution**2))
                pos, vel = water.pos, water.vel
                origin = f"{previous} at t = {last.t:g} s, {area:+g} m^2"
            sim = Simulation.start(scene, run, force=True, log=log, initial=(pos, _perturbed(vel, branch) if first
                                                                              else vel, origin))
        summary = sim.run()
    finally:
        log_file.close()
    if summary["status"] != "completed":
        raise RuntimeError(f"MPS run ended {summary['status']}")
    fw = analyse_run(run, log=lambda m: None)
    return {"run": str(run), "wall_time_s": summary["wall_time_s"],
            **measures(fw, run / "series.csv", scene.fishway, branch.resolution)}


def _last_frame(run: Path):
    snap = None
    for snap in RunDirectory(run).read_frames():  # noqa: B007 - the last one is wanted
        pass
    if snap is None:
        raise FileNotFoundError(f"{run}: no frame to start the next level from")
    return snap


def _vof_level(branch: Branch, folder: Path, previous: str | None, area: float, first: bool) -> dict:
    from openfoam_cases import build_level_case
    from openfoam_cases import run_case as run_foam

    case = folder / "case"
    if not (case / "case.json").exists():
        if case.exists():
            shutil.rmtree(case)  # a build cut short
        build_level_case(ROOT / branch.scene, branch.resolution, case, previous, area, branch.level_sets(first),
                         perturb=PERTURBATION if first and branch.repeat else 0.0, seed=branch.repeat)
    s = run_foam(case, np=1, progress=False, log=lambda m: None)
    return {"run": str(case), "wall_time_s": s["wall_time_s"],
            **measures(s, case / "series.csv", load_scene(case / "scene.toml").fishway, branch.resolution)}


def measures(fw: dict, series: Path, pool, spacing: float) -> dict:
    """What the map needs of a level's measures (the MPS run's fishway.json or the interFoam case's
    summary.json, the same keys) and of its series: the water it held over the averaging window;
    and the shape of the surface averaged over the whole window (``fishway.surface_shape``), for a
    level too short for one regime window (a slow pool's flow-through time is long)."""
    steady = fw.get("steady_state") or {}
    t0 = steady.get("start_s", -math.inf)
    rows = read_csv_rows(series, "a run's series")
    area = [float(r["water_area"]) if r.get("water_area") not in (None, "") else float(r["in_span"]) * spacing**2
            for r in rows if float(r["t"]) >= t0 - 1e-9 and (r.get("water_area") or r.get("in_span")) not in (None, "")]
    windows = fw.get("regime_windows") or {}
    return {"water_area": float(np.mean(area)) if area else None, "q_crest": fw.get("q_crest"), "Qt": fw.get("Qt"),
            "Qt_resolution": qt_resolution(fw),
            "R": fw.get("R"), "regime": fw.get("regime"),
            "steady_state": {k: steady.get(k) for k in ("start_s", "settled")},
            "plunging_fraction": windows.get("plunging_fraction"), "regime_over_time": windows.get("regime_over_time"),
            "nappe_fraction": windows.get("nappe_fraction"), "window_s": windows.get("window_s"),
            "windows": windows.get("windows", []), "disagreeing_windows": windows.get("disagreeing_windows", []),
            "surface_over_window": _surface_over_window(fw, pool, spacing)}


def qt_resolution(fw: dict) -> float | None:
    """What a level's mean Qt cannot resolve from its own averaging window: the larger of its
    standard error (the spread of its 1 s discharge means over the root of their number,
    ``q_spread_1s``, ``developed_period_s``) and the drift between the window's halves (the drift
    test's relative change of the crest discharge, ``steady_state``) times Qt."""
    spread, period, q, qt = fw.get("q_spread_1s"), fw.get("developed_period_s"), fw.get("q_crest"), fw.get("Qt")
    if spread is None or not period or not q or qt is None:
        return None
    se = qt * spread / q / math.sqrt(max(int(period[1] - period[0]), 1))
    drift = (((fw.get("steady_state") or {}).get("drift") or {}).get("q_crest") or {}).get("relative_change")
    return float(max(se, abs(drift) * abs(qt) if drift is not None and math.isfinite(drift) else 0.0))


def _surface_over_window(fw: dict, pool, spacing: float) -> str | None:
    if not fw.get("surface_x"):
        return None
    eta = np.array([np.nan if v is None else v for v in fw["surface_mean"]], float)
    return surface_shape(np.asarray(fw["surface_x"], float), eta, pool, spacing)["shape"]


def read_branch(root: Path, branch: Branch) -> dict | None:
    """A branch's levels as far as they have run (for the report of a partial sweep)."""
    folder = Path(root) / "branches" / branch.id
    if not folder.exists():
        return None
    last: dict[int, dict] = {}  # a level's last continuation is its measure
    for f in sorted(folder.glob("*/" + RESULT)):
        r = read_json(f, "a level's result", keys=("status", "index", "extension"))
        if r["index"] not in last or r["extension"] > last[r["index"]]["extension"]:
            last[r["index"]] = r
    return {"levels": [last[i] for i in sorted(last)]}


def water_scene(branch: Branch):
    """The branch's scene (its first level's), for the pool's geometry."""
    return load_scene(ROOT / branch.scene, branch.level_sets(True))
