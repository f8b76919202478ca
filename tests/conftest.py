"""Shared helpers: the shipped scenes, shrunk to small particle counts for fast tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from mps import load_scene

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def scene(name: str, *overrides: str):
    return load_scene(SCENES / f"{name}.toml", list(overrides))


@pytest.fixture
def small_dam_break():
    # a/16: 16 x 32 fluid particles; a coarse but complete dam break.
    return scene("dam_break", "geometry.d0=0.009125", "run.frames=false")
