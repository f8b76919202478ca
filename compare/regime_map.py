"""python -m compare.regime_map [--out results/regime_map] [--repeats N] [--slopes S ...] [--solvers ...]
[--workers N] [--scheduler ADDR]

The regime map (issue 36): for each solver and slope, the periodic pool's water raised level by level
from a plunging state to a streaming one and lowered back (``compare._regime_runs``: each level from
the developed state of the one before), each branch repeated from a perturbed start; then per
branch the transition Qt, the transitional band and, against the scatter over repeats, hysteresis
(``compare._regime_map``).  Writes OUT/report.md, OUT/regime_map.json and OUT/regime_map.png.  The
branches are independent: one per core with one numba thread and one MPI rank, or on a Dask
cluster (``--scheduler``, a folder its workers see); finished levels are reused, so the same
command resumes an interrupted sweep.  ``--report-only``: the report of what has run so far.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fishway import SceneError, atomic_write, positive_float, positive_int, run_command, write_json
from openfoam_cases import CaseError, FoamError

from ._regime_map import gather_map, map_picture, report_markdown
from ._regime_runs import Branch, read_branch, run_branch, water_scene
from ._sweep import dispatch, span

SLOPES = (0.1, 1 / 15, 0.05)
"""The seed's slopes 1/10 and 1/15 and one more, 1/20, all with the plunging scene's pool."""
SOLVERS = ("mps", "interFoam")
REPEATS = 2
"""Each branch twice: as it starts, and from a perturbed start (the scatter hysteresis is judged by)."""


def branches(solvers=SOLVERS, slopes=SLOPES, repeats: int = REPEATS, **settings) -> list[Branch]:
    """Every branch of the map: the first repeats first, so a partial sweep has every slope once."""
    return [Branch(solver, float(s), repeat=r, **settings) for r in range(repeats) for solver in solvers
            for s in slopes]


def run_map(out: Path, todo: list[Branch], workers: int | None, scheduler: str | None, progress: bool = True) -> list:
    """Run every branch (finished levels read back) and return their results in ``todo``'s order."""
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="branch", desc="regime map")

    def done(b: Branch, result: dict) -> None:
        # A worker lost (killed, interrupted) gives no levels: the branch's folder still has them.
        results[b.id] = {**(read_branch(out, b) or {"levels": []}), **result} if "levels" not in result else result
        results[b.id].update(branch=b.to_json(), id=b.id)
        if bar is not None:
            bar.set_postfix_str(f"{b.id}: {result['status']}", refresh=False)
            bar.update(1)

    # The first repeat of every branch, slope by slope (the seed's first), then the next: a sweep cut
    # short has whole slopes, and the scatter of the first slope's both solvers soonest.
    order = sorted(todo, key=lambda b: (b.repeat, _slope_rank(b.slope), b.solver))
    dispatch(run_branch, order, str(out), workers, scheduler, done, key=lambda b: f"regime-{b.id}")
    if bar is not None:
        bar.close()
    return [results[b.id] for b in todo]


def _slope_rank(slope: float) -> int:
    near = [k for k, s in enumerate(SLOPES) if abs(s - slope) < 1e-9]
    return near[0] if near else len(SLOPES)


def partial(out: Path, todo: list[Branch]) -> list[dict]:
    """What each branch has run so far (the report of a sweep still running)."""
    got = []
    for b in todo:
        r = read_branch(out, b)
        if r is not None:
            whole = len(r["levels"]) == len(b.plan()) and all(lv["status"] == "completed" for lv in r["levels"])
            got.append({"status": "completed" if whole else "running", "error": None, "branch": b.to_json(),
                        "id": b.id, **r})
    return got


def write_report(out: Path, results: list[dict], todo: list[Branch]) -> dict:
    gathered = gather_map(results)
    fw = water_scene(todo[0]).fishway
    b = todo[0]
    settings = {"area_step": b.area_step, "base_fill": b.base_fill, "base_time": b.base_time,
                "level_time": b.level_time, "resolution": b.resolution, "pool_length": fw.pool_length,
                "weir_height": fw.weir_height, "weir_thickness": fw.weir_thickness}
    levels = [lv for r in results for lv in r["levels"]]
    sp = span([{"folder": lv["folder"], "elapsed_s": lv.get("elapsed_s")} for lv in levels if lv.get("folder")])
    gathered.update(settings=settings, span=sp)
    write_json(out / "regime_map.json", gathered)
    map_picture(gathered, out / "regime_map.png")
    atomic_write(out / "report.md", report_markdown(gathered, sp, settings))
    return gathered


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare.regime_map", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/regime_map", help="folder of the branches and the report")
    ap.add_argument("--repeats", type=positive_int, default=REPEATS, help=f"runs of each branch (default {REPEATS})")
    ap.add_argument("--slopes", type=positive_float, nargs="+", default=list(SLOPES), help="slopes S (default "
                    "1/10 1/15 1/20)")
    ap.add_argument("--solvers", nargs="+", choices=SOLVERS, default=list(SOLVERS))
    ap.add_argument("--workers", type=positive_int, default=None, help="local processes (default: the cores)")
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler address (tcp://host:8786)")
    ap.add_argument("--report-only", action="store_true", help="write the report of the levels run so far")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)

    def work() -> int:
        out = Path(a.out)
        todo = branches(a.solvers, a.slopes, a.repeats)
        results = partial(out, todo) if a.report_only else run_map(out, todo, a.workers, a.scheduler,
                                                                    not a.no_progress)
        write_report(out, results, todo)
        failed = [r["id"] for r in results if r["status"] == "failed"]
        print(f"results: {out}/report.md (regime_map.json, regime_map.png; each level in {out}/branches/)")
        if failed:
            print(f"failed or stopped branches (their report rows say where): {', '.join(failed)}; run the same "
                  "command again to go on from the level each stopped in", file=sys.stderr)
        return 1 if failed else 0

    return run_command(work, errors=(SceneError, CaseError, FoamError, FileNotFoundError),
                       resume="run the same command again to go on from the level it stopped in")


if __name__ == "__main__":
    sys.exit(main())
