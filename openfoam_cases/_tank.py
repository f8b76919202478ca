"""The interFoam case of a closed-tank scene (the dam break): the same tank and water column as MPS.

A tank scene has no ``[fishway]`` table and no periodic effect: a rectangle ``geometry.tank``
(walls at x = 0, x = length and y = 0, open to the air at the top) and water in the rectangles
``geometry.fluid``.  The mesh is one block of dx squares; the initial water fraction of each cell
is the part of it the rectangles cover, so the water area equals the scene's exactly.  The fields,
schemes and solver settings are the fishway template's (``template``); only the controlDict
differs (``template_tank``: no split-gravity source, no crest sections, the diagnostics lines).

What is measured, at the scene's output times, from alpha.water sampled by a stock ``sets``
function object in the bottom cell row and in the cell column at the back wall:

- ``front_x``: the surge front, where alpha first falls below 0.5 going along the floor from the
  back wall (linear between cell centres); at t = 0 this is the column's edge a exactly;
- ``column_height``: likewise up the back wall.

These are the MPS dam-break diagnostics (``mps._diagnostics``) by the VOF's own surface.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from foamlib import FoamFieldFile, FoamFile

from fishway import RELEASE_SHIFT_T, Scene, atomic_write, dump_toml, front_error, scene_file_tree, write_csv, write_json

from ._case import (
    CASE_FORMAT,
    check_case_size,
    check_end_time,
    mesh_and_centres,
    read_case_info,
    write_case_atomically,
    write_fluid,
)
from ._foam import FoamError, time_dirs
from ._mesh import CaseError, _cells
from ._results import _at, read_dat

TANK_TEMPLATE = Path(__file__).parent / "template_tank"
KIND = "tank"


def is_tank_scene(scene: Scene) -> bool:
    return scene.fishway is None and scene.effects.periodic is None


def build_tank_case(scene: Scene, dx: float, out: str | Path, end_time: float | None = None) -> Path:
    """Write the interFoam case of a closed-tank scene into the new folder ``out`` (mesh included,
    checkMesh passed).  The tank's length and height must be whole numbers of ``dx``."""
    if not (isinstance(dx, (int, float)) and dx > 0 and math.isfinite(dx)):
        raise CaseError(f"--dx: the cell size must be a positive number of metres, got {dx!r}")
    if not is_tank_scene(scene):
        raise CaseError(f"{scene.scene.name}: not a closed-tank scene (it has [fishway] or a periodic effect)")
    if scene.geometry.solid:
        raise CaseError("geometry.solid: obstacles inside the tank are not generated for interFoam yet")
    tank = scene.geometry.tank
    nx = _cells(tank.length, dx, "geometry.tank.length")
    ny = _cells(tank.height, dx, "geometry.tank.height")
    check_end_time(end_time)
    check_case_size(nx * ny, 2, out)
    # No split gravity in a closed tank; the controlDict is the tank template's.
    return write_case_atomically(out, lambda case: _write(case, scene, dx, nx, ny, end_time), split_gravity=False,
                                 overlay=TANK_TEMPLATE)


def _block_mesh(length: float, height: float, dx: float, nx: int, ny: int) -> dict:
    v = [[0, 0, 0], [length, 0, 0], [length, height, 0], [0, height, 0],
         [0, 0, dx], [length, 0, dx], [length, height, dx], [0, height, dx]]
    return {
        "scale": 1,
        "vertices": v,
        "blocks": ["hex", list(range(8)), [nx, ny, 1], "simpleGrading", [1, 1, 1]],
        "edges": [],
        "boundary": [
            ("walls", {"type": "wall", "faces": [[0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4]]}),
            ("atmosphere", {"type": "patch", "faces": [[3, 7, 6, 2]]}),
            ("frontAndBack", {"type": "empty", "faces": [[0, 3, 2, 1], [4, 5, 6, 7]]}),
        ],
        "mergePatchPairs": [],
    }


