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

from fishway import Scene, SceneError, dump_toml, load_scene, scene_file_tree, write_json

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

CLOSURES = Path(__file__).parent / "closures"
"""Extra fields of the turbulence closures, copied only when the scene declares one."""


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
    """The scene's turbulence effect as an interFoam closure (turbulenceProperties, its fields,
    schemes and solvers); a scene without one stays laminar (the template's setting)."""
    turb = scene.effects.turbulence_for("interFoam")  # None: MPS's alone, the reference stays laminar
    if turb is not None and turb.model == "smagorinsky":
        _write_smagorinsky(case, turb, scene.geometry.d0, dx)
    elif turb is not None and turb.model in RAS_MODELS:
        _write_ras(case, turb.model)


SMAGORINSKY_CE = 1.048
"""OpenFOAM's default Ce of the Smagorinsky model (kept; Ck is set from the scene's Cs)."""


def smagorinsky_ck(cs: float, ce: float = SMAGORINSKY_CE) -> float:
    """Ck of OpenFOAM's Smagorinsky model that gives nu_t = (Cs Delta)^2 |S|, |S| = sqrt(2 D:D).

    OpenFOAM: k = 2 Ck Delta^2 D:D / Ce and nu_t = Ck Delta sqrt(k) = Ck sqrt(Ck/Ce) Delta^2 |S|, so
    Cs^2 = Ck^1.5 / Ce^0.5 and Ck = Cs^(4/3) Ce^(1/3) (the defaults Ck 0.094, Ce 1.048 are Cs 0.168).
    """
    return cs ** (4.0 / 3.0) * ce ** (1.0 / 3.0)


def _write_smagorinsky(case: Path, turb, d0: float, dx: float) -> None:
    """The scene's turbulence effect as interFoam's LES Smagorinsky model with the same nu_t: the
    same Cs and the same physical filter width Delta = filter_width d0 (cubeRootVol is dx here, the
    cells being dx cubes, so deltaCoeff = filter_width d0 / dx).  Declared only when the scene
    declares [effects.turbulence]; otherwise the case stays laminar."""
    tp = FoamFile(case / "constant" / "turbulenceProperties")
    tp["simulationType"] = "LES"
    tp["LES"] = {
        "LESModel": "Smagorinsky",
        "turbulence": True,
        "printCoeffs": True,
        "delta": "cubeRootVol",
        "cubeRootVolCoeffs": {"deltaCoeff": turb.filter_width * d0 / dx},
        "SmagorinskyCoeffs": {"Ck": smagorinsky_ck(turb.smagorinsky), "Ce": SMAGORINSKY_CE},
    }
    _copy_closure(case, "smagorinsky")


def _copy_closure(case: Path, model: str) -> None:
    """The closure's extra fields (plain case files in openfoam_cases/closures/<model>/0)."""
    for f in (CLOSURES / model / "0").iterdir():
        shutil.copyfile(f, case / "0" / f.name)


RAS_MODELS = {
    "k_omega_sst": ("kOmegaSST", "omega", "k_omega_sst"),
    "k_epsilon": ("kEpsilon", "epsilon", "k_epsilon"),
    # The standard model's variants with a limited production where the strain is large
    # (impinging and plunging jets, where the standard one over-spreads): the same fields.
    "realizable_k_epsilon": ("realizableKE", "epsilon", "k_epsilon"),
    "rng_k_epsilon": ("RNGkEpsilon", "epsilon", "k_epsilon"),
}
"""The scene's RANS closures: OpenFOAM's model name, its second transported field and the
closure folder its initial fields come from (``closures/``)."""


def _write_ras(case: Path, model: str) -> None:
    """A RANS closure with wall functions (stock v1912: k-omega SST, the standard k-epsilon of
    Launder & Spalding 1974, or its realizable (Shih et al. 1995) and RNG (Yakhot et al. 1992)
    variants): turbulenceProperties, the k, omega/epsilon and nut fields, their
    schemes and solvers; the momentum predictor is on (k and omega need it to converge in the
    PISO loop of a periodic pool, as measured)."""
    foam_name, second, fields = RAS_MODELS[model]
    tp = FoamFile(case / "constant" / "turbulenceProperties")
    tp["simulationType"] = "RAS"
    tp["RAS"] = {"RASModel": foam_name, "turbulence": True, "printCoeffs": True}
    _copy_closure(case, fields)
    sch = FoamFile(case / "system" / "fvSchemes")
    for term in ("div(phi,k)", f"div(phi,{second})", "div(rhoPhi,k)", f"div(rhoPhi,{second})"):
        sch["divSchemes", term] = ("Gauss", "upwind")
    sch["wallDist"] = {"method": "meshWave"}
    sol = FoamFile(case / "system" / "fvSolution")
    for name in ("k", second, "kFinal", f"{second}Final"):  # the PISO loop's final pass reads *Final
        sol["solvers", name] = {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-8,
                                "relTol": 0}
    sol["PIMPLE", "momentumPredictor"] = True


def cell_centres(case: Path) -> np.ndarray:
    """(n, 2) cell centres (m), written once by ``postProcess -func writeCellCentres``."""
    path = case / "constant" / "C"
    if not path.exists():
        path = case / "0" / "C"
    c = np.asarray(FoamFieldFile(path).internal_field, float)
    return c[:, :2]
