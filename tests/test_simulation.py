"""Whole runs at small particle counts: dam break against Martin & Moyce, still tank, outputs, resume."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import meshio
import numpy as np
import pytest

from mps import GRADIENTS, Simulation, front_error

from .conftest import ROOT, SCENES, scene

A = 0.146  # m, column width of scenes/dam_break.toml


@pytest.fixture(scope="module", params=["laminar", "k_epsilon"])
def dam_break_run(request):
    """The dam break at a/16 (16 x 32 fluid particles) through the impact on the far wall (T = 5.2),
    laminar (the scene) and with the k-epsilon closure (a hard case for it: the impact's strain)."""
    closure = [] if request.param == "laminar" else ['effects.turbulence={model="k_epsilon"}']
    s = scene("dam_break", "geometry.d0=0.009125", "run.frames=false", "run.end_time=0.45", *closure)
    sim = Simulation(s)
    summary = sim.run()
    return sim, summary


def test_dam_break_front_follows_martin_moyce(dam_break_run):
    sim, _ = dam_break_run
    t = np.array([r["t"] for r in sim.rows])
    x = np.array([r["front_x"] for r in sim.rows])
    raw = front_error(t, x, A)
    shifted = front_error(t, x, A, shift=0.175)
    assert raw["points"] >= 10
    # Standard MPS runs ahead of the experiment (Koshizuka & Oka: Z(2) = 2.63 against 2.35 measured,
    # i.e. +0.28); the gate's late opening accounts for ~0.1-0.2 in T, ~0.3 in Z at the front's speed.
    # At a/16 the front is resolved to +-0.06 a.  Raw RMS within 0.35 a, with the stated shift 0.2 a.
    assert raw["rms"] < 0.35, raw
    assert shifted["rms"] < 0.2, shifted
    # The front must run ahead, never behind, of the measurement (ideal release): a sign check.
    assert np.mean(np.array(raw["Z_sim"]) - np.array(raw["Z_measured"])) > 0


def test_dam_break_through_impact_stays_sound(dam_break_run):
    _assert_sound_through_impact(*dam_break_run)


def _every_gradient(defects: dict[str, str], **xfail):
    """The registry's gradients as parameters, those with a measured defect marked xfail."""
    return [pytest.param(g, marks=pytest.mark.xfail(reason=defects[g], **xfail)) if g in defects else g
            for g in sorted(GRADIENTS)]


@pytest.mark.parametrize("gradient", _every_gradient({"seed": (
    "known defect, measured: the seed's (p_j - p_i) gradient blows up; its velocities drive dt "
    "down so far that the run did not reach T = 5.2 in 12 minutes")}, run=False))
def test_dam_break_through_impact_stays_sound_with_each_gradient(gradient):
    """Every registered gradient through the impact on the far wall (a/16, laminar): the hard case
    of a new gradient is tested by construction."""
    s = scene("dam_break", "geometry.d0=0.009125", "run.frames=false", "run.end_time=0.45",
              f"numerics.gradient={gradient!r}")
    sim = Simulation(s)
    _assert_sound_through_impact(sim, sim.run())


def _assert_sound_through_impact(sim, summary):
    assert summary["status"] == "completed"
    # The front reaches the far wall (x = 4a) and the run goes on past the impact.
    assert max(r["front_x"] for r in sim.rows) > 3.9 * A
    assert all(r["n_fluid"] == sim.n_fluid for r in sim.rows)
    assert summary["max_wall_penetrations"] == 0
    assert summary["max_escaped"] == 0
    assert np.isfinite(sim.pos).all() and np.isfinite(sim.p).all()
    assert summary["ppe"]["failures"] == 0 and summary["ppe"]["max_residual"] <= 10 * 1e-6
    # Energy: the water cannot gain energy; kinetic energy stays below the potential energy released.
    g, rho = 9.81, 1000.0
    ke_max = max(r["kinetic_energy"] for r in sim.rows)
    pe_column = rho * g * (A * 2 * A) * A  # m g h_cm per unit depth, h_cm = a
    assert ke_max < pe_column


@pytest.mark.parametrize("gradient", _every_gradient({"seed": (
    "known defect, measured 2026-12-15: with the seed's (p_j - p_i) gradient the resting pool gains "
    "energy from 0.16 s, before the impact (+0.88 of the block's drop energy by 0.28 s, dt 5.6e-5 s)")},
    run=False))
def test_block_dropped_into_a_pool_stays_sound_with_each_gradient(gradient):
    """A plunging impact, the fishway nappe's hard case: a 0.1 m square block falls 0.45 m (3.0 m/s
    at impact) into a 0.05 m pool in a 0.3 m tank, 0.6 s (d0 = 0.01 m; walls 1.6 m high, above the
    splash: its fastest particle, 5 m/s, rises 1.3 m).  Sound as the dam break,
    and the water never gains energy: before the impact the fall keeps it (viscosity and the
    pool's settling only take), at and after the impact the splash dissipates it.

    Measured (mechanical energy E = KE + PE of all fluid particles, against the block's drop
    energy m g h, h = 0.5 m): corrected_shell at most -0.0003 before the impact, -0.43 at the
    end; min_pressure -0.0008 and -0.50; the seed's gradient +0.88 by 0.28 s (the xfail)."""
    s = scene("still_tank", "geometry.tank.length=0.3", "geometry.tank.height=1.6",
              "geometry.fluid=[{x=[0.0,0.3],y=[0.0,0.05]},{x=[0.1,0.2],y=[0.5,0.6]}]",
              "run.end_time=0.6", "run.output_interval=0.02", "run.frames=false", 'scene.diagnostics="none"',
              f"numerics.gradient={gradient!r}")
    sim = Simulation(s)
    mass = s.fluid.density * sim.d0**2  # per particle, per unit depth

    def energy() -> float:
        v, y = sim.vel[: sim.n_fluid], sim.pos[: sim.n_fluid, 1]
        return 0.5 * mass * float((v * v).sum()) + mass * 9.81 * float(y.sum())

    drop_energy = 100 * mass * 9.81 * 0.5  # the block's 100 particles over h = 0.5 m
    e0, excess = energy(), []
    for t in sim.output_times():
        sim.run(until=t)
        excess.append((energy() - e0) / drop_energy)
    summary = sim.run()
    assert summary["status"] == "completed"
    assert all(r["n_fluid"] == sim.n_fluid for r in sim.rows)
    assert summary["max_wall_penetrations"] == 0 and summary["max_escaped"] == 0
    assert np.isfinite(sim.pos).all() and np.isfinite(sim.vel).all() and np.isfinite(sim.p).all()
    assert summary["ppe"]["failures"] == 0
    # Never more energy than at the start: 0.5 % of the drop energy is the round-off allowance;
    # the measured excess is negative throughout, and a step that feeds the water exceeds it.
    assert max(excess) < 0.005, max(excess)
    # The impact dissipates: a fifth of the drop energy at least (measured 0.43-0.50); an elastic
    # bounce would keep it all.
    assert excess[-1] < -0.2, excess[-1]


def _still_tank(end_time, *overrides):
    sim = Simulation(scene("still_tank", f"run.end_time={end_time}", "run.frames=false", *overrides))
    return sim, sim.run()


def test_still_tank_hydrostatic_pressure_builds_at_rest():
    # The first 0.2 s: the pressure builds from zero to hydrostatic while the water stays at rest.
    sim, summary = _still_tank(0.2)
    last = sim.rows[-1]
    h = 0.2
    # Spurious speeds bounded by 5 % of the shallow-water wave speed sqrt(g h) = 1.4 m/s.
    assert max(r["max_speed"] for r in sim.rows) < 0.05 * math.sqrt(9.81 * h)
    # Layer-mean pressure follows rho g (h - y) within 5 % of rho g h (standard MPS pressure is noisy
    # particle by particle; a layer averages 40 particles), and its mean within 3 %.
    assert last["hydrostatic_error"] < 0.05
    assert abs(last["mean_pressure_ratio"] - 1.0) < 0.03
    assert summary["ppe"]["failures"] == 0 and summary["max_wall_penetrations"] == 0


_STILL_TANK_DEFECTS = {
    "min_pressure": (
        "known defect, measured: the min-pressure gradient makes the loaded square lattice shear at "
        "sqrt(0.88 g/d0) = 29 1/s (tests/test_stability.py), seeded from the free-surface corners at the side "
        "walls; max speed 0.27 m/s at 0.4 s and 0.35 m/s at 2 s (d0 = 0.01 m)"),
    "seed": "known defect, measured: the seed's (p_j - p_i) gradient grows at 65 1/s; the PPE diverges within 2 s",
    "cmps": (
        "known defect, measured: CMPS as published is the gradient of p - p_hat, which holds no hydrostatic "
        "field on the lattice; the step grows at 134 1/s (python -m mps stability, "
        "docs/notes/2026-12-23-stabilised-family-stability.md); max speed 0.49 m/s at 0.05 s (d0 = 0.01 m)"),
}


@pytest.mark.parametrize("gradient", _every_gradient(_STILL_TANK_DEFECTS, strict=True))
def test_still_tank_stays_at_rest_for_two_seconds(gradient):
    """Every registered gradient on the still tank for 2 s (strict xfails: the known defects fail
    loudly once fixed).  'corrected_shell' holds it: max 0.005 m/s at 2 s
    (docs/notes/2026-12-mps-numerics-measurements.md)."""
    bound = 0.05 * math.sqrt(9.81 * 0.2)  # 5 % of sqrt(g h), as the hydrostatic test
    sim = Simulation(scene("still_tank", "run.end_time=2.0", "run.frames=false", f"numerics.gradient={gradient!r}"))
    for t in sim.output_times()[1:]:
        sim.run(until=t)
        # Stop at the first output time past the bound: a defect's run would go on churning with
        # dt collapsing (the seed's gradient: 78 s of wall time to fail at 2 s instead of a few).
        assert sim.rows[-1]["max_speed"] < bound, (t, sim.rows[-1]["max_speed"])
    summary = sim.run()
    assert max(r["max_speed"] for r in sim.rows) < bound
    assert summary["ppe"]["failures"] == 0 and summary["max_wall_penetrations"] == 0


def test_still_tank_stays_at_rest_for_five_seconds_with_the_corrected_shell_gradient():
    """Until 2026-12-15 a strict xfail: with each particle's own pre-stress in the shell term the
    tank's waves were anti-damped (python -m mps stability: 1.84 1/s at 7.7 rad/s) and it churned
    from 2.5 s (0.09 m/s at 3 s, 0.33 m/s by 4.5 s).  With the pair pre-stress: max 0.008 m/s at
    5 s, 0.015 m/s at 12 s (docs/notes/2026-12-mps-numerics-measurements.md)."""
    sim, summary = _still_tank(5.0, 'numerics.gradient="corrected_shell"')
    # 5 % of sqrt(g h), as the two-second test.
    assert max(r["max_speed"] for r in sim.rows) < 0.05 * math.sqrt(9.81 * 0.2)
    # The surface row's weight is carried by the shell's pair repulsion, so the pressure under it
    # reads about rho g d0 low: rho g d0 / rho g h = 0.05 for the layers' error (measured 0.045)
    # and 2 d0 / h = 0.1 for the mean over the depth (measured 0.922).
    last = sim.rows[-1]
    assert last["hydrostatic_error"] < 0.06 and last["mean_pressure_ratio"] > 0.9
    assert summary["ppe"]["failures"] == 0 and summary["max_wall_penetrations"] == 0


def test_run_directory_outputs(tmp_path):
    s = scene("dam_break", "geometry.d0=0.0146", "run.end_time=0.05", "run.output_interval=0.01")
    sim = Simulation(s, out=tmp_path)
    sim.run()
    rows = list(csv.DictReader(open(tmp_path / "series.csv")))
    assert len(rows) == 6
    for col in ("t", "dt", "steps", "n_fluid", "max_speed", "kinetic_energy", "ppe_iterations", "front_x",
                "column_height"):
        assert col in rows[0]
    assert [float(r["t"]) for r in rows] == pytest.approx([0, 0.01, 0.02, 0.03, 0.04, 0.05])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] == sim.steps
    assert summary["particles"]["fluid"] == sim.n_fluid and summary["plan"]
    pvd = (tmp_path / "frames.pvd").read_text()
    assert pvd.count("<DataSet") == 6
    m = meshio.read(tmp_path / "frames" / "frame_00005.vtu")
    assert m.points.shape == (sim.n_total, 3)
    assert {"velocity", "pressure", "number_density", "kind", "free_surface"} <= set(m.point_data)
    assert (tmp_path / "scene.toml").exists() and (tmp_path / "checkpoint.npz").exists()
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries
    # The frames are one series pyvista (as ParaView) opens in one call, every output time in it.
    import pyvista

    reader = pyvista.get_reader(str(tmp_path / "frames.pvd"))
    assert reader.time_values == pytest.approx([0, 0.01, 0.02, 0.03, 0.04, 0.05])
    reader.set_active_time_value(0.05)
    last = reader.read()[0]
    assert last.n_points == sim.n_total and np.allclose(np.asarray(last.points)[:, :2], sim.pos, atol=1e-12)
    # provenance.json: the resolved scene, numba's threads, the session's times and state.
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["tool"] == "mps" and prov["status"] == "completed" and prov["t_end"] == pytest.approx(0.05)
    assert prov["threads"]["numba"] >= 1 and prov["scene"]["geometry"]["d0"] == 0.0146


