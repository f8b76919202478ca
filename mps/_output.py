"""A run directory: scene, series, frames (.vtu + .pvd for ParaView), summary and checkpoint.

Every file is written atomically (to a temporary name in the same folder, then renamed), so an
interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path

import meshio
import numpy as np


def atomic_write(path: Path, data: bytes | str) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path: Path, obj) -> None:
    atomic_write(path, json.dumps(obj, indent=2, sort_keys=False, default=_jsonable) + "\n")


def write_csv(path: Path, rows: list[dict]) -> None:
    """Rows (dicts) as CSV, columns in first-seen order, floats at full precision; atomic."""
    if not rows:
        return
    cols = list(rows[0].keys())
    for r in rows[1:]:
        cols += [c for c in r if c not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write(path, buf.getvalue())


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


class RunDirectory:
    SCENE = "scene.toml"
    SERIES = "series.csv"
    SUMMARY = "summary.json"
    CHECKPOINT = "checkpoint.npz"
    PVD = "frames.pvd"

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def holds_run(self) -> bool:
        return any((self.path / f).exists() for f in (self.SCENE, self.CHECKPOINT, self.SUMMARY))

    def write_scene(self, toml_text: str) -> None:
        atomic_write(self.path / self.SCENE, toml_text)

    def write_series(self, rows: list[dict]) -> None:
        write_csv(self.path / self.SERIES, rows)

    def write_frame(self, index: int, t: float, points: np.ndarray, point_data: dict, frames: list) -> None:
        """Write frames/frame_NNNNN.vtu and rewrite the .pvd index (frames: list of (t, relpath))."""
        rel = f"frames/frame_{index:05d}.vtu"
        target = self.path / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        pts3 = np.zeros((len(points), 3))
        pts3[:, :2] = points
        mesh = meshio.Mesh(pts3, [("vertex", np.arange(len(points)).reshape(-1, 1))], point_data=point_data)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".frame.", suffix=".vtu")
        os.close(fd)
        try:
            meshio.write(tmp, mesh, file_format="vtu", binary=True)
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        frames = [f for f in frames if f[1] != rel] + [(t, rel)]
        frames.sort()
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
        lines += [f'    <DataSet timestep="{tt!r}" part="0" file="{ff}"/>' for tt, ff in frames]
        lines += ["  </Collection>", "</VTKFile>", ""]
        atomic_write(self.path / self.PVD, "\n".join(lines))
        return frames

    def write_summary(self, summary: dict) -> None:
        write_json(self.path / self.SUMMARY, summary)

    def write_checkpoint(self, arrays: dict, meta: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, meta=np.array(json.dumps(meta, default=_jsonable)), **arrays)
        atomic_write(self.path / self.CHECKPOINT, buf.getvalue())

    INITIAL = "initial_state.npz"
    """Where a run that did not start from the scene's water at rest keeps its initial particles."""

    def write_initial(self, pos: np.ndarray, vel: np.ndarray, origin: str) -> None:
        buf = io.BytesIO()
        np.savez(buf, pos=pos, vel=vel, origin=np.array(origin))
        atomic_write(self.path / self.INITIAL, buf.getvalue())

    def read_initial(self):
        """(pos, vel, origin) of the run's initial fluid particles, or None (the scene's water)."""
        path = self.path / self.INITIAL
        if not path.exists():
            return None
        with np.load(path) as z:
            return z["pos"], z["vel"], str(z["origin"])

    def read_checkpoint(self) -> tuple[dict, dict]:
        path = self.path / self.CHECKPOINT
        if not path.exists():
            raise FileNotFoundError(f"{path}: no checkpoint to resume from")
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
        return arrays, meta