def covered_fraction(centres: np.ndarray, dx: float, rectangles) -> np.ndarray:
    """Water fraction of each dx square cell: the part of it inside the union of the (disjoint)
    rectangles ``r.x`` x ``r.y``."""
    frac = np.zeros(len(centres))
    for r in rectangles:
        ox = np.clip(np.minimum(centres[:, 0] + dx / 2, r.x[1]) - np.maximum(centres[:, 0] - dx / 2, r.x[0]), 0, None)
        oy = np.clip(np.minimum(centres[:, 1] + dx / 2, r.y[1]) - np.maximum(centres[:, 1] - dx / 2, r.y[0]), 0, None)
        frac += ox * oy / (dx * dx)
    return np.clip(frac, 0.0, 1.0)


def _write(case: Path, scene: Scene, dx: float, nx: int, ny: int, end_time: float | None) -> None:
    tank = scene.geometry.tank
    bm = FoamFile(case / "system" / "blockMeshDict")
    for k, val in _block_mesh(tank.length, tank.height, dx, nx, ny).items():
        bm[k] = val
    g = scene.effects.gravity.acceleration if scene.effects.gravity else (0.0, 0.0)
    write_fluid(case, scene, g)

    t_end = float(end_time if end_time is not None else scene.run.end_time)
    dt_out = float(scene.run.output_interval)
    cd = FoamFile(case / "system" / "controlDict")
    cd["endTime"] = t_end
    cd["writeInterval"] = t_end
    cd["functions", "lines", "writeInterval"] = dt_out
    cd["functions", "waterVolume", "writeInterval"] = dt_out
    for name in ("magSqrU", "waterKineticEnergy"):  # computed only at the output times
        cd["functions", name, "executeInterval"] = dt_out
    cd["functions", "waterKineticEnergy", "writeInterval"] = dt_out
    z = 0.5 * dx
    cd["functions", "lines", "sets"] = [
        "floor", {"type": "midPoint", "axis": "x", "start": [0.0, 0.5 * dx, z], "end": [tank.length, 0.5 * dx, z]},
        "backWall", {"type": "midPoint", "axis": "y", "start": [0.5 * dx, 0.0, z], "end": [0.5 * dx, tank.height, z]},
    ]
    (case / "case.foam").write_text("")
    (case / "scene.toml").write_text(dump_toml(scene_file_tree(scene)))

    centres = mesh_and_centres(case)
    alpha = covered_fraction(centres, dx, scene.geometry.fluid)
    FoamFieldFile(case / "0" / "alpha.water").internal_field = alpha
    # The t = 0 row by the same measure (the sets write from the first step on).
    floor = np.abs(centres[:, 1] - 0.5 * dx) < 0.25 * dx
    back = np.abs(centres[:, 0] - 0.5 * dx) < 0.25 * dx
    xo, yo = np.argsort(centres[floor, 0]), np.argsort(centres[back, 1])
    initial = {"t": 0.0,
               "front_x": first_crossing(centres[floor, 0][xo], alpha[floor][xo], 0.0),
               "column_height": first_crossing(centres[back, 1][yo], alpha[back][yo], 0.0)}
    info = {
        "kind": KIND,
        "case_format": CASE_FORMAT[KIND],
        "scene": scene.name,
        "solver": "interFoam",
        "dx": dx,
        "cells": int(len(centres)),
        "end_time": t_end,
        "output_interval": dt_out,
        "water_area_initial": float(alpha.sum() * dx * dx),
        "density": float(scene.fluid.density),
        "gravity": [float(g[0]), float(g[1])],
        "initial": initial,
        "wall_time_s": 0.0,
    }
    if info["cells"] != nx * ny:
        raise CaseError(f"{case}: blockMesh made {info['cells']} cells, expected {nx * ny}")
    write_json(case / "case.json", info)


def first_crossing(s: np.ndarray, alpha: np.ndarray, s0: float, level: float = 0.5) -> float:
    """Where alpha(s), sampled at cell centres s (ascending), first falls below ``level`` going
    from the wall at s0: linear between the last wet and the first dry centre; half a cell past
    the last centre if it never falls (s0 if the first cell is already dry)."""
    if len(s) == 0 or alpha[0] < level:
        return float(s0)
    dry = np.nonzero(alpha < level)[0]
    if len(dry) == 0:
        return float(s[-1] + (s[-1] - s[-2]) / 2 if len(s) > 1 else s[-1])
    k = int(dry[0])
    a0, a1 = alpha[k - 1], alpha[k]
    return float(s[k - 1] + (a0 - level) / (a0 - a1) * (s[k] - s[k - 1]))


