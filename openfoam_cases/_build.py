"""Writing an interFoam case of a fishway scene: the same pool, weir, drop and initial water as MPS.

Only what depends on the scene is generated (the mesh, g_perp and URef from the split of gravity,
the fluid, the end time and output interval, the mid-pool section and the initial fill); the rest
is copied from the plain case files in ``openfoam_cases/template``.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from foamlib import FoamFieldFile, FoamFile

from fishway import Scene, SceneError, dump_toml, load_scene, scene_file_tree, velocity_gauge_points, write_json
from fishway.closures import CLOSURES

from ._case import (
    CASE_FORMAT,
    CASE_INFO,
    check_case_size,
    check_end_time,
    mesh_and_centres,
    write_case_atomically,
    write_fluid,
)
from ._mesh import CaseError, PoolMesh, initial_alpha, split_gravity

CLOSURE_FIELDS = Path(__file__).parent / "closures"
"""The closures' initial field files, one folder a field set (a closure's ``interfoam.fields``),
copied only when the scene declares the closure."""


def load_fishway_scene(path: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> Scene:
    """The scene, which must have a ``[fishway]`` table (the case is generated from it)."""
    try:
        scene = load_scene(path, list(overrides))
    except SceneError as e:
        raise CaseError(str(e)) from None
    if scene.fishway is None:
        raise CaseError(f"{path}: not a fishway scene (no [fishway] table); interFoam cases are built from one")
    return scene


def build_case(scene_path: str | Path, dx: float, out: str | Path, overrides=(), end_time: float | None = None) -> Path:
    """Write a complete interFoam case (mesh included, checkMesh passed) into ``out``: of the
    periodic pool for a fishway scene, of the closed tank for a tank scene (``_tank``).

    ``out`` must not exist yet: nothing a user ran is overwritten.  ``end_time`` overrides the
    scene's ``run.end_time`` (s) for short runs.
    """
    try:
        scene = load_scene(scene_path, list(overrides))
    except SceneError as e:
        raise CaseError(str(e)) from None
    from ._tank import build_tank_case, is_tank_scene

    if is_tank_scene(scene):  # a closed tank (the dam break)
        return build_tank_case(scene, dx, out, end_time)
    scene = load_fishway_scene(scene_path, overrides)
    fw = scene.fishway
    mesh = PoolMesh.of(fw, dx)
    check_end_time(end_time)
    t_end = float(end_time if end_time is not None else scene.run.end_time)
    dev = min(fw.developed_from, t_end)
    check_case_size(mesh.n_cells, math.ceil(dev) + math.ceil((t_end - dev) / scene.run.output_interval) + 1, out)
    return write_case_atomically(out, lambda case: _write_case(case, scene, mesh, end_time))


def _write_case(case: Path, scene: Scene, mesh: PoolMesh, end_time: float | None) -> None:
    fw = scene.fishway
    dx = mesh.dx
    g = scene.effects.gravity.acceleration if scene.effects.gravity else (0.0, 0.0)
    g_perp, g_par = split_gravity(g, mesh.separation)

    bm = FoamFile(case / "system" / "blockMeshDict")
    for k, v in mesh.block_mesh_dict().items():
        bm[k] = v
    write_fluid(case, scene, g_perp)

    write_turbulence(case, scene, dx)

    g_water, air_balance = slope_forces(case, g_par)
    opts = FoamFile(case / "system" / "fvOptions")
    coeffs = opts["slopeGravity", "acousticDampingSourceCoeffs"]
    c = float(coeffs["w"]) * float(coeffs["frequency"])
    FoamFieldFile(case / "0" / "URef").internal_field = [float(g_water[0] / c), float(g_water[1] / c), 0.0]
    opts["airBalance", "vectorSemiImplicitSourceCoeffs", "injectionRateSuSp", "U"] = [
        [float(air_balance[0]), float(air_balance[1]), 0.0], 0.0]

    t_end = float(end_time if end_time is not None else scene.run.end_time)
    cd = FoamFile(case / "system" / "controlDict")
    cd["endTime"] = t_end
    cd["writeInterval"] = float(scene.run.output_interval)
    cd["functions", "freeSurface", "writeInterval"] = float(scene.run.output_interval)
    for name in ("magSqrU", "waterKineticEnergy", "gauges"):  # computed only at the output times
        cd["functions", name, "executeInterval"] = float(scene.run.output_interval)
    for name in ("waterKineticEnergy", "gauges"):
        cd["functions", name, "writeInterval"] = float(scene.run.output_interval)
    cd["functions", "gauges", "probeLocations"] = [[float(x), float(y), 0.5 * dx]
                                                   for x, y in velocity_gauge_points(fw).values()]

    # Mid-pool section: the cell-face line nearest to the MPS mid-pool x, oriented +x.
    x_mid = round(fw.mid_pool_x / dx) * dx
    eps = 0.25 * dx
    ts = FoamFile(case / "system" / "topoSetDict")
    ts["actions"] = [
        {"name": "midPoolFaces", "type": "faceSet", "action": "new", "source": "boxToFace",
         "boxes": [[x_mid - eps, -1.0, -1.0], [x_mid + eps, fw.top + 1.0, 1.0]]},
        {"name": "midPool", "type": "faceZoneSet", "action": "new", "source": "setAndNormalToFaceZone",
         "faceSet": "midPoolFaces", "normal": [1.0, 0.0, 0.0]},
    ]

    (case / "case.foam").write_text("")  # for ParaView's OpenFOAM reader
    (case / "scene.toml").write_text(dump_toml(scene_file_tree(scene)))

    centres = mesh_and_centres(case)
    alpha = initial_alpha(centres, fw.fill_depth, dx)
    FoamFieldFile(case / "0" / "alpha.water").internal_field = alpha

    info = {
        "scene": scene.name,
        "solver": "interFoam",
        "case_format": CASE_FORMAT["periodic"],
        "dx": dx,
        "dz": dx,
        "cells": int(len(centres)),
        "cells_expected": mesh.n_cells,
        "end_time": t_end,
        "output_interval": float(scene.run.output_interval),
        "developed_from": float(fw.developed_from),
        "separation": list(mesh.separation),
        "g_perp": [float(g_perp[0]), float(g_perp[1])],
        "g_par": [float(g_par[0]), float(g_par[1])],
        "slope_force_water": [float(g_water[0]), float(g_water[1])],
        "air_balance": [float(air_balance[0]), float(air_balance[1])],
        "x_mid_pool": x_mid,
        "water_area_initial": float(alpha.sum() * dx * dx),
        "wall_time_s": 0.0,
    }
    if info["cells"] != mesh.n_cells:
        raise CaseError(f"{case}: blockMesh made {info['cells']} cells, the block structure has {mesh.n_cells}")
    write_json(case / CASE_INFO, info)


def slope_forces(case: Path, g_par: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The slope-parallel gravity on the water alone: (g_w, f_a) with the rho-weighted force
    rho g_w and the per-volume force f_a = -rho_a g_w, g_w = g_par rho_w / (rho_w - rho_a).

    Their sum is (rho - rho_a) g_w = alpha rho_w g_par: the water's weight along the slope, and
    nothing on the air.  Why: a periodic pressure cannot hold the air's weight along the slope
    (in the real fishway the still atmosphere holds it, 0.5 Pa per pool), so with rho g_par alone
    the air drifts down-slope at 1-2.5 m/s, and its k-epsilon turbulence (nu_t 0.013 m^2/s in the
    air, 0.006 in the water) damped the pool: measured on the plunging pool (dx = 0.01 m) q rose
    from 0.0101 to 0.0144 m^2/s once the air was held, and the crest's weir coefficient
    q / (sqrt(g) h^1.5) from 0.38 to 0.54, the cascade's 0.52 and the broad crest's 0.544.
    """
    tp = FoamFile(case / "constant" / "transportProperties")
    rho_w, rho_a = float(tp["water", "rho"]), float(tp["air", "rho"])
    g_water = np.asarray(g_par, float) * rho_w / (rho_w - rho_a)
    return g_water, -rho_a * g_water


