"""A particle run's folder: scene, series, frames (.vtu + .pvd for ParaView), summary and
checkpoint, and the reader of its frames.

Every file is written atomically with the user's umask, so an interrupted run never leaves a
half-written file; every file read back is checked and a bad one named in one line.
"""

from __future__ import annotations

import io
import json
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterator

import meshio
import numpy as np

from ._files import (
    RunFileError,
    atomic_write,
    read_csv_rows,
    read_npz,
    require_finite,
    to_jsonable,
    write_atomically,
    write_csv,
    write_json,
)
from ._folders import folder_tool
from ._provenance import PROVENANCE, write_provenance
from ._render import offscreen_pyvista, particle_dataset
from ._snapshot import Snapshot


class RunDirectory:
    SCENE = "scene.toml"
    SERIES = "series.csv"
    SUMMARY = "summary.json"
    CHECKPOINT = "checkpoint.npz"
    PVD = "frames.pvd"
    FRAMES = "frames"
    INITIAL = "initial_state.npz"
    """Where a run that did not start from the scene's water at rest keeps its initial particles."""
    OUTPUTS = (SERIES, SUMMARY, CHECKPOINT, PVD, FRAMES, "fishway.json", "pictures", PROVENANCE)
    """What a run writes after its scene (and initial state): cleared when a run starts again."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def holds_run(self) -> bool:
        return any((self.path / f).exists() for f in (self.SCENE, self.CHECKPOINT, self.SUMMARY))

    def is_mps_run(self) -> bool:
        return self.path.is_dir() and folder_tool(self.path) == "mps"

    def has_checkpoint(self) -> bool:
        return (self.path / self.CHECKPOINT).exists()

    def clear_outputs(self) -> None:
        """Remove what an earlier run in this folder wrote after its scene (a run started again)."""
        for name in self.OUTPUTS:
            p = self.path / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()

    def write_scene(self, toml_text: str) -> None:
        atomic_write(self.path / self.SCENE, toml_text)

    def write_series(self, rows: list[dict]) -> None:
        write_csv(self.path / self.SERIES, rows)

    def write_frame(self, index: int, t: float, points: np.ndarray, point_data: dict, frames: list) -> list:
        """Write frames/frame_NNNNN.vtu and rewrite the .pvd index (frames: list of (t, relpath))."""
        rel = f"{self.FRAMES}/frame_{index:05d}.vtu"
        pts3 = np.zeros((len(points), 3))
        pts3[:, :2] = points
        mesh = meshio.Mesh(pts3, [("vertex", np.arange(len(points)).reshape(-1, 1))], point_data=point_data)
        write_atomically(self.path / rel, lambda tmp: meshio.write(tmp, mesh, file_format="vtu", binary=True),
                         suffix=".vtu")
        frames = [f for f in frames if f[1] != rel] + [(t, rel)]
        frames.sort()
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
        lines += [f'    <DataSet timestep="{tt!r}" part="0" file="{ff}"/>' for tt, ff in frames]
        lines += ["  </Collection>", "</VTKFile>", ""]
        atomic_write(self.path / self.PVD, "\n".join(lines))
        return frames

    def write_provenance(self, record: dict) -> None:
        """provenance.json: how this run was made (``fishway.provenance``), earlier sessions kept."""
        write_provenance(self.path, record)

    def write_summary(self, summary: dict) -> None:
        write_json(self.path / self.SUMMARY, summary)

    def write_checkpoint(self, arrays: dict, meta: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, meta=np.array(json.dumps(meta, default=to_jsonable)), **arrays)
        atomic_write(self.path / self.CHECKPOINT, buf.getvalue())

    def write_initial(self, pos: np.ndarray, vel: np.ndarray, origin: str) -> None:
        buf = io.BytesIO()
        np.savez(buf, pos=pos, vel=vel, origin=np.array(origin))
        atomic_write(self.path / self.INITIAL, buf.getvalue())

    def read_initial(self):
        """(pos, vel, origin) of the run's initial fluid particles, or None (the scene's water)."""
        path = self.path / self.INITIAL
        if not path.exists():
            return None
        what = "the run's initial state"
        z = read_npz(path, what, keys=("pos", "vel", "origin"))
        pos, vel = z["pos"], z["vel"]
        if pos.ndim != 2 or pos.shape[1:] != (2,) or vel.shape != pos.shape or not len(pos):
            raise RunFileError(f"{path}: pos and vel must be (n, 2) arrays of one n > 0 ({what})")
        require_finite(path, {"pos": pos, "vel": vel}, what)
        return pos, vel, str(z["origin"])

    def read_checkpoint(self) -> tuple[dict, dict]:
        """The checkpoint's arrays and its metadata, checked: every array the run needs is there,
        finite, and the metadata is whole (a truncated or edited checkpoint is named in one line)."""
        path = self.path / self.CHECKPOINT
        what = "the run's checkpoint; resume from an earlier copy or run the scene again"
        arrays = read_npz(path, what, keys=("meta", "pos", "vel", "p", "n", "status", "passes"))
        try:
            meta = json.loads(str(arrays.pop("meta")))
        except json.JSONDecodeError:
            raise RunFileError(f"{path}: its metadata is not valid JSON ({what})") from None
        need = ("t", "steps", "output_index", "rows", "frames", "n_total")
        if not isinstance(meta, dict) or any(k not in meta for k in need):
            raise RunFileError(f"{path}: its metadata lacks {', '.join(k for k in need if k not in meta)} ({what})")
        require_finite(path, arrays, what)
        for key in ("t", "dt_last", "wall_time"):
            v = meta.get(key, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise RunFileError(f"{path}: its metadata's {key} = {v!r} is not a finite number ({what})")
        return arrays, meta

    def read_series(self) -> list[dict]:
        path = self.path / self.SERIES
        if not path.exists():
            raise FileNotFoundError(f"{path}: no series (not a run folder?)")
        return read_csv_rows(path, "the run's series")

    def field_frames(self, d0: float, t_min: float = -math.inf) -> Iterator[tuple[float, object]]:
        """(t, pyvista point cloud with speed, pressure, vorticity and water) of each frame at
        t >= t_min, read as one series through pyvista's .pvd reader (``fishway._render``)."""
        pvd = self.path / self.PVD
        if not pvd.exists():
            raise FileNotFoundError(f"{pvd}: no frames (was the run made with run.frames = false?)")
        pv = offscreen_pyvista()
        reader = pv.get_reader(str(pvd))
        for t in reader.time_values:
            if t < t_min - 1e-9:
                continue
            reader.set_active_time_value(t)
            grid = reader.read()[0]
            kind = np.asarray(grid.point_data["kind"])
            yield float(t), particle_dataset(np.asarray(grid.points)[:, :2], np.asarray(grid.point_data["velocity"]),
                                             np.asarray(grid.point_data["pressure"]), (kind == 0).astype(float), d0)

    def read_frames(self, t_min: float = -math.inf) -> Iterator[Snapshot]:
        """The fluid particles of each frame at t >= t_min, in time order (every one, spray too)."""
        pvd = self.path / self.PVD
        if not pvd.exists():
            raise FileNotFoundError(f"{pvd}: no frames (was the run made with run.frames = false?)")
        try:
            entries = sorted((float(d.get("timestep")), d.get("file"))
                             for d in ET.parse(pvd).getroot().iter("DataSet"))
        except (ET.ParseError, TypeError, ValueError) as e:
            raise RunFileError(f"{pvd}: not a whole frame index ({e}); resume the run to write it again") from None
        for t, rel in entries:
            if t < t_min - 1e-9:
                continue
            path = self.path / rel
            try:
                m = meshio.read(path)
                fluid = m.point_data["kind"] == 0
                snap = Snapshot(t, m.points[fluid, :2], m.point_data["velocity"][fluid, :2], "mps",
                                m.point_data["number_density"][fluid])
            except Exception as e:  # meshio raises many kinds on a cut or foreign file
                raise RunFileError(f"{path}: not a frame this run wrote ({type(e).__name__}: "
                                   f"{str(e).splitlines()[0] if str(e) else ''})") from None
            yield snap
