"""The cascade cross-check of the periodic pool: N pools in a row, an inflow, a free overfall.

The periodic pool stands for one pool of a long fishway.  The check: the same pools, N of them
(N >= 5), each a step Delta lower than the one before, fed at the top with the discharge the
periodic pool carried, ending in a free overfall.  Far from both ends the cascade's pools must look
like the periodic one: the middle pool's mean surface profile within the temporal scatter of the
two, and its crest discharge equal to the inflow (measured at the inlet: the water that entered).

Geometry (global x from the first pool's upstream wall, y from the first pool's floor; the flow
runs in +x and gravity is the scene's, not split: the steps make the slope):

- pool i (i = 0..N-1): water column x in [i Lp, i Lp + Lp - t] over its floor y = -i Delta,
  weir x in [i Lp + Lp - t, (i + 1) Lp] up to its crest y = P - i Delta;
- the upstream wall of pool 0 rises to P + Delta (the crest of the pool before it); above it the
  inlet, a band of water ``inlet_depth`` deep (the critical depth (q^2/g)^(1/3) rounded up to whole
  cells, at least two) with a uniform velocity q / inlet_depth (stock ``flowRateInletVelocity``,
  alpha = 1, ``fixedFluxPressure``), so every face of it carries water at the imposed rate; the wall
  goes on above it.  Why not the stock ``variableHeightFlowRate`` pair, which imposes the rate on the
  wet part of a taller face: it decides a face's alpha from the sign of the last flux, so a
  part-wet top cell flips dry and wet on alternate steps and carries air, and at one or two wet
  cells the water delivered fell to 0.90 of the rate asked (measured, k-epsilon plunging pool,
  dx = 0.01 m);
- past the last weir an outfall chamber ``OUTFALL`` long whose floor (y = -N Delta) and far side
  are open to the atmosphere: the nappe falls out freely;
- the top is the periodic mesh's top (P + k Delta over pool 0's floor), so every pool has at least
  the periodic pool's air.

One block per rectangle of the global grid of x and y levels that is water or air; blockMesh
joins neighbouring blocks through their shared vertices, unlisted faces are walls.  Each pool's
crest section (x = (i + 1) Lp, crest to top) is a faceZone with a flux function object, as the
periodic pool's crest patch is.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from foamlib import FoamFieldFile, FoamFile

from fishway import Scene, dump_toml, read_json, scene_file_tree, write_json

from ._build import write_turbulence
from ._case import (
    CASE_FORMAT,
    check_case_size,
    check_end_time,
    mesh_and_centres,
    read_case_info,
    write_case_atomically,
    write_fluid,
)
from ._mesh import CaseError, PoolMesh, _cells, initial_alpha

OUTFALL = 0.2
"""m: length of the outfall chamber past the last weir (the plunging nappe lands within 0.2 m)."""
KIND = "cascade"
MIN_POOLS = 5


@dataclass(frozen=True)
class CascadeMesh:
    pool_length: float
    weir_thickness: float
    weir_height: float
    drop: float
    top: float
    dx: float
    pools: int
    inlet_depth: float
    """m: depth of the inlet band over the crest height P + Delta (whole cells)."""

    @classmethod
    def of(cls, fw, dx: float, pools: int, inflow: float = 0.0, g: float = 9.81) -> "CascadeMesh":
        """The mesh of ``pools`` pools fed with ``inflow`` (m^2/s) under gravity ``g`` (m/s^2)."""
        if not isinstance(pools, int) or pools < MIN_POOLS:
            raise CaseError(f"--cascade: the cascade needs at least {MIN_POOLS} pools (the middle one far from "
                            f"both ends), got {pools!r}")
        periodic = PoolMesh.of(fw, dx)  # the same dx checks, the same top
        _cells(OUTFALL, dx, "cascade outfall length (0.2 m)")
        critical = (inflow**2 / g) ** (1 / 3) if inflow > 0 and g > 0 else 0.0
        depth = max(2, math.ceil(critical / dx - 1e-9)) * dx
        if fw.weir_height + fw.drop + depth > periodic.top - dx + 1e-12:
            raise CaseError(f"--inflow: {inflow:g} m^2/s needs an inlet {depth:g} m deep over the crest, more than "
                            f"the air above it (fishway.top = {periodic.top:g} m)")
        return cls(fw.pool_length, fw.weir_thickness, fw.weir_height, fw.drop, periodic.top, dx, pools, depth)

    @property
    def x_levels(self) -> list[float]:
        L, t = self.pool_length, self.weir_thickness
        xs = {0.0, self.pools * L + OUTFALL}
        for i in range(self.pools):
            xs |= {i * L, i * L + L - t, (i + 1) * L}
        return sorted(xs)

    @property
    def y_levels(self) -> list[float]:
        P, D = self.weir_height, self.drop
        ys = {self.top}
        ys |= {-i * D for i in range(self.pools + 1)}
        ys |= {P - i * D for i in range(-1, self.pools)}
        ys.add(P + D + self.inlet_depth)
        return sorted(round(y, 12) for y in ys)

    def floor(self, x_mid: float) -> float:
        """Lowest water height of the column holding x_mid: a pool floor, a crest, the outfall bottom."""
        L, t = self.pool_length, self.weir_thickness
        i = int(x_mid // L)
        if i >= self.pools:
            return -self.pools * self.drop
        return -i * self.drop + (self.weir_height if x_mid - i * L > L - t else 0.0)

    def n(self, length: float) -> int:
        return int(round(length / self.dx))

    @property
    def blocks(self) -> list[tuple[int, int]]:
        X, Y = self.x_levels, self.y_levels
        return [(i, j) for i in range(len(X) - 1) for j in range(len(Y) - 1)
                if Y[j] >= self.floor(0.5 * (X[i] + X[i + 1])) - 1e-12]

    @property
    def n_cells(self) -> int:
        X, Y = self.x_levels, self.y_levels
        return sum(self.n(X[i + 1] - X[i]) * self.n(Y[j + 1] - Y[j]) for i, j in self.blocks)

    def block_mesh_dict(self) -> dict:
        X, Y = self.x_levels, self.y_levels
        dz = self.dx
        index: dict[tuple[int, int, int], int] = {}
        vertices: list[list[float]] = []

        def v(i, j, k):
            if (i, j, k) not in index:
                index[(i, j, k)] = len(vertices)
                vertices.append([X[i], Y[j], k * dz])
            return index[(i, j, k)]

        blocks = self.blocks
        entries, front_back, inlet, atmosphere = [], [], [], []
        x_end = self.pools * self.pool_length
        j_top = len(Y) - 2
        for i, j in blocks:
            h = [v(i, j, 0), v(i + 1, j, 0), v(i + 1, j + 1, 0), v(i, j + 1, 0),
                 v(i, j, 1), v(i + 1, j, 1), v(i + 1, j + 1, 1), v(i, j + 1, 1)]
            entries += ["hex", h, [self.n(X[i + 1] - X[i]), self.n(Y[j + 1] - Y[j]), 1], "simpleGrading", [1, 1, 1]]
            front_back += [[h[0], h[3], h[2], h[1]], [h[4], h[5], h[6], h[7]]]
            left = [h[0], h[4], h[7], h[3]]
            right = [h[1], h[2], h[6], h[5]]
            bottom = [h[0], h[1], h[5], h[4]]
            top = [h[3], h[7], h[6], h[2]]
            if i == 0 and -1e-12 <= Y[j] - self.weir_height - self.drop < self.inlet_depth - 1e-12:
                inlet.append(left)
            if j == j_top:
                atmosphere.append(top)
            if X[i] >= x_end - 1e-12:  # the outfall: open floor and far side
                if i == len(X) - 2:
                    atmosphere.append(right)
                if abs(Y[j] - self.floor(0.5 * (X[i] + X[i + 1]))) < 1e-12:
                    atmosphere.append(bottom)
        boundary = [
            ("inlet", {"type": "patch", "faces": inlet}),
            ("atmosphere", {"type": "patch", "faces": atmosphere}),
            ("frontAndBack", {"type": "empty", "faces": front_back}),
        ]
        return {"scale": 1, "vertices": vertices, "blocks": entries, "edges": [], "boundary": boundary,
                "defaultPatch": {"name": "walls", "type": "wall"}, "mergePatchPairs": []}


def build_cascade_case(scene: Scene, dx: float, out: str | Path, pools: int, inflow: float | None = None,
                       end_time: float | None = None, periodic_case: str | Path | None = None) -> Path:
    """Write the cascade case of a fishway scene: ``pools`` pools fed with ``inflow`` (m^2/s), or
    with the developed crest discharge of the interFoam case ``periodic_case`` (its summary.json),
    which the summary then checks the middle pool against."""
    fw = scene.fishway
    if fw is None:
        raise CaseError(f"{scene.scene.name}: --cascade needs a fishway scene (a [fishway] table)")
    if periodic_case is not None:
        path = Path(periodic_case) / "summary.json"
        if not path.exists():
            raise CaseError(f"--match: {path} not found (run the periodic case first)")
        periodic = read_json(path, "the periodic case's summary", keys=("q_crest",))
        if inflow is None:
            inflow = float(periodic["q_crest"])
        periodic_case = str(Path(periodic_case).resolve())
    if inflow is None:
        raise CaseError("--inflow: give the discharge (m^2/s) or --match a finished periodic case")
    if not (isinstance(inflow, (int, float)) and inflow > 0 and math.isfinite(inflow)):
        raise CaseError(f"--inflow: the discharge per unit width must be a positive number of m^2/s, got {inflow!r}")
    g = scene.effects.gravity.acceleration if scene.effects.gravity else (0.0, 0.0)
    mesh = CascadeMesh.of(fw, dx, pools, float(inflow), math.hypot(*g))
    check_end_time(end_time)
    check_case_size(mesh.n_cells, math.ceil(end_time if end_time is not None else scene.run.end_time) + 1, out)
    # Full gravity, no split: the steps make the slope.
    return write_case_atomically(out, lambda case: _write(case, scene, mesh, inflow, end_time, periodic_case),
                                 split_gravity=False)


def _write(case: Path, scene: Scene, mesh: CascadeMesh, inflow: float, end_time, periodic_case) -> None:
    fw, dx = scene.fishway, mesh.dx
    bm = FoamFile(case / "system" / "blockMeshDict")
    for k, val in mesh.block_mesh_dict().items():
        bm[k] = val
    g = scene.effects.gravity.acceleration if scene.effects.gravity else (0.0, 0.0)
    write_fluid(case, scene, g)
    write_turbulence(case, scene, dx)  # the periodic pool's closure (its inlet takes the seed k, eps/omega)
    rate = float(inflow * dx)  # m^3/s: dz = dx
    FoamFieldFile(case / "0" / "U")["boundaryField", "inlet", "volumetricFlowRate"] = rate

    t_end = float(end_time if end_time is not None else scene.run.end_time)
    cd = FoamFile(case / "system" / "controlDict")
    cd["endTime"] = t_end
    cd["writeInterval"] = t_end / math.ceil(t_end)  # restart points about 1 s apart, the end time one of them
    cd["functions", "freeSurface", "writeInterval"] = float(scene.run.output_interval)
    functions = dict(cd["functions"])
    for name in ("readURef", "crest", "crestDepth", "midPool", "magSqrU", "waterKineticEnergy", "gauges"):
        functions.pop(name, None)  # the periodic pool's measures; the cascade has its own below
    actions = []
    L, D, P, eps = fw.pool_length, fw.drop, fw.weir_height, 0.25 * dx
    for i in range(mesh.pools):
        x = (i + 1) * L
        actions += [
            {"name": f"crest{i}Faces", "type": "faceSet", "action": "new", "source": "boxToFace",
             "boxes": [[x - eps, P - i * D - eps, -1.0], [x + eps, mesh.top + 1.0, 1.0]]},
            {"name": f"crest{i}", "type": "faceZoneSet", "action": "new", "source": "setAndNormalToFaceZone",
             "faceSet": f"crest{i}Faces", "normal": [1.0, 0.0, 0.0]},
        ]
        functions[f"crest{i}"] = {
            "type": "surfaceFieldValue", "libs": ["fieldFunctionObjects"], "writeControl": "timeStep",
            "writeInterval": 1, "log": False, "writeFields": False, "regionType": "faceZone",
            "name": f"crest{i}", "operation": "sum", "fields": ["alphaPhi0.water"]}
    functions["inflow"] = {  # the water that actually enters (the imposed rate is of the mixture)
        "type": "surfaceFieldValue", "libs": ["fieldFunctionObjects"], "writeControl": "timeStep",
        "writeInterval": 1, "log": False, "writeFields": False, "regionType": "patch", "name": "inlet",
        "operation": "sum", "fields": ["alphaPhi0.water"]}
    cd["functions"] = functions
    FoamFile(case / "system" / "topoSetDict")["actions"] = actions
    (case / "case.foam").write_text("")
    (case / "scene.toml").write_text(dump_toml(scene_file_tree(scene)))

    centres = mesh_and_centres(case)
    # Each pool still at the periodic fill over its own floor; the outfall dry.
    pool = np.floor(centres[:, 0] / L).astype(int)
    over_floor = centres.copy()
    over_floor[:, 1] += pool * D  # height over the own pool's floor
    alpha = np.where(pool < mesh.pools, initial_alpha(over_floor, fw.fill_depth, dx), 0.0)
    # Pool 0 starts full to the top of the inlet band, so the inflow enters water from the first step
    # (the spin-up is shorter; the developed period is long after that water has drained).
    level0 = max(fw.fill_depth, P + D + mesh.inlet_depth)
    first = pool == 0
    alpha[first] = initial_alpha(over_floor[first], level0, dx)
    FoamFieldFile(case / "0" / "alpha.water").internal_field = alpha
    info = {
        "kind": KIND, "case_format": CASE_FORMAT[KIND], "scene": scene.name, "solver": "interFoam", "dx": dx, "dz": dx,
        "cells": int(len(centres)), "cells_expected": mesh.n_cells, "pools": mesh.pools,
        "inflow": float(inflow), "end_time": t_end, "output_interval": float(scene.run.output_interval),
        "developed_from": float(fw.developed_from), "top": mesh.top, "periodic_case": periodic_case,
        "water_area_initial": float(alpha.sum() * dx * dx), "first_pool_level": level0,
        "inlet_depth": mesh.inlet_depth, "inlet_velocity": float(inflow / mesh.inlet_depth), "wall_time_s": 0.0,
    }
    if info["cells"] != mesh.n_cells:
        raise CaseError(f"{case}: blockMesh made {info['cells']} cells, the block structure has {mesh.n_cells}")
    write_json(case / "case.json", info)


def summarise_cascade(case: str | Path, log=print) -> dict:
    """Each pool's mean crest discharge over the developed period, the middle pool's mean surface
    profile in pool coordinates and, when the case names its periodic case, the check against it."""
    from fishway import load_scene

    from ._results import cumulative, read_dat, surface_points, surface_profile

    case = Path(case)
    info = read_case_info(case)
    scene = load_scene(case / "scene.toml")
    fw = scene.fishway
    d0, dz, L, D = scene.geometry.d0, info["dz"], fw.pool_length, fw.drop
    ta = fw.developed_from
    q = []
    for i in range(info["pools"]):
        tab = read_dat(case, f"crest{i}")
        t, vol = cumulative(tab, 1)
        tb = float(t[-1])
        if tb - ta < 2 * info["output_interval"] - 1e-9:
            raise CaseError(f"{case}: the run ended at {tb:g} s, too soon after fishway.developed_from = {ta:g} s")
        q.append((float(np.interp(tb, t, vol)) - float(np.interp(ta, t, vol))) / dz / (tb - ta))
    tab = read_dat(case, "inflow")  # into the domain: the flux is negative (outward normal)
    t, vol = cumulative(tab, 1)
    q_in = -(float(np.interp(tb, t, vol)) - float(np.interp(ta, t, vol))) / dz / (tb - ta)
    mid = info["pools"] // 2
    bins = np.arange(0.0, L + 1e-9, 2 * d0)
    xb = 0.5 * (bins[1:] + bins[:-1])
    prof = []
    for t, pts in surface_points(case):
        if t < ta - 1e-9 or not len(pts):
            continue
        local = pts[(pts[:, 0] >= mid * L) & (pts[:, 0] <= (mid + 1) * L)] - np.array([mid * L, -mid * D])
        prof.append(surface_profile(local, bins))
    if not prof:
        raise CaseError(f"{case}: no free-surface lines in the developed period")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        eta_mean, eta_std = np.nanmean(prof, axis=0), np.nanstd(prof, axis=0)
    summary = {
        "scene": scene.name, "solver": "interFoam", "kind": KIND, "dx": info["dx"], "cells": info["cells"],
        "pools": info["pools"], "inflow": info["inflow"], "developed_period_s": [ta, tb],
        "wall_time_s": info["wall_time_s"], "q_crest_per_pool": q, "middle_pool": mid,
        "inflow_measured": q_in, "middle_pool_q_over_inflow": q[mid] / q_in,
        "surface_x": xb.tolist(), "surface_mean": eta_mean.tolist(), "surface_std": eta_std.tolist(),
    }
    if info.get("periodic_case"):
        summary["check"] = cascade_check(summary, read_json(Path(info["periodic_case"], "summary.json"),
                                                                   "the periodic case's summary"),
                                         fw)
    write_json(case / "summary.json", summary)
    c = summary.get("check")
    log(f"cascade of {info['pools']} pools (inflow {info['inflow']:.4g} m^2/s set, {q_in:.4g} measured): "
        "crest q per pool "
        + ", ".join(f"{v:.4g}" for v in q)
        + (f"; middle pool against the periodic pool: surface RMS {c['surface_rms']:.4f} m against scatter "
           f"{c['scatter_rms']:.4f} m (tolerance {c['surface_tolerance']:.4f} m), {100 * c['within_scatter']:.0f} % "
           "of stations within it" if c else ""))
    return summary


SURFACE_RESOLUTION = 0.5
"""Cells: the least surface difference the check can tell, half a cell (the alpha = 0.5 line of one
surface on two meshes moves by up to that); a steady flow has almost no temporal scatter."""


def cascade_check(cascade: dict, periodic: dict, fw) -> dict:
    """The middle pool against the periodic pool, station by station on the pool (weir excluded):
    the RMS difference of the mean surfaces against the RMS of their combined temporal scatter
    sqrt(std_c^2 + std_p^2), floored at SURFACE_RESOLUTION cells, and the share of stations whose
    difference is within it."""
    xc = np.asarray(cascade["surface_x"])
    xp = np.asarray(periodic["surface_x"], float)
    ec, sc = np.asarray(cascade["surface_mean"], float), np.asarray(cascade["surface_std"], float)
    ep = np.interp(xc, xp, np.asarray(periodic["surface_mean"], float))
    sp = np.interp(xc, xp, np.asarray(periodic["surface_std"], float))
    pool = (xc < fw.pool_length - fw.weir_thickness) & np.isfinite(ec) & np.isfinite(ep)
    diff = ec[pool] - ep[pool]
    scatter = np.sqrt(sc[pool] ** 2 + sp[pool] ** 2)
    floor = SURFACE_RESOLUTION * float(cascade["dx"])
    scatter_rms = float(np.sqrt(np.mean(scatter**2)))
    tolerance = max(scatter_rms, floor)
    return {
        "stations": int(pool.sum()),
        "surface_rms": float(np.sqrt(np.mean(diff**2))),
        "scatter_rms": scatter_rms,
        "resolution_floor": floor,
        "surface_tolerance": tolerance,
        "within_scatter": float(np.mean(np.abs(diff) <= np.maximum(scatter, floor))),
        "agrees": bool(np.sqrt(np.mean(diff**2)) <= tolerance),
        "periodic_q": periodic["q_crest"],
        "inflow_over_periodic_q": cascade["inflow_measured"] / periodic["q_crest"],
        "middle_pool_q": cascade["q_crest_per_pool"][cascade["middle_pool"]],
    }
