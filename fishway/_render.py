"""Field pictures and animations of either solver, rendered off-screen with pyvista (VTK).

Both solvers hand over a pyvista dataset per output time with the same arrays (SI units):
``speed`` (m/s), ``pressure`` (Pa), ``vorticity`` (1/s, the z component of curl u) and ``water``
(1 for water, 0 for air or walls: alpha.water in the VOF cells, the particle kind for MPS).  A
particle frame is a point cloud (its vorticity from a Delaunay triangulation of the fluid
particles, ``particle_dataset``), an interFoam time a mesh of cells.  Four panels of one time
(``field_panels``, PNG) and an animation of the speed over a run's times (``speed_animation``,
GIF) are drawn the same way for both, so that the report shows like against like."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

import numpy as np

from ._files import write_atomically

FIELDS = (("speed", "speed (m/s)", "viridis"), ("pressure", "pressure (Pa)", "coolwarm"),
          ("vorticity", "vorticity (1/s)", "RdBu_r"), ("water", "water", "Blues"))
"""(array, bar title, colour map) of the four panels."""

WINDOW = (1100, 700)
"""Pixels of the four-panel picture."""
ANIMATION_WINDOW = (720, 360)
"""Pixels of an animation frame."""


def offscreen_pyvista():
    """pyvista set up for off-screen rendering (EGL where there is no display, without a warning)."""
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


def particle_dataset(points: np.ndarray, velocity: np.ndarray, pressure: np.ndarray, water: np.ndarray,
                     d0: float):
    """A point cloud of particles ((n, 2) m) with the four arrays.  The vorticity is the curl of the
    velocity interpolated linearly on a Delaunay triangulation of the water particles (triangles
    longer than 2 d0 left out: spray and the free surface are not bridged); 0 on walls."""
    pv = offscreen_pyvista()
    n = len(points)
    pts = np.zeros((n, 3))
    pts[:, :2] = points
    cloud = pv.PolyData(pts)
    vel = np.zeros((n, 3))
    vel[:, :2] = velocity[:, :2]
    cloud.point_data["speed"] = np.linalg.norm(vel, axis=1)
    cloud.point_data["pressure"] = np.asarray(pressure, float)
    cloud.point_data["water"] = np.asarray(water, float)
    vort = np.zeros(n)
    wet = np.flatnonzero(water > 0.5)
    if len(wet) >= 3:
        fluid = pv.PolyData(pts[wet])
        fluid.point_data["velocity"] = vel[wet]
        tri = fluid.delaunay_2d(alpha=2.0 * d0)
        if tri.n_cells:
            curl = tri.compute_derivative(scalars="velocity", gradient=False, vorticity=True)
            vort[wet] = np.asarray(curl.point_data["vorticity"])[:, 2]
    cloud.point_data["vorticity"] = vort
    return cloud


def cell_dataset(mesh, velocity: str = "U", pressure: str = "p", alpha: str = "alpha.water"):
    """A copy of a VOF mesh's cells with the four arrays, from its cell data ``velocity``,
    ``pressure`` and ``alpha``; the vorticity from VTK's cell-centred derivative of the velocity."""
    out = mesh.copy()
    u = np.asarray(mesh.cell_data[velocity], float)
    out.cell_data["speed"] = np.linalg.norm(u[:, :2], axis=1)
    out.cell_data["pressure"] = np.asarray(mesh.cell_data[pressure], float)
    out.cell_data["water"] = np.asarray(mesh.cell_data[alpha], float)
    curl = mesh.compute_derivative(scalars=velocity, gradient=False, vorticity=True, preference="cell")
    out.cell_data["vorticity"] = np.asarray(curl.cell_data["vorticity"])[:, 2]
    return out


def water_top(ds) -> float:
    """The highest water (m): of the water particles, or of the water cells' centres."""
    pv = offscreen_pyvista()
    xyz = ds.points if isinstance(ds, pv.PolyData) else ds.cell_centers().points
    wet = np.asarray(ds["water"]) > 0.5
    return float(np.max(np.asarray(xyz)[wet, 1], initial=0.0))


def shared_limits(datasets: list) -> dict[str, tuple[float, float]]:
    """Colour limits of each panel's array over all ``datasets`` (``_limits``)."""
    return {name: _limits(datasets, name) for name, _, _ in FIELDS}


