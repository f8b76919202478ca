"""An initial state from another solver's water (mps._initial, fishway.read_water)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from mps import SceneError, Simulation
from mps._geometry import build_particles, inside_solid
from mps._initial import sample_water

from .conftest import ROOT, SCENES, scene


def _water_block(dx: float, x1: float, y1: float):
    """Cell centres of a block of water [0, x1] x [0, y1] at spacing dx, velocity (y, -x) m/s."""
    xs = (np.arange(int(round(x1 / dx))) + 0.5) * dx
    ys = (np.arange(int(round(y1 / dx))) + 0.5) * dx
    pts = np.column_stack([g.ravel() for g in np.meshgrid(xs, ys, indexing="ij")])
    return pts, np.column_stack([pts[:, 1], -pts[:, 0]])


@pytest.mark.parametrize("dx", [0.005, 0.01, 0.02])
def test_water_maps_onto_the_lattice(dx):
    """Every lattice site inside the block and outside the weir becomes a particle (one per d0^2,
    so the water area is kept to the lattice's resolution), none outside it by more than the
    reach, each with the velocity of a sample within the reach (a linear field: |error| <=
    |grad u| x reach)."""
    s = scene("plunging", "geometry.d0=0.01")
    parts = build_particles(s)
    pts, vel = _water_block(dx, 0.46, 0.15)
    pos, u = sample_water(s, parts, pts, vel, dx)
    d0 = s.geometry.d0
    assert not inside_solid(pos, parts.solids).any()
    assert ((pos[:, 0] > 0) & (pos[:, 0] < 0.5)).all()
    inner = (pos[:, 0] < 0.46) & (pos[:, 1] > 0) & (pos[:, 1] < 0.15)
    assert inner.sum() == 46 * 15  # the block holds 46 x 15 sites of d0 = 0.01 m
    reach = 0.6 * max(dx, d0)
    assert (pos[:, 0] < 0.46 + reach).all() and (pos[:, 1] < 0.15 + reach).all()
    exact = np.column_stack([pos[:, 1], -pos[:, 0]])
    assert np.abs(u - exact).max() <= reach * np.sqrt(2) + 1e-12


def test_no_water_on_the_lattice_is_refused():
    s = scene("plunging", "geometry.d0=0.01")
    with pytest.raises(SceneError, match="initial state"):
        sample_water(s, build_particles(s), np.array([[5.0, 5.0]]), np.zeros((1, 2)), 0.01)
    with pytest.raises(SceneError, match="non-finite"):
        sample_water(s, build_particles(s), np.array([[0.1, 0.1]]), np.array([[np.nan, 0.0]]), 0.01)


def test_a_run_from_an_initial_state_starts_there_and_resumes_bit_for_bit(tmp_path):
    """The run starts with the given particles and velocities, says so in its plan and summary,
    keeps them in its directory and resumes from a checkpoint exactly as if uninterrupted."""
    over = ("geometry.d0=0.02", "run.end_time=0.2", "run.output_interval=0.05", "run.frames=false",
            "run.checkpoint_wall_seconds=1e-9")
    s = scene("plunging", *over)
    pts, vel = _water_block(0.01, 0.46, 0.18)
    pos, u = sample_water(s, build_particles(s), pts, 0.3 * vel, 0.01)
    initial = (pos, u, "a test block")
    full = Simulation(s, initial=initial)
    assert full.n_fluid == len(pos) and np.array_equal(full.vel[: full.n_fluid], u)
    assert "initial state: a test block" in full.plan()
    full.run()
    part = Simulation(s, out=tmp_path, initial=initial)
    part.run(until=0.1)
    resumed = Simulation.resume(tmp_path)
    assert resumed.n_fluid == len(pos) and resumed.initial_origin == "a test block"
    summary = resumed.run()
    assert summary["initial_state"] == "a test block"
    assert np.array_equal(resumed.pos, full.pos) and np.array_equal(resumed.vel, full.vel)


def test_cli_initial_water_names_a_missing_file(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mps", "run", str(SCENES / "plunging.toml"), "--initial-water",
                        str(tmp_path / "nope.npz"), "--out", str(tmp_path / "run")], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 2 and "nope.npz: missing" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists()


def test_water_file_carries_the_water_and_its_scene(tmp_path):
    """What one solver writes the other reads back, and a run of another pool refuses it."""
    from fishway import SceneError, Snapshot, check_same_geometry, read_water, write_water

    pts, vel = _water_block(0.01, 0.46, 0.15)
    plunging = scene("plunging")
    path = write_water(tmp_path / "w.npz", Snapshot(18.0, pts, vel, "interFoam", spacing=0.01), plunging, "a test")
    with pytest.raises(ValueError, match="exists"):
        write_water(path, Snapshot(18.0, pts, vel), plunging, "again")
    water, source, origin = read_water(path)
    assert np.array_equal(water.pos, pts) and np.array_equal(water.vel, vel) and water.t == 18.0
    assert water.spacing == 0.01 and origin == "a test" and source == plunging
    check_same_geometry(scene("plunging", "fishway.fill_depth=0.2"), source, "here")  # the water may differ
    with pytest.raises(SceneError, match="fishway.slope"):
        check_same_geometry(scene("streaming"), source, "here")
