"""The two solvers' water as core snapshots (``fishway.Snapshot``), for the comparison."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator

from fishway import RunDirectory, RunFileError, Snapshot, folder_tool, load_scene
from mps import Constants
from openfoam_cases import water_snapshots


def mps_snapshots(run_dir: str | Path, t_min: float = -math.inf) -> Iterator[Snapshot]:
    """The water particles of an MPS run at its frame times >= t_min (detached spray, n < 0.5 n0,
    left out, so that it does not count as water in the field)."""
    run_dir = Path(run_dir)
    scene = load_scene(run_dir / "scene.toml")
    n0 = Constants.of(scene).n0_nd
    for s in RunDirectory(run_dir).read_frames(t_min):
        yield Snapshot(s.t, s.pos, s.vel, "mps", s.n, scene.geometry.d0).water(n0)


def vof_snapshots(case_dir: str | Path, t_min: float = -math.inf) -> Iterator[Snapshot]:
    """The water cells (alpha >= 0.5) of an interFoam case at its written times >= t_min."""
    return water_snapshots(case_dir, t_min)


def read_snapshots(folder: str | Path, t_min: float = -math.inf) -> Iterator[Snapshot]:
    """The water of either solver's run folder (an MPS run or an interFoam case, told by the folder's
    tool) at its output times >= t_min: the one reader the comparison takes both solvers' fields by."""
    tool = folder_tool(folder)
    if tool == "mps":
        return mps_snapshots(folder, t_min)
    if tool == "interFoam":
        return vof_snapshots(folder, t_min)
    raise RunFileError(f"{folder}: neither an MPS run folder nor an interFoam case folder")
