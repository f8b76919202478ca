"""Benchmark: the MPS dam break at several resolutions -> bench/results.json.

Each level runs the first steps of the collapse from rest (the column starts to fall, the
pressure solve is warm-started from the last step) after one untimed warm-up step that keeps the
numba compile out of the figures.  Particle-steps count fluid + wall particles (those the step
updates or solves for); dummies are excluded.  Run: ``make bench`` or
``python -m bench.bench_dam_break --out bench/results.json [--levels 12 24 ...]``.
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

from mps import Simulation, load_scene

ROOT = Path(__file__).resolve().parent.parent

A = 0.146  # m, column width in scenes/dam_break.toml


def bench_level(across: int, steps: int, solver: str | None = None, repeats: int = 1) -> dict:
    """One level's figures from ``repeats`` runs back to back (``median_run``)."""
    return median_run([_one_level_run(across, steps, solver) for _ in range(max(1, repeats))])


def median_run(runs: list[dict]) -> dict:
    """Runs of one level from the same initial state (the same steps and iterations each time; only
    the wall time differs): the run with the median wall time, with every run's ms per step.  The
    machine's memory speed drifts by tens of percent within minutes (docs/speed.md), and the
    largest level, whose matrix streams from memory, feels it most: one run per level moved the
    cost growth from 1.36x to 1.71x between two runs of the whole bench."""
    runs = sorted(runs, key=lambda r: r["wall_s"])
    out = dict(runs[len(runs) // 2])
    out["repeats"] = len(runs)
    out["ms_per_step_runs"] = [r["ms_per_step"] for r in runs]
    return out


def _one_level_run(across: int, steps: int, solver: str | None) -> dict:
    sets = [f"geometry.d0={A / across!r}", "run.frames=false"]
    if solver:
        sets.append(f"numerics.pressure.solver={solver!r}")
    s = load_scene(ROOT / "scenes" / "dam_break.toml", sets)
    sim = Simulation(s)
    sim.step(sim.nominal_dt())  # warm-up: compile (or load the numba cache) outside the timing
    sim.timers.clear()
    ppe0 = dict(sim.ppe)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(sim.nominal_dt())
    wall = time.perf_counter() - t0
    shares = {k: v[0] / wall for k, v in sim.timers.items() if not k.startswith("effect.")}
    solves = sim.ppe["solves"] - ppe0["solves"]
    its = sim.ppe["iterations"] - ppe0["iterations"]
    return {
        "particles_across_column": across,
        "fluid": sim.n_fluid,
        "solved_particles": sim.n_solve,
        "total_particles": sim.n_total,
        "steps": steps,
        "simulated_time_s": sim.t,
        "wall_s": wall,
        "ms_per_step": 1e3 * wall / steps,
        "particle_steps_per_second": sim.n_solve * steps / wall,
        "ns_per_particle_step": 1e9 * wall / (sim.n_solve * steps),
        "time_share": {
            "neighbour_search": shares.get("neighbours", 0.0),
            "ppe_assembly": shares.get("ppe_assembly", 0.0),
            "ppe_solve": shares.get("ppe_solve", 0.0),
            "predict": shares.get("predict", 0.0),
            "collision": shares.get("collision", 0.0),
            "detect_surface": shares.get("detect_surface", 0.0),
            "correct": shares.get("correct", 0.0),
        },
        "ppe_mean_iterations": its / solves if solves else 0.0,
        "ppe_max_residual": sim.ppe["max_residual"],
        "ppe_solver": s.numerics.pressure.solver,
        "ppe_rtol": s.numerics.pressure.rtol,
    }


def _write(out: Path, data: dict) -> None:
    """Atomic write of the results file."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "bench" / "results.json"))
    ap.add_argument("--levels", type=int, nargs="*", default=[12, 24, 48, 80, 140, 230],
                    help="particles across the column width a")
    ap.add_argument("--steps", type=int, default=None,
                    help="steps per level (default: 300 below 1k particles, fewer as levels grow)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="sweeps over the levels; each level's median run is reported (default 3)")
    ap.add_argument("--solver", default=None,
                    help="a registered pressure solver other than the scene's: written under "
                         "mps_dam_break_solvers.<name>, the main figures are left as they are")
    args = ap.parse_args(argv)
    # The repeats sweep all levels in turn, so that each level's median spans the whole bench's
    # time and a slow spell of the machine does not land on one level alone.
    runs: dict[int, list[dict]] = {n: [] for n in args.levels}
    for k in range(max(1, args.repeats)):
        for n in args.levels:
            steps = args.steps or (300 if n <= 16 else 150 if n <= 50 else 60 if n <= 100 else 20)
            r = _one_level_run(n, steps, args.solver)
            runs[n].append(r)
            print(f"  sweep {k + 1}/{args.repeats}: {r['solved_particles']} particles {r['ms_per_step']:.2f} ms/step",
                  flush=True)
    rows = []
    for n in args.levels:
        r = median_run(runs[n])
        rows.append(r)
        print(f"{r['solved_particles']:7d} particles  {r['ms_per_step']:8.2f} ms/step "
              f"({' / '.join(f'{m:.2f}' for m in r['ms_per_step_runs'])})  "
              f"{r['particle_steps_per_second'] / 1e3:7.0f} k particle-steps/s  "
              f"PPE {r['ppe_mean_iterations']:5.1f} it ({100 * r['time_share']['ppe_solve']:.0f} % solve, "
              f"{100 * r['time_share']['ppe_assembly']:.0f} % assembly, "
              f"{100 * r['time_share']['neighbour_search']:.0f} % neighbours)", flush=True)
    cost = [r["ns_per_particle_step"] for r in rows]
    out = Path(args.out)
    existing = json.loads(out.read_text()) if out.exists() else {}
    if args.solver:
        existing.setdefault("mps_dam_break_solvers", {})[args.solver] = {
            "what": "as mps_dam_break, with this pressure solver", "levels": rows,
            "numba_threads": numba.get_num_threads()}
        _write(out, existing)
        print(f"written {out} (mps_dam_break_solvers.{args.solver})")
        return 0
    existing["mps_dam_break"] = {
        "what": "first steps of the MPS dam break from rest, per resolution, the median of `repeats` runs; "
                "see bench/bench_dam_break.py",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
        "numba_threads": numba.get_num_threads(),
        "levels": rows,
        "cost_growth_smallest_to_largest": cost[-1] / cost[0] if cost else None,
        "targets": {
            "particle_steps_per_second_at_600": 3.0e5,
            "particle_steps_per_second_at_5k": 4.0e5,
            "particle_steps_per_second_at_16k": 2.5e5,
            "cost_growth_1e3_to_1e5_below": 1.5,
        },
    }
    _write(out, existing)
    print(f"cost per particle-step grows {existing['mps_dam_break']['cost_growth_smallest_to_largest']:.2f}x "
          f"from {rows[0]['solved_particles']} to {rows[-1]['solved_particles']} particles; written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
