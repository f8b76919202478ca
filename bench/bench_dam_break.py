"""Benchmark: MPS cost per particle-step by size and thread count -> bench/results.json (``mps_dam_break``).

Every size runs the same simulated window: the dam break of ``scenes/dam_break.toml`` (its numerics
as they stand) from the release to ``WINDOW_S``, after one untimed step (the numba compile or cache
load, the first neighbour list), so every size measures the same phase of the same flow.  Each
(size, threads) pair runs in a process of its own, started with that many numba threads, so its
memory high-water mark is its own.  A run records wall and CPU time, the load average before and
after it, the CPU time every other process on the machine took meanwhile (``/proc/stat``), the thread
count, the CPU model, the PPE's iterations and true relative residual of every timed step, and its
peak resident memory.  A run during which the rest of the machine took more than ``BUSY_CORES``
cores, or whose CPU time fell short of its threads' share of the wall time, is marked ``busy``
and left out of the figures the targets are read from.  Growth is computed by size (the rows
sorted by particle count), not in the order the sizes were given.

Particle-steps count the particles the step updates or solves for (fluid + wall); dummies are
excluded.  Run: ``make bench`` or ``python -m bench.bench_dam_break --out bench/results.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np

from fishway import atomic_write, cpu_model, now_utc, provenance
from mps import Simulation, load_scene

ROOT = Path(__file__).resolve().parent.parent

A = 0.146
"""m, the column width of scenes/dam_break.toml (a x 2a in a tank 4a long)."""
BENCH_TANK_HEIGHT = 5 * A
"""m: the bench's tank is 4a x 5a at every level (the scene's 8a holds the run-up's spray at 0.6 s;
nothing reaches 5a in the bench's window, and the levels stay those benched since 2026-12-23)."""
G = 9.81
"""m/s^2, the scene's gravity: the pressure noise is given against rho g 2a, the column's hydrostatic head."""
SIZES = (1_000, 10_000, 16_000, 100_000, 1_000_000)
"""Solved particles (fluid + wall) of the levels, about: the issue's decades and the 16k of the per-core target."""
THREADS = (1, 2)
WINDOW_S = 0.005
"""s of simulated time from the release: the collapse's first 5 ms, five dt_max steps at 1e3
particles; at 1e6 the foot's first jet brings dt down to 45 us within 3 ms (about 60 steps of
4.7 s on two threads)."""
MIN_WALL_S = 1.0
"""s: a level's window is run from a fresh start as many times as fit (at least once), its median
reported: the small levels' windows take milliseconds."""
BUSY_CORES = 0.25
"""Cores the other processes may take during a run before it is marked busy: a quarter of a core
beside a one-thread run is what the shell and the kernel take on an idle machine here (measured
0.01-0.05), and a second job takes a whole one."""
CPU_SHARE = 0.9
"""A one-thread run whose CPU time is below this share of its wall time is marked busy: it waited
for a core (idle machine: 1.00).  Not applied to more threads, whose share also falls where the
step runs serial parts (CG's vector sweeps below 16k rows): 0.89 at 1e3 on two threads, idle."""
STREAM_SLOWER = 1.15
"""A bench whose median stream calibration is this much above the recorded bench's (same CPU model
and core count) caught a slow phase of the host: it is kept beside the record, not over it
(``--force`` records it).  Measured 2026-12-24: a run at 7.7-10.4 ms (median 8.7) against the
record's 6.1-7.9 (median 6.6) was 1.2-1.8x slower at every size, no process of its own busy; the
same machine's idle runs sit within 10 % of one another."""
TARGETS = {"particle_steps_per_second_at_16k_one_thread": 8.75e5, "cost_growth_1e3_to_1e6_at_most": 1.3,
           "two_thread_speedup_from_16k_at_least": 1.8}
"""Issue 33: 5x MPS-Basic's 175k particle-steps/s at 16k and rtol 1e-6 on one thread; cost per
particle-step flat to 1.3x over three decades; two threads 1.8x one from 16k particles up."""


