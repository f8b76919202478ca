"""A level step of the periodic interFoam pool (issue 36): a new case of the same pool whose start
is the last written time of a finished case, with water added or removed gently, away from where
the jet enters; the interFoam side of ``mps.step_water``.

The pool's discharge is an outcome of the water it holds, so a sweep in discharge is a sweep in
water.  The new case is generated from the scene as any other (same mesh, cell for cell), then its
``0/`` fields (alpha, U, p_rgh and the closure's fields) are the finished case's last ones, and an
area ``area`` (m^2 per unit width, > 0 added, < 0 removed) of water is placed in the downstream half
of the pool, L/2 < x < L - t_w: added water fills the cell columns of that stretch whose surface is
lowest first, from the top wet cell up, each filled cell moving with the water beneath it; removed
water comes off the columns whose surface is highest, from the top down.  The water's area changes
by exactly ``area``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from foamlib import FoamFieldFile

from fishway import load_scene, write_json

from ._build import build_case
from ._case import CASE_INFO, read_case_info
from ._foam import time_dirs
from ._mesh import CaseError

FIELDS = ("alpha.water", "U", "p_rgh", "k", "epsilon", "omega", "nut", "nuTilda")
"""The fields a level takes over from the case before it (those its 0/ has)."""


def _columns(centres: np.ndarray, fw, dx: float) -> list[np.ndarray]:
    """The cells of each column of the stretch L/2 < x < L - t_w, bottom to top."""
    L, tw = fw.pool_length, fw.weir_thickness
    x = centres[:, 0]
    inside = np.flatnonzero((x - 0.5 * dx >= 0.5 * L - 1e-9) & (x + 0.5 * dx <= L - tw + 1e-9))
    cols = []
    for xc in np.unique(np.round(x[inside] / dx, 6)):
        idx = inside[np.abs(x[inside] / dx - xc) < 1e-6]
        cols.append(idx[np.argsort(centres[idx, 1])])
    return cols


def _surface(alpha: np.ndarray, col: np.ndarray) -> int:
    """Position in ``col`` of its top wet cell (alpha >= 0.5); -1 where the column is dry."""
    wet = np.flatnonzero(alpha[col] >= 0.5)
    return int(wet[-1]) if len(wet) else -1


def step_alpha(alpha: np.ndarray, velocity: np.ndarray, centres: np.ndarray, fw, dx: float,
               area: float) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, U) with ``area`` m^2 of water added (> 0) or removed (< 0) in the stretch (module
    docstring), one cell's worth (dx^2) at a time; a request the stretch cannot meet is a CaseError."""
    alpha = np.array(alpha, float)
    velocity = np.array(velocity, float)
    cols = _columns(np.asarray(centres, float), fw, dx)
    if not cols:
        raise CaseError(f"no cell column fits in {0.5 * fw.pool_length:g}-{fw.pool_length - fw.weir_thickness:g} m")
    left = abs(area) / dx**2  # in cells
    sign = 1.0 if area > 0 else -1.0
    held = sum(float(alpha[c].sum()) for c in cols)
    if sign < 0 and left > held * (1 - 1e-12):
        raise CaseError(f"area = {area:g} m^2: more water than the stretch {0.5 * fw.pool_length:g}-"
                        f"{fw.pool_length - fw.weir_thickness:g} m holds ({held * dx * dx:.4g} m^2)")
    while left > 1e-9:
        tops = np.array([_surface(alpha, c) for c in cols])
        heights = np.array([centres[c[t], 1] if t >= 0 else -np.inf for c, t in zip(cols, tops, strict=True)])
        if sign > 0:
            k = int(np.argmin(heights))
            col, t = cols[k], tops[k]
            if t < 0:
                raise CaseError("the stretch holds a dry column: no surface to add water on")
            amount = min(1.0, left)
            j = t  # fill from the top wet cell up: its own rest, then the cells above
            while amount > 1e-12:
                if j >= len(col):
                    raise CaseError(f"area = {area:g} m^2: the column at x = {centres[col[0], 0]:g} m is full "
                                    "to the top")
                room = 1.0 - alpha[col[j]]
                add = min(room, amount)
                if add > 0:
                    if alpha[col[j]] < 0.5 and j > 0:
                        velocity[col[j]] = velocity[col[j - 1]]  # moves with the water beneath it
                    alpha[col[j]] += add
                    amount -= add
                    left -= add
                j += 1
        else:
            k = int(np.argmax(heights))
            col = cols[k]
            wet = np.flatnonzero(alpha[col] > 1e-12)
            if not len(wet):  # round-off: what was left is less than a cell's 1e-12
                break
            j = int(wet[-1])
            take = min(alpha[col[j]], left, 1.0)
            alpha[col[j]] -= take
            left -= take
    return alpha, velocity


