"""Command line: ``python -m mps run SCENE [--set k=v ...] [--initial-water FILE] --out DIR``,
``--resume DIR``, ``plan SCENE``,
``analyse DIR`` (fishway measurements and pictures) and ``stability SCENE`` (growth rates of the step
about water at rest)."""

from __future__ import annotations

import argparse
import json
import sys

from fishway import SceneError, check_same_geometry, positive_int, read_water, run_command

from ._checks import load_scene
from ._fishway import analyse_run
from ._geometry import build_particles
from ._initial import sample_water
from ._simulation import Simulation, SimulationError


def _stability(args) -> int:
    return run_command(lambda: _probe(args), errors=(SceneError, SimulationError, FileNotFoundError))


def _probe(args) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from fishway import write_json

    from ._stability import budget_lines, energy_budget, probe

    scene = load_scene(args.scene, args.overrides)
    with tqdm(total=1, desc="jacobian", unit="col", file=sys.stderr, leave=False) as bar:
        def tick(k, n):
            bar.total = n
            bar.update(k - bar.n)

        if args.budget is not None:
            budget = energy_budget(scene, mode=args.budget, settle_steps=args.settle_steps, progress=tick)
            print("\n".join(budget_lines(budget)))
            if args.out:
                write_json(Path(args.out), budget)
            return 0
        report = probe(scene, settle_steps=args.settle_steps, n_modes=args.modes, progress=tick)
    print("\n".join(report.lines()))
    if args.out:
        write_json(Path(args.out), report.as_dict())
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mps", description="MPS free-surface solver (scene files)")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scene (or resume an interrupted run)")
    run.add_argument("scene", nargs="?", help="scene TOML file")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scene value (repeatable)")
    run.add_argument("--out", help="run folder: new, empty, or a run stopped before its first checkpoint")
    run.add_argument("--force", action="store_true",
                     help="start the run again in an --out that holds a run (or write beside files the suite did "
                          "not write there)")
    run.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last checkpoint")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--initial-water", metavar="FILE", help="start from another solver's water and velocity "
                     "(a file of python -m openfoam_cases water) instead of the scene's water at rest; of the "
                     "same pool")
    plan = sub.add_parser("plan", help="print the assembled step of a scene without running it")
    plan.add_argument("scene")
    plan.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    an = sub.add_parser("analyse", help="measure a fishway run (fishway.json, pictures/)")
    an.add_argument("run_dir")
    st = sub.add_parser("stability", help="eigenvalues of the step about the scene's water at rest")
    st.add_argument("scene")
    st.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    st.add_argument("--settle-steps", type=positive_int, default=500,
                    help="steps at rest before the probe (default 500)")
    st.add_argument("--modes", type=positive_int, default=6, help="modes to list (default 6)")
    st.add_argument("--out", metavar="FILE.json", help="also write the report as JSON")
    st.add_argument("--budget", type=int, metavar="MODE", default=None,
                    help="instead: the energy budget of the MODE-th fastest mode (0 the fastest), term by term")
    args = ap.parse_args(argv)
    if args.command == "stability":
        return _stability(args)
    if args.command == "analyse":

        def analyse() -> int:
            analyse_run(args.run_dir, log=lambda m: print(m, file=sys.stderr))
            return 0

        return run_command(analyse, errors=(SceneError, FileNotFoundError, ValueError))
    if args.command == "run" and args.resume and (args.scene or args.overrides or args.out or args.force):
        ap.error("--resume DIR takes no scene, --set, --out or --force (the run keeps its own scene.toml)")
    if args.command == "run" and not args.resume and (not args.scene or not args.out):
        ap.error("run needs SCENE and --out DIR (or --resume DIR)")
    folder = (args.resume or args.out) if args.command == "run" else None
    return run_command(lambda: _run(args), errors=(SceneError,), failures=(SimulationError,),
                       resume=f"continue from the last checkpoint with: python -m mps run --resume {folder}",
                       failure_note="outputs so far and the last checkpoint are in the run folder")


def _run(args) -> int:
    log = lambda m: print(m, file=sys.stderr)  # noqa: E731
    if args.command == "plan":
        sim = Simulation(load_scene(args.scene, args.overrides))
        print("\n".join(sim.plan()))
        return 0
    if args.resume:
        sim = Simulation.resume(args.resume, progress=not args.no_progress, log=log)
        out = args.resume
        if sim.completed:
            sim.close()
            print(f"{out}: the run is complete (t = {sim.t:.6g} s); nothing to resume", file=sys.stderr)
            return 0
        if sim.steps:
            print(f"resuming {out} at t = {sim.t:.6g} s (step {sim.steps})", file=sys.stderr)
    else:
        scene = load_scene(args.scene, args.overrides)
        initial = None
        if args.initial_water:
            water, source, origin = read_water(args.initial_water)
            check_same_geometry(scene, source, f"--initial-water {args.initial_water}")
            pos, vel = sample_water(scene, build_particles(scene), water.pos, water.vel, water.spacing)
            initial = (pos, vel, f"{len(pos)} particles from {origin} ({len(water.pos)} samples, "
                                 f"spacing {water.spacing:g} m)")
        sim = Simulation.start(scene, args.out, force=args.force, progress=not args.no_progress, log=log,
                               initial=initial)
        out = args.out
    summary = sim.run()
    if sim.scene.fishway is not None and sim.scene.run.frames and summary["status"] == "completed":

        try:
            analyse_run(out, log=log)
        except ValueError as e:  # too short a run for a developed period: say so, keep the run
            print(f"note: no fishway analysis ({e})", file=sys.stderr)
    d = summary["diagnostics"]
    print(json.dumps({k: summary[k] for k in ("scene", "status", "t", "steps", "wall_time_s",
                                               "particle_steps_per_second")} | {"final": d}, indent=1))
    print(f"results in {out}/ (series.csv, summary.json, frames.pvd)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