def write_turbulence(case: Path, scene: Scene, dx: float) -> None:
    """The scene's closure as its module in ``fishway.closures`` tells interFoam: turbulenceProperties,
    the closure's initial fields (``closures/<fields>/0``), and for each transported field its
    upwind convection and a smooth solver, the momentum predictor on (k and omega need it to
    converge in the PISO loop of a periodic pool, as measured).  A scene without a closure, or one
    given to MPS alone, stays laminar (the template's setting)."""
    turb = scene.effects.turbulence_for("interFoam")
    if turb is None:
        return
    model = CLOSURES[turb.model].interfoam
    tp = FoamFile(case / "constant" / "turbulenceProperties")
    for key, value in model.properties(turb, scene.geometry.d0, dx).items():
        tp[key] = value
    for f in (CLOSURE_FIELDS / model.fields / "0").iterdir():
        shutil.copyfile(f, case / "0" / f.name)
    if not model.transported:
        return
    sch = FoamFile(case / "system" / "fvSchemes")
    for field in model.transported:
        for flux in ("phi", "rhoPhi"):
            sch["divSchemes", f"div({flux},{field})"] = ("Gauss", "upwind")
    sch["wallDist"] = {"method": "meshWave"}
    sol = FoamFile(case / "system" / "fvSolution")
    for field in model.transported:
        for name in (field, f"{field}Final"):  # the PISO loop's final pass reads *Final
            sol["solvers", name] = {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-8,
                                    "relTol": 0}
    sol["PIMPLE", "momentumPredictor"] = True