def across_for(solved: int) -> int:
    """Particles across the column width a for about ``solved`` fluid + wall particles: a x 2a of
    fluid (2 n^2) and two wall layers round a tank 4a x 5a (28 n)."""
    return max(4, round((-28 + math.sqrt(784 + 8 * solved)) / 4))


def busy_seconds() -> float | None:
    """CPU seconds every process on the machine has taken since boot (``/proc/stat``), or None."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return None
    ticks = [int(v) for v in fields]
    idle = ticks[3] + (ticks[4] if len(ticks) > 4 else 0)  # idle + iowait
    busy = sum(ticks[:8]) - idle  # user nice system idle iowait irq softirq steal
    return busy / os.sysconf("SC_CLK_TCK")


def _median_ms(operation, repeats: int) -> float:
    """ms of ``operation(a, b, c)`` on three arrays of 4M doubles (96 MB streamed a call), the median of
    ``repeats`` calls."""
    a, b, c = (np.full(4_000_000, v) for v in (1.0, 2.0, 3.0))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        operation(a, b, c)
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def _numpy_triad(a, b, c):
    np.multiply(a, b, out=a)
    np.add(a, c, out=c)


def stream_calibration_ms(repeats: int = 5) -> float:
    """ms of a fixed memory-bound operation (c = a * b + c over 4M doubles, 96 MB streamed), the median
    of ``repeats``: the machine's speed at the time of a run, beside it, since this machine's memory
    speed drifts with what its neighbours run, which no load figure inside it shows."""
    return _median_ms(_numpy_triad, repeats)


@numba.njit(cache=True, parallel=True)
def _triad(a, b, c):
    for i in numba.prange(a.shape[0]):
        c[i] = a[i] * b[i] + c[i]


def threaded_stream_ms(repeats: int = 5) -> float:
    """ms of the same triad on this process's numba threads (``_median_ms``), after one untimed call
    (the compile or cache load): beside a run, what the machine's main memory gives that many threads
    (a pair loop or matrix product bound by it cannot scale past it)."""
    _triad(*(np.zeros(1) for _ in range(3)))
    return _median_ms(_triad, repeats)


def _rss_bytes() -> int:
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def measure(across: int, threads: int, window: float = WINDOW_S, min_wall: float = MIN_WALL_S) -> dict:
    """The window at ``across`` particles across a with ``threads`` numba threads (in this process,
    whose numba pool must have been started with that many), run from a fresh start as many times
    as fit in ``min_wall`` seconds (at least once): the run of median wall time, with every run's."""
    numba.set_num_threads(threads)
    rss_imports = _rss_bytes()
    runs, spent = [], 0.0
    # The other processes' CPU over all the windows (builds included, which are this process's own):
    # /proc/stat counts in clock ticks, too coarse for one window of a few milliseconds.
    calibration = stream_calibration_ms()  # once a level: the machine's speed before its windows
    threaded = threaded_stream_ms()
    busy0, cpu0, wall0 = busy_seconds(), time.process_time(), time.perf_counter()
    while not runs or spent < min_wall:
        runs.append(_window(across, threads, window))
        spent += runs[-1]["wall_s"]
    wall, cpu, busy1 = time.perf_counter() - wall0, time.process_time() - cpu0, busy_seconds()
    runs.sort(key=lambda r: r["wall_s"])
    out = runs[len(runs) // 2]
    out.update(other_processes_cores=None if busy0 is None or busy1 is None else max(0.0, (busy1 - busy0 - cpu) / wall),
               stream_calibration_ms=calibration, stream_threads_ms=threaded, window_runs=len(runs),
               window_ms_per_step=[r["ms_per_step"] for r in runs],
               peak_rss_bytes=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
               rss_after_imports_bytes=rss_imports)
    return out


def _window(across: int, threads: int, window: float) -> dict:
    scene = load_scene(ROOT / "scenes" / "dam_break.toml",
                       [f"geometry.d0={A / across!r}", f"geometry.tank.height={BENCH_TANK_HEIGHT!r}",
                        "run.frames=false"])
    sim = Simulation(scene)
    sim.step(sim.nominal_dt())  # untimed: compile or cache load, the first neighbour list
    sim.timers.clear()
    start_t, start_steps = sim.t, sim.steps
    iterations, residuals = [], []
    load0 = os.getloadavg()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    while sim.t < window * (1 - 1e-9):
        sim.step(min(sim.nominal_dt(), window - sim.t))
        iterations.append(sim.last_solve.iterations)
        residuals.append(sim.last_solve.residual)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    steps = sim.steps - start_steps
    row = sim.record()  # the window's end, untimed: what the speed must not change
    return {
        "particles_across_column": across,
        **window_figures(sim, numba.get_num_threads(), start_t, steps, wall, cpu, load0[0], iterations, residuals),
        "accuracy_at_window_end": {
            "front_over_a": row["front_x"] / A,
            "column_height_over_a": row["column_height"] / A,
            "pressure_noise_over_rho_g_2a": row["pressure_noise"] / (scene.fluid.density * G * 2 * A),
        },
    }


def window_figures(sim, threads: int, start_t: float, steps: int, wall: float, cpu: float, load_before: float,
                   iterations: list[int], residuals: list[float]) -> dict:
    """The figures every bench run records of its timed window (the fishway bench's too): sizes,
    threads, wall and CPU time, load, the rates, the stages' shares, the PPE's iterations and
    true residuals per step."""
    shares = {k: v[0] / wall for k, v in sim.timers.items() if not k.startswith("effect.")}
    pr = sim.scene.numerics.pressure
    return {
        "d0_m": sim.scene.geometry.d0,
        "fluid": sim.n_fluid,
        "solved_particles": sim.n_solve,
        "total_particles": sim.n_total,
        "threads": threads,
        "window_s": [start_t, sim.t],
        "steps": steps,
        "wall_s": wall,
        "cpu_s": cpu,
        "cpu_per_thread_wall": cpu / (threads * wall),
        "load_average_before": load_before,
        "load_average_after": os.getloadavg()[0],
        "ms_per_step": 1e3 * wall / steps,
        "particle_steps_per_second": sim.n_solve * steps / wall,
        "ns_per_particle_step": 1e9 * wall / (sim.n_solve * steps),
        "time_share": {k.replace("neighbours", "neighbour_search"): v for k, v in sorted(shares.items())},
        "ppe_solver": pr.solver,
        "ppe_rtol": pr.rtol,
        "ppe_iterations": iterations,
        "ppe_residuals": residuals,
        "ppe_mean_iterations": statistics.fmean(iterations),
        "ppe_max_residual": max(residuals),
    }


def busy_reason(run: dict) -> str | None:
    """Why a run's figures do not count (the machine was busy), or None."""
    others = run.get("other_processes_cores")
    if others is not None and others > BUSY_CORES:
        return f"other processes took {others:.2f} cores (more than {BUSY_CORES})"
    if run.get("threads", 1) == 1 and run["cpu_per_thread_wall"] < CPU_SHARE:
        return (f"CPU time {run['cpu_per_thread_wall']:.2f} of threads x wall (below {CPU_SHARE}): "
                "its threads waited for cores")
    return None


def slow_phase(bench: dict, recorded: dict | None) -> str | None:
    """Why ``bench`` (the entry about to be written) must not replace ``recorded``, or None: its
    median memory-stream calibration above ``STREAM_SLOWER`` times the record's, on a machine of the
    same CPU model and core count (another machine is not compared)."""
    if not recorded:
        return None
    machine, before = bench.get("machine", {}), recorded.get("machine", {})
    if (machine.get("cpu_model"), machine.get("cpus")) != (before.get("cpu_model"), before.get("cpus")):
        return None
    now, then = (_median_stream(b) for b in (bench, recorded))
    if now is None or then is None or now <= STREAM_SLOWER * then:
        return None
    return (f"its memory stream took {now:.1f} ms (median over its levels) against the recorded bench's "
            f"{then:.1f} ms: the host is in a slow phase")


def record_unless_slow(out: Path, existing: dict, key: str, entry: dict, force: bool) -> str | None:
    """Write ``entry`` into ``existing[key]`` and ``existing`` to ``out`` (atomically), unless it ran
    in a slow phase of the host (``slow_phase`` against the record; ``force`` records it anyway):
    then it is kept beside the record as ``KEY_slow_phase`` with the reason, which is returned."""
    slow = None if force else slow_phase(entry, existing.get(key))
    if slow:  # kept, not lost, but not the record
        existing[f"{key}_slow_phase"] = {**entry, "not_recorded_because": slow}
    else:
        existing[key] = entry
        existing.pop(f"{key}_slow_phase", None)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, json.dumps(existing, indent=2) + "\n")
    if slow:
        print(f"bench: not recorded over the bench of {existing[key].get('measured_on')}: {slow}; "
              f"kept as {key}_slow_phase in {out} (--force records it)")
    return slow