def _read_line(path: Path) -> tuple[np.ndarray, np.ndarray]:
    data = np.loadtxt(path, ndmin=2)
    order = np.argsort(data[:, 0])
    return data[order, 0], data[order, 1]


def tank_series(case: Path) -> list[dict]:
    """One row per sampled time: t, front_x, column_height (m), the water area (m^2) and, where the
    case computes it, the kinetic energy of the water per unit width (J/m; 0 at rest at t = 0)."""
    info = read_case_info(case)
    dx = info["dx"]
    rows = [dict(info["initial"])]
    for t, folder in time_dirs(case / "postProcessing" / "lines"):
        if t <= 0.0:
            continue
        floor = folder / "floor_alpha.water.xy"
        back = folder / "backWall_alpha.water.xy"
        if not (floor.exists() and back.exists()):
            continue
        x, a_floor = _read_line(floor)
        y, a_back = _read_line(back)
        rows.append({"t": t, "front_x": first_crossing(x, a_floor, 0.0),
                     "column_height": first_crossing(y, a_back, 0.0)})
    volume = _water_volume(case)
    energy = read_dat(case, "waterKineticEnergy") if "density" in info else None  # older cases lack both
    for r in rows:
        if volume:
            k = min(range(len(volume)), key=lambda i: abs(volume[i][0] - r["t"]))
            r["water_area"] = volume[k][1] / dx  # per unit width: the mesh is dx deep
        if energy is not None:
            r["kinetic_energy"] = 0.5 * info["density"] * _at(energy, r["t"], 1) / dx if r["t"] > 0 else 0.0
    return rows


def _water_volume(case: Path) -> list[tuple[float, float]]:
    out = []
    for _, folder in time_dirs(case / "postProcessing" / "waterVolume"):
        for f in folder.glob("*.dat"):
            for line in f.read_text().splitlines():
                if line.strip() and not line.startswith("#"):
                    parts = line.split()
                    out.append((float(parts[0]), float(parts[1])))
    return sorted(out)


def summarise_tank(case: str | Path, log=print) -> dict:
    case = Path(case)
    info = read_case_info(case)
    rows = tank_series(case)
    if len(rows) < 2:
        raise FoamError(f"{case}: fewer than two sampled times in postProcessing/lines; did interFoam run?")
    write_csv(case / "series.csv", rows)
    t = np.array([r["t"] for r in rows])
    front = np.array([r["front_x"] for r in rows])
    a = front[0]  # the column width: the front at t = 0 (exact: the fill is the covered area)
    g = math.hypot(*info["gravity"])
    raw = front_error(t, front, a, g)
    shifted = front_error(t, front, a, g, shift=RELEASE_SHIFT_T)
    areas = [r["water_area"] for r in rows if "water_area" in r]
    summary = {
        "scene": info["scene"],
        "solver": "interFoam",
        "status": "completed",
        "dx": info["dx"],
        "cells": info["cells"],
        "t": float(t[-1]),
        "wall_time_s": info["wall_time_s"],
        "column_width": float(a),
        "front_error_rms_a": raw["rms"],
        "front_error_rms_a_shifted": shifted["rms"],
        "front_error_points": raw["points"],
        "release_shift_T": RELEASE_SHIFT_T,
        "water_area_change": (areas[-1] / areas[0] - 1.0) if len(areas) > 1 and areas[0] else None,
        "diagnostics": rows[-1],
    }
    atomic_write(case / "summary.json", json.dumps(summary, indent=2))
    log(f"interFoam {info['scene']} dx = {info['dx']:g} m: front RMS {raw['rms']:.3f} a raw, "
        f"{shifted['rms']:.3f} a shifted, {info['wall_time_s']:.1f} s wall")
    return summary
