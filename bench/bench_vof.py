"""Benchmark: the interFoam reference of the fishway, 24 s at each mesh size -> bench/results.json.

Each point builds the case from the scene and runs it whole (``python -m openfoam_cases``), one
case at a time; the wall time is interFoam's alone (mesh generation and the summary excluded), as
``case.json`` records it.  The figures go under the key ``interFoam_fishway`` of
bench/results.json, beside the MPS figures, without touching them.

Run: ``python -m bench.bench_vof --scene plunging --dx 0.01 0.005 [--np 1] [--out bench/results.json]``;
``--record DIR ...`` adds finished cases instead of running new ones (the figures they measured).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path

from fishway import atomic_write, now_utc, provenance
from openfoam_cases import build_case, openfoam_version, run_case

ROOT = Path(__file__).resolve().parent.parent


def figures(case: Path) -> dict:
    from fishway import load_scene

    s = json.loads((case / "summary.json").read_text())
    per_s = s["wall_time_s"] / s["t"]
    turb = load_scene(case / "scene.toml").effects.turbulence_for("interFoam")
    return {
        "scene": s["scene"],
        "turbulence": "laminar" if turb is None else turb.model,
        "dx": s["dx"],
        "cells": s["cells"],
        "np": s["np"],
        "simulated_s": s["t"],
        "steps": s["steps"],
        "wall_time_s": round(s["wall_time_s"], 2),
        "wall_s_per_simulated_s": round(per_s, 3),
        "cell_steps_per_second": round(s["cells"] * s["steps"] / s["wall_time_s"]),
        "q_crest": s["q_crest"],
        "Qt": s["Qt"],
        "regime": s["regime"],
        "water_area_change": s["water_area_change"],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="plunging")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.01, 0.005])
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--end-time", type=float, default=None)
    ap.add_argument("--record", nargs="+", type=Path, default=None, help="finished case folders to record")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results.json")
    a = ap.parse_args()
    points, started = [], now_utc()
    if a.record:
        points = [figures(c) for c in a.record]
    else:
        for dx in a.dx:
            tmp = Path(tempfile.mkdtemp(prefix="bench_vof_"))
            try:
                case = build_case(ROOT / "scenes" / f"{a.scene}.toml", dx, tmp / "case", end_time=a.end_time)
                run_case(case, np=a.np, progress=True)
                points.append(figures(case))
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
    results = json.loads(a.out.read_text()) if a.out.exists() else {}
    block = results.setdefault("interFoam_fishway", {})
    block["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count()}
    block["provenance"] = provenance("bench_vof", started, now_utc(), threads={"mpi_ranks": a.np},
                                     openfoam=openfoam_version())
    block["note"] = ("interFoam v1912 (Debian), the scene's turbulence closure (per point), maxCo = maxAlphaCo = 0.5; "
                     "wall time of interFoam alone; one case at a time")
    for p in points:
        block.setdefault(p["scene"], {})[f"dx={p['dx']:g}"] = p
        print(f"{p['scene']} dx = {p['dx']:g} m: {p['cells']} cells, {p['steps']} steps, {p['wall_time_s']:.0f} s "
              f"({p['wall_s_per_simulated_s']:.2f} s per simulated s), q = {p['q_crest']:.4g} m^2/s")
    atomic_write(a.out, json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