def _median_stream(bench: dict) -> float | None:
    values = [r["stream_calibration_ms"] for r in bench.get("levels", []) if r.get("stream_calibration_ms")]
    return statistics.median(values) if values else None


def _child(across: int, threads: int, window: float) -> dict:
    """``measure`` in a fresh process started with ``threads`` numba threads."""
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    cmd = [sys.executable, "-m", "bench.bench_dam_break", "--child", str(across), str(threads), repr(window)]
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"bench: the run at {across} across, {threads} threads failed: "
                         f"{(done.stderr.strip().splitlines() or ['no output'])[-1]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def paired_speedup(runs: list[dict]) -> dict[str, float]:
    """Two threads against one per size as the median over sweeps of each sweep's own ratio (its one-
    and two-thread runs back to back, both idle): this machine's speed drifts between sweeps by more
    than the ratio's own spread, so the ratio of two medians taken in different sweeps misleads.
    Sizes whose runs carry no ``sweep`` (or no idle pair) are left out."""
    pairs: dict[int, list[float]] = {}
    by = {(r["solved_particles"], r["threads"], r.get("sweep")): r for r in runs if not r["busy"]}
    for (n, threads, sweep), r in by.items():
        other = by.get((n, 2, sweep))
        if threads == 1 and sweep is not None and other is not None:
            pairs.setdefault(n, []).append(r["ms_per_step"] / other["ms_per_step"])
    return {str(n): statistics.median(v) for n, v in sorted(pairs.items())}