def _limits(datasets: list, name: str) -> tuple[float, float]:
    """Colour limits shared by the datasets: symmetric for vorticity (2nd-98th percentile of |w|),
    0-1 for water, the 1st-99th percentiles otherwise (a spray particle does not set the scale)."""
    if name == "water":
        return 0.0, 1.0
    values = np.concatenate([np.asarray(d[name], float)[np.asarray(d["water"]) > 0.5] for d in datasets] or [[0.0]])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return 0.0, 1.0
    if name == "vorticity":
        top = float(np.percentile(np.abs(values), 98)) or 1.0
        return -top, top
    lo, hi = (float(v) for v in np.percentile(values, [1, 99]))
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def _add(plotter, ds, name: str, clim, cmap: str, title: str, point_size: float) -> None:
    """The array ``name`` over the water of ``ds``; the rest (air cells, wall particles) light grey
    beneath it (the water panel shows all of ``ds``)."""
    pv = offscreen_pyvista()
    cells = not isinstance(ds, pv.PolyData)  # VOF cells, else particles
    bar = {"title": title, "n_labels": 3, "fmt": "%.3g", "width": 0.6, "position_x": 0.2}
    style = {} if cells else {"style": "points", "point_size": point_size, "render_points_as_spheres": False}
    if name != "water":
        water = np.asarray(ds["water"]) > 0.5
        rest = ds.extract_cells(np.flatnonzero(~water)) if cells else ds.extract_points(~water)
        if rest.n_points:
            plotter.add_mesh(rest, color="lightgrey", lighting=False, **style)
        ds = ds.extract_cells(np.flatnonzero(water)) if cells else ds.extract_points(water)
        if ds.n_points == 0:
            return
    plotter.add_mesh(ds, scalars=name, clim=clim, cmap=cmap, scalar_bar_args=bar, lighting=False, **style)


def _frame_camera(plotter, bounds) -> None:
    """Look at the plane z = 0 straight on, ``bounds`` (x0, x1, y0, y1) filling the view."""
    x0, x1, y0, y1 = bounds[:4]
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    w, h = plotter.window_size
    aspect = (w / h) if plotter.shape == (1, 1) else (w / plotter.shape[1]) / (h / plotter.shape[0])
    plotter.camera.focal_point = (cx, cy, 0.0)
    plotter.camera.position = (cx, cy, 10.0)
    plotter.camera.up = (0.0, 1.0, 0.0)
    plotter.enable_parallel_projection()
    # Half the view's height: the box with room below for the colour bar.
    plotter.camera.parallel_scale = 0.5 * max(y1 - y0, (x1 - x0) / aspect) * 1.35
    plotter.camera.focal_point = (cx, cy - 0.12 * (y1 - y0), 0.0)
    plotter.camera.position = (cx, cy - 0.12 * (y1 - y0), 10.0)


def _png(path: Path, save) -> None:
    write_atomically(path, lambda tmp: save(tmp), suffix=".png")


def field_panels(ds, path: str | Path, title: str, bounds, point_size: float = 4.0, limits: dict | None = None) -> None:
    """Four panels (speed, pressure, vorticity, water) of one dataset as a PNG at ``path``.
    ``bounds``: (x0, x1, y0, y1) of the view (m); ``limits``: colour limits per array (default:
    from this dataset; give ``shared_limits`` of both solvers' datasets to compare them)."""
    pv = offscreen_pyvista()
    pl = pv.Plotter(shape=(2, 2), off_screen=True, window_size=WINDOW)
    for k, (name, bar, cmap) in enumerate(FIELDS):
        pl.subplot(k // 2, k % 2)
        clim = (limits or {}).get(name) or _limits([ds], name)
        _add(pl, ds, name, clim, cmap, bar, point_size)
        pl.add_text(f"{title}: {name}", font_size=8)
        _frame_camera(pl, bounds)
    _png(Path(path), lambda tmp: pl.screenshot(tmp))
    pl.close()


def speed_animation(frames: Iterable[tuple[float, object]], path: str | Path, title: str, bounds,
                    clim: tuple[float, float], point_size: float = 3.0, fps: int = 10) -> int:
    """A GIF at ``path`` of the speed over ``frames`` ((t, dataset) in time order); returns the
    number of frames drawn."""
    pv = offscreen_pyvista()
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.gif")
    pl = pv.Plotter(off_screen=True, window_size=ANIMATION_WINDOW)
    pl.open_gif(str(tmp), fps=fps)
    n = 0
    try:
        for t, ds in frames:
            pl.clear_actors()
            _add(pl, ds, "speed", clim, "viridis", "speed (m/s)", point_size)
            pl.add_text(f"{title}  t = {t:6.2f} s", font_size=9, name="label")
            if n == 0:
                _frame_camera(pl, bounds)
            pl.write_frame()
            n += 1
    finally:
        pl.close()
    if n:
        tmp.replace(path)
    else:
        tmp.unlink(missing_ok=True)
    return n