def latest_written(case: Path) -> tuple[float, Path]:
    """The case's last whole time folder (time, path); a case with none written is a CaseError."""
    times = [(t, p) for t, p in time_dirs(case) if t > 0 and (p / "alpha.water").exists() and (p / "U").exists()]
    if not times:
        raise CaseError(f"{case}: no time folder written after t = 0 to start a level from")
    return times[-1]


def build_level_case(scene_path: str | Path, dx: float, out: str | Path, previous: str | Path | None = None,
                     area: float = 0.0, overrides=(), end_time: float | None = None, perturb: float = 0.0,
                     seed: int = 0) -> Path:
    """A new case of the scene in ``out`` that starts from the last written time of the finished
    case ``previous`` (None: from the scene's water at rest) with ``area`` m^2 of water stepped
    (module docstring); ``perturb`` (m/s): a random velocity of up to that size added to the water's
    cells (a repeat's perturbed start)."""
    case = build_case(scene_path, dx, out, overrides, end_time)
    info = read_case_info(case)
    t_prev = None
    if previous is not None:
        previous = Path(previous)
        prev_info = read_case_info(previous)
        t_prev, folder = latest_written(previous)
        if info["cells"] != prev_info["cells"] or abs(info["dx"] - prev_info["dx"]) > 1e-12:
            raise CaseError(f"{previous}: another mesh ({prev_info['cells']} cells) than the level's "
                            f"({info['cells']})")
        for name in FIELDS:
            if (case / "0" / name).exists() and (folder / name).exists():
                shutil.copyfile(folder / name, case / "0" / name)
    centres = np.asarray(FoamFieldFile(case / "constant" / "C").internal_field, float)[:, :2]
    a_file, u_file = FoamFieldFile(case / "0" / "alpha.water"), FoamFieldFile(case / "0" / "U")
    alpha = np.asarray(a_file.internal_field, float)
    velocity = np.asarray(u_file.internal_field, float)
    if velocity.ndim == 1:  # the scene's rest: a uniform value
        velocity = np.tile(velocity, (len(alpha), 1))
    fw = load_scene(case / "scene.toml").fishway
    area_before = float(alpha.sum() * dx * dx)
    alpha, velocity = step_alpha(alpha, velocity, centres, fw, dx, area) if area else (alpha, velocity)
    if perturb:
        rng = np.random.default_rng(seed)
        wet = alpha >= 0.5
        velocity[wet, :2] += perturb * rng.uniform(-1.0, 1.0, (int(wet.sum()), 2))
    a_file.internal_field = np.clip(alpha, 0.0, 1.0)
    u_file.internal_field = velocity
    info.update(water_area_initial=float(np.clip(alpha, 0.0, 1.0).sum() * dx * dx),
                started_from={"case": None if previous is None else str(previous), "time": t_prev,
                              "water_area": area_before, "area_step": area, "perturb_m_s": perturb, "seed": seed})
    write_json(case / CASE_INFO, info)
    return case