def stream_speedup(runs: list[dict]) -> float | None:
    """The triad of ``threaded_stream_ms`` on two threads against one: the median of the one-thread
    runs' times over the median of the two-thread runs' (None where either has none)."""
    by = {t: [r["stream_threads_ms"] for r in runs if r["threads"] == t and r.get("stream_threads_ms")]
          for t in (1, 2)}
    return statistics.median(by[1]) / statistics.median(by[2]) if by[1] and by[2] else None


def median_rows(runs: list[dict]) -> list[dict]:
    """Per (size, threads), in order, the run of median wall time among its idle runs (among all
    where none is idle), with its repeat counts and every run's ms a step; the per-step PPE lists
    dropped."""
    table: dict = {}
    for r in runs:
        table.setdefault((r["solved_particles"], r["threads"]), []).append(r)
    rows = []
    for _, rs in sorted(table.items()):
        idle = [r for r in rs if not r["busy"]]
        use = sorted(idle or rs, key=lambda r: r["wall_s"])
        med = dict(use[len(use) // 2])
        med.update(repeats=len(rs), idle_repeats=len(idle), ms_per_step_runs=[r["ms_per_step"] for r in rs])
        for k in ("ppe_iterations", "ppe_residuals"):
            med.pop(k)
        rows.append(med)
    return rows


def summarise(runs: list[dict]) -> dict:
    """The table and the targets from every run: per (size, threads) the median of its idle runs;
    growth by size over one thread; two threads against one at each size (``paired_speedup`` where
    the runs carry their sweep, else the ratio of the two medians)."""
    rows = median_rows(runs)
    one = [r for r in rows if r["threads"] == 1 and r["idle_repeats"]]
    two = {r["solved_particles"]: r for r in rows if r["threads"] == 2 and r["idle_repeats"]}
    growth = one[-1]["ns_per_particle_step"] / one[0]["ns_per_particle_step"] if len(one) > 1 else None
    speedup = {str(r["solved_particles"]): r["ms_per_step"] / two[r["solved_particles"]]["ms_per_step"]
               for r in one if r["solved_particles"] in two}
    speedup.update(paired_speedup(runs))
    near16 = min(one, key=lambda r: abs(math.log(r["solved_particles"] / 16_000)), default=None)
    big = [r for r in one if r["solved_particles"] >= 0.9 * 16_000]
    mem = list(zip(one, one[1:], strict=False))
    met = {
        "particle_steps_per_second_at_16k_one_thread": None if near16 is None else near16["particle_steps_per_second"],
        "cost_growth_1e3_to_1e6": growth,
        "two_thread_speedup_from_16k": min((speedup[str(r["solved_particles"])] for r in big
                                            if str(r["solved_particles"]) in speedup), default=None),
    }
    return {
        "levels": rows,
        "cost_growth_by_size_one_thread": growth,
        "two_thread_speedup": speedup,
        "memory_stream_two_thread_speedup": stream_speedup(runs),
        "memory_bytes_per_particle": {
            f"{a['total_particles']}-{b['total_particles']}": (b["peak_rss_bytes"] - a["peak_rss_bytes"])
            / (b["total_particles"] - a["total_particles"]) for a, b in mem},
        "measured": met,
        "targets": TARGETS,
        "targets_met": {
            "particle_steps_per_second_at_16k_one_thread": _at_least(met["particle_steps_per_second_at_16k_one_thread"],
                                                                    TARGETS["particle_steps_per_second_at_16k_one_thread"]),
            "cost_growth_1e3_to_1e6": None if growth is None else growth <= TARGETS["cost_growth_1e3_to_1e6_at_most"],
            "two_thread_speedup_from_16k": _at_least(met["two_thread_speedup_from_16k"],
                                                    TARGETS["two_thread_speedup_from_16k_at_least"]),
        },
        "busy_runs": [f"{r['solved_particles']} particles, {r['threads']} threads: {r['busy']}"
                      for r in runs if r["busy"]],
    }


TABLE_BEGIN = "<!-- bench table: generated by `python -m bench.bench_dam_break --table` from bench/results.json -->"
TABLE_END = "<!-- end of bench table -->"


def markdown_table(bench: dict) -> str:
    """docs/speed.md's table of the recorded bench (``mps_dam_break`` of bench/results.json)."""
    db = bench.get("mps_dam_break", {})
    if "measured" not in db:
        return "\n".join([TABLE_BEGIN, "", "(no bench of this form recorded yet: `make bench`)", "", TABLE_END])
    m, t, met = db["measured"], db["targets"], db["targets_met"]
    lines = [TABLE_BEGIN, "", f"Measured {db.get('measured_on', '')} on {db['machine']['cpu_model']}, "
             f"{db['machine']['cpus']} cores; window {db['levels'][0]['window_s'][1]:g} s from the release.", "",
             "| solved particles | threads | steps | ms/step | particle-steps/s | CPU / (threads x wall) | "
             "others (cores) | stream (ms) | PPE iterations | PPE max residual | solve / assembly / neighbours | "
             "peak memory |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"]
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    for r in db["levels"]:
        sh = r["time_share"]
        lines.append(
            f"| {r['solved_particles']:,} | {r['threads']} | {r['steps']} | {r['ms_per_step']:.3g} | "
            f"{r['particle_steps_per_second'] / 1e3:.0f}k | {r['cpu_per_thread_wall']:.2f} | "
            f"{fmt(r['other_processes_cores'], '.2f')} | {fmt(r.get('stream_calibration_ms'), '.1f')} | "
            f"{r['ppe_mean_iterations']:.1f} | {r['ppe_max_residual']:.2g} | "
            f"{100 * sh.get('ppe_solve', 0):.0f} / {100 * sh.get('ppe_assembly', 0):.0f} / "
            f"{100 * sh.get('neighbour_search', 0):.0f} % | {r['peak_rss_bytes'] / 2**20:.0f} MiB |")
    verdict = lambda k: "-" if met[k] is None else "met" if met[k] else "missed"  # noqa: E731
    k16 = "particle_steps_per_second_at_16k_one_thread"
    lines += ["", "| target | measured | aim | verdict |", "|---|---:|---:|---|",
              f"| particle-steps/s at 16k, one thread | {fmt(m[k16] and m[k16] / 1e3, '.0f')}k | "
              f"{t[k16] / 1e3:.0f}k | {verdict(k16)} |",
              "| cost per particle-step, largest over smallest, one thread (x) | "
              f"{fmt(m['cost_growth_1e3_to_1e6'], '.2f')} | "
              f"<= {t['cost_growth_1e3_to_1e6_at_most']} | {verdict('cost_growth_1e3_to_1e6')} |",
              "| two threads against one, from 16k up, the least (x) | "
              f"{fmt(m['two_thread_speedup_from_16k'], '.2f')} | "
              f">= {t['two_thread_speedup_from_16k_at_least']} | {verdict('two_thread_speedup_from_16k')} |"]
    acc = [(r["solved_particles"], r["accuracy_at_window_end"]) for r in db["levels"]
           if r["threads"] == 1 and "accuracy_at_window_end" in r]
    if acc:
        lines += ["", "The flow at the window's end (one thread), what a faster step must not change: "
                  + "; ".join(f"{n:,} particles: front {a['front_over_a']:.4f} a, column "
                              f"{a['column_height_over_a']:.4f} a, pressure noise "
                              f"{a['pressure_noise_over_rho_g_2a']:.4f} rho g 2a" for n, a in acc) + "."]
    if db.get("memory_stream_two_thread_speedup"):
        lines += ["", "Main memory beside the runs (`threaded_stream_ms`: a triad over 4M doubles on numba's "
                  f"threads): two threads stream {db['memory_stream_two_thread_speedup']:.2f}x what one does, the "
                  "most two threads can give a loop bound by main memory."]
    mem = db.get("memory_bytes_per_particle", {})
    if mem:
        lines += ["", "Memory per particle between sizes (peak resident, one thread): "
                  + ", ".join(f"{k} particles {v:.0f} B" for k, v in mem.items()) + "."]
    if db.get("busy_runs"):
        lines += ["", "Runs marked busy (left out where an idle one exists): " + "; ".join(db["busy_runs"]) + "."]
    return "\n".join([*lines, "", TABLE_END])


def write_table(page: Path, table: str, begin: str = TABLE_BEGIN, end: str = TABLE_END) -> None:
    """Replace the bench table between ``begin`` and ``end`` in ``page`` (atomically)."""
    if not page.is_file():
        raise SystemExit(f"{page}: no such page for the bench table (--docs)")
    text = page.read_text()
    if begin not in text or end not in text:
        raise SystemExit(f"{page}: no bench table markers ({begin!r} ... {end!r})")
    head, rest = text.split(begin, 1)
    atomic_write(page, head + table + rest.split(end, 1)[1])


def _at_least(v, target):
    return None if v is None else v >= target


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "bench" / "results.json"))
    ap.add_argument("--sizes", type=float, nargs="*", default=list(SIZES),
                    help="solved particles (fluid + wall) of each level, about (default: 1e3 1e4 16e3 1e5 1e6)")
    ap.add_argument("--threads", type=int, nargs="*", default=list(THREADS))
    ap.add_argument("--repeats", type=int, default=3,
                    help="sweeps over the levels, each level's median idle run reported (default 3; one above 2e5)")
    ap.add_argument("--window", type=float, default=WINDOW_S,
                    help=f"simulated seconds from the release (default {WINDOW_S})")
    ap.add_argument("--table", action="store_true", help="print docs/speed.md's table of the recorded bench (--out)")
    ap.add_argument("--docs", default=None, metavar="PAGE",
                    help="after the bench (or with --table), write its table between the markers of PAGE")
    ap.add_argument("--force", action="store_true",
                    help="record the bench even if it ran in a slow phase of the host (see STREAM_SLOWER)")
    ap.add_argument("--child", nargs=3, metavar=("ACROSS", "THREADS", "WINDOW"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(measure(int(args.child[0]), int(args.child[1]), float(args.child[2]))))
        return 0
    if args.table:
        if not Path(args.out).is_file():
            raise SystemExit(f"{args.out}: no recorded bench (run the bench first, or give --out)")
        table = markdown_table(json.loads(Path(args.out).read_text()))
        print(table)
        if args.docs:
            write_table(Path(args.docs), table)
        return 0
    levels = sorted({across_for(int(n)) for n in args.sizes})
    started = now_utc()
    runs = []
    # Sweeps over every level in turn: a slow spell of the machine spreads over the levels.
    for k in range(max(1, args.repeats)):
        for across in levels:
            for threads in args.threads:
                if k and 2 * across * across > 2e5:
                    continue  # one run of the largest level: minutes each
                r = _child(across, threads, args.window)
                r["busy"] = busy_reason(r)
                r["sweep"] = k
                runs.append(r)
                print(f"  sweep {k + 1}/{args.repeats}: {r['solved_particles']:8d} particles, {threads} thread(s): "
                      f"{r['steps']:4d} steps, {r['ms_per_step']:9.2f} ms/step, "
                      f"{r['particle_steps_per_second'] / 1e3:6.0f} k particle-steps/s, "
                      f"cpu/wall {r['cpu_s'] / r['wall_s']:.2f}, others {r['other_processes_cores'] or 0:.2f} cores"
                      + (f"  BUSY: {r['busy']}" if r["busy"] else ""),
                      flush=True)
    s = summarise(runs)
    for r in s["levels"]:
        sh = r["time_share"]
        print(f"{r['solved_particles']:8d} particles {r['threads']} thr {r['ms_per_step']:9.2f} ms/step "
              f"{r['particle_steps_per_second'] / 1e3:6.0f} k/s  PPE {r['ppe_mean_iterations']:5.1f} it "
              f"({100 * sh.get('ppe_solve', 0):.0f} % solve, {100 * sh.get('ppe_assembly', 0):.0f} % assembly, "
              f"{100 * sh.get('neighbour_search', 0):.0f} % neighbours)  {r['peak_rss_bytes'] / 2**20:7.0f} MiB",
              flush=True)
    out = Path(args.out)
    existing = json.loads(out.read_text()) if out.exists() else {}
    entry = {
        "what": (f"the MPS dam break (scenes/dam_break.toml) from the release to {args.window} s at every "
                 "size, "
                 "each (size, threads) in its own process, the median of its idle runs; see bench/bench_dam_break.py"),
        "machine": {"cpus": os.cpu_count(), "cpu_model": cpu_model(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "measured_on": time.strftime("%Y-%m-%d"),
        "provenance": provenance("bench_dam_break", started, now_utc(), threads={"numba": args.threads}),
        **s,
    }
    if record_unless_slow(out, existing, "mps_dam_break", entry, args.force):
        return 0
    m = s["measured"]
    print(f"one thread: cost per particle-step grows {m['cost_growth_1e3_to_1e6'] or float('nan'):.2f}x by size; "
          f"two threads from 16k: {m['two_thread_speedup_from_16k'] or float('nan'):.2f}x; "
          f"targets met: {s['targets_met']}")
    if s["busy_runs"]:
        print("busy runs (left out where an idle one exists): " + "; ".join(s["busy_runs"]))
    if args.docs:
        write_table(Path(args.docs), markdown_table(existing))
    print(f"written {out}" + (f" and the table in {args.docs}" if args.docs else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