def test_one_simulation_is_one_session_of_provenance_however_often_it_runs(tmp_path):
    """The sweeps advance a run in pieces (run(until=...)): one Simulation object is one session."""
    sim = Simulation(scene("dam_break", "geometry.d0=0.0146", "run.end_time=0.03", "run.frames=false"),
                     out=tmp_path)
    for until in (0.01, 0.02):
        sim.run(until=until)
    sim.run()
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert "earlier_sessions" not in prov and prov["t_start"] == 0.0 and prov["t_end"] == pytest.approx(0.03)


def test_resume_continues_bit_for_bit(tmp_path):
    over = ("geometry.d0=0.0146", "run.end_time=0.06", "run.output_interval=0.01", "run.frames=false")
    full = Simulation(scene("dam_break", *over))
    full.run()
    part = Simulation(scene("dam_break", *over, "run.checkpoint_wall_seconds=1e-9"), out=tmp_path)
    part.run(until=0.03)
    resumed = Simulation.resume(tmp_path)
    assert resumed.t == pytest.approx(0.03) and resumed.steps == part.steps
    resumed.run()
    assert resumed.steps == full.steps
    assert np.array_equal(resumed.pos, full.pos) and np.array_equal(resumed.vel, full.vel)
    rows = list(csv.DictReader(open(tmp_path / "series.csv")))
    assert len(rows) == 7
    # Each session of the run in provenance.json: the resumed one on top, the first kept.
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["t_start"] == pytest.approx(0.03) and prov["status"] == "completed"
    assert [e["t_end"] for e in prov["earlier_sessions"]] == pytest.approx([0.03])


def test_cli_run_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "mps", "run", str(SCENES / "dam_break.toml"), "--set", "geometry.d0=0.0146",
           "--set", "run.end_time=0.02", "--out", str(out)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "plan | predict: gravity" in r.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert again.returncode == 2 and "--resume" in again.stderr


def test_freed_memory_is_kept_for_the_next_step_on_glibc():
    """``keep_freed_memory`` (run by every Simulation) sets glibc's allocator once; elsewhere it
    reports False and changes nothing."""
    import platform

    from mps._memory import keep_freed_memory

    applied = keep_freed_memory()
    if platform.libc_ver()[0] == "glibc":
        assert applied is True
    else:
        assert applied is False
