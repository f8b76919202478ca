"""Benchmark: the full 24 s fishway runs (plunging, streaming) -> bench/fishway.json.

Each scene runs whole, frames off (the solver alone), after a warm-up step that keeps the numba
compile out of the figures.  Targets (issue 3): plunging under 60 s, streaming under 4 minutes on
the 2-core development machine.  Run: ``make bench`` or
``python -m bench.bench_fishway --out bench/fishway.json [--scenes plunging] [--end-time 24] [--repeats 3]``.

This machine's speed varies by up to a third from one minute to the next (a virtual machine
among others), so ``--repeats`` runs each scene several times: ``wall_s`` is the median run's
wall time (the target is judged on it), ``wall_s_runs`` every run's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numba

from fishway import atomic_write, now_utc, provenance
from mps import Simulation, load_scene

ROOT = Path(__file__).resolve().parent.parent

TARGET_S = {"plunging": 60.0, "streaming": 240.0}


def bench_scene(name: str, end_time: float, repeats: int = 1) -> dict:
    """The scene ``repeats`` times; the median run's figures, with every run's wall time."""
    runs = sorted((_run_once(name, end_time) for _ in range(repeats)), key=lambda r: r["wall_s"])
    median = dict(runs[(len(runs) - 1) // 2])
    median["wall_s_runs"] = [r["wall_s"] for r in runs]
    return median


def _run_once(name: str, end_time: float) -> dict:
    s = load_scene(ROOT / "scenes" / f"{name}.toml", ["run.frames=false", f"run.end_time={end_time!r}"])
    warm = Simulation(s)
    warm.step(warm.nominal_dt())  # compile / load the numba cache outside the timing
    sim = Simulation(s)
    t0 = time.perf_counter()
    summary = sim.run()
    wall = time.perf_counter() - t0
    target = TARGET_S[name] * end_time / 24.0
    turb = s.effects.turbulence_for("mps")
    return {
        "scene": name,
        "turbulence": "laminar" if turb is None else turb.model,
        "gradient": s.numerics.gradient,
        "gradient_correction": s.numerics.gradient_correction,
        "measured": time.strftime("%Y-%m-%d"),
        "simulated_s": sim.t,
        "wall_s": wall,
        "target_wall_s": target,
        "meets_target": wall < target,
        "steps": sim.steps,
        "fluid": sim.n_fluid,
        "solved_particles": sim.n_solve,
        "particle_steps_per_second": sim.n_solve * sim.steps / wall,
        "ms_per_step": 1e3 * wall / sim.steps,
        "ppe_rtol": s.numerics.pressure.rtol,
        "ppe_mean_iterations": summary["ppe"]["mean_iterations"],
        "time_shares": summary["time_shares"],
        "status": summary["status"],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "bench" / "fishway.json"))
    ap.add_argument("--scenes", nargs="+", default=["plunging", "streaming"])
    ap.add_argument("--end-time", type=float, default=24.0)
    ap.add_argument("--repeats", type=int, default=1, help="runs of each scene (the median is reported)")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats: must be at least 1, got {args.repeats}")
    results, started = [], now_utc()
    for name in args.scenes:
        r = bench_scene(name, args.end_time, args.repeats)
        results.append(r)
        runs = ", ".join(f"{w:.1f}" for w in r["wall_s_runs"])
        print(f"{name}: {r['wall_s']:.1f} s wall for {r['simulated_s']:.1f} s ({r['steps']} steps, "
              f"{r['particle_steps_per_second']:.0f} particle-steps/s; runs {runs} s); "
              f"target {r['target_wall_s']:.0f} s: {'met' if r['meets_target'] else 'NOT met'}", flush=True)
    # The scenes not run this time keep their last figures (each result says when it was measured).
    path = Path(args.out)
    kept = json.loads(path.read_text()).get("results", []) if path.exists() else []
    ran = {r["scene"] for r in results}
    out = {
        "benchmark": "fishway_24s",
        "machine": {"cpus": os.cpu_count(), "numba_threads": numba.get_num_threads(),
                    "python": platform.python_version(), "numba": numba.__version__},
        "results": [r for r in kept if r.get("scene") not in ran] + results,
        "provenance": provenance("bench_fishway", started, now_utc(), threads={"numba": numba.get_num_threads()}),
    }
    atomic_write(path, json.dumps(out, indent=2) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
