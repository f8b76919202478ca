"""Shared helpers: the shipped scenes, shrunk to small particle counts for fast tests."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

if worker := os.environ.get("PYTEST_XDIST_WORKER"):
    # One numba cache per xdist worker (and the runs it starts), set before numba is imported: two
    # processes adding different overloads of one function at once can leave an index naming the
    # other's data file (numba.core.caching.IndexDataCacheFile.save reads, then writes, the index).
    os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".numba-cache" / worker))
    # Two workers share the cores, so numba's threads sleep at a barrier instead of spinning:
    # beside a busy core a two-thread step at 16k took 37 ms so, 113 ms with libgomp's default.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from mps import load_scene  # noqa: E402  (after NUMBA_CACHE_DIR)

SCENES = ROOT / "scenes"


def scene(name: str, *overrides: str):
    return load_scene(SCENES / f"{name}.toml", list(overrides))


@pytest.fixture
def small_dam_break():
    # a/16: 16 x 32 fluid particles; a coarse but complete dam break.
    return scene("dam_break", "geometry.d0=0.009125", "run.frames=false")
