"""The fishway scenes: derived geometry, the shifted periodic lattice, discharge counting, analysis."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fishway import (
    REGIME_THRESHOLD,
    STILL_FRACTION,
    Snapshot,
    TimeMeanField,
    analyse,
    dump_toml,
    flow_measures,
    scene_file_tree,
    scene_from_tree,
    section_crossings,
    weir_coefficient,
)
from mps import SceneError, Simulation
from mps._geometry import DUMMY, FLUID, WALL

from .conftest import scene


@pytest.mark.parametrize("name", ["plunging", "streaming"])
def test_fishway_scene_derives_geometry_and_periodic_drop(name):
    s = scene(name)
    fw = s.fishway
    assert s.effects.periodic.length == fw.pool_length
    assert s.effects.periodic.drop == pytest.approx(fw.slope * fw.pool_length)
    assert not s.geometry.tank.side_walls
    (weir,) = s.geometry.solid
    assert weir.x == (fw.pool_length - fw.weir_thickness, fw.pool_length)
    # The run's scene.toml states only what the file said; loading it again gives the same scene.
    again = scene_from_tree(__import__("tomllib").loads(dump_toml(scene_file_tree(s))))
    assert again == s


def test_fishway_particle_counts_near_the_seed():
    # Seed: about 960 (plunging) and 3590 (streaming) particles.  The streaming reconstruction holds
    # the water volume within 5 % (the count is set by the fill, a whole number of lattice rows).
    # The plunging one holds 1044 (+9 %): its fill, 0.18 m, is the one at which both solvers plunge
    # on a pool whose lengths suit the d0 ladder (docs/notes/2026-12-scene-choices.md); 0.17 m would give 984 but
    # is no whole number of 7.5 or 6 mm.  So 10 % there, and the 9 % is written in the scene.
    assert Simulation(scene("plunging")).n_fluid == pytest.approx(960, rel=0.10)
    assert Simulation(scene("streaming")).n_fluid == pytest.approx(3590, rel=0.05)


@pytest.mark.parametrize(
    "override, key",
    [
        ("geometry.tank={length = 1.0, height = 1.0}", "geometry.tank"),
        ("effects.periodic={x0 = 0.0, length = 0.5}", "effects.periodic"),
        ("fishway.slope=0.093", "fishway.slope"),  # drop 0.0465 m is not a whole number of d0
        ("fishway.top=0.2", "fishway.top"),
        ("fishway.weir_thickness=0.3", "fishway.weir_thickness"),
        ("fishway.pool_length=-1", "fishway.pool_length"),
        ("fishway.crest=1", "fishway.crest"),
        ("fishway.head_section=[0.45, 0.40]", "fishway.head_section"),  # the wrong way round
        ("fishway.head_section=[0.40, 0.58]", "fishway.head_section"),  # over the weir (0.57-0.6 m)
        ("fishway.head_section=[0.40]", "fishway.head_section"),
    ],
)
def test_fishway_bad_input_names_the_key(override, key):
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        scene("plunging", override)


@pytest.mark.parametrize("name", ["plunging", "streaming"])
def test_shifted_periodic_lattice_gives_every_wall_particle_a_full_number_density(name):
    """The weir's images across the cut are raised by Delta; with the shift in the wall/dummy
    classification every wall particle (fluid side, weir faces, the downstream face down to the
    next pool's floor) sees a full lattice: n = n0 to round-off.  The pool is filled above the
    crest + Delta + re so that no wall particle borders open space at t = 0."""
    fw0 = scene(name).fishway
    sim = Simulation(scene(name, f"fishway.fill_depth={fw0.weir_height + fw0.drop + 0.03!r}"))
    c = sim.consts
    n_wall = sim.n[sim.n_fluid : sim.n_solve]
    assert n_wall.min() >= (1 - 1e-9) * c.n0_nd
    # The weir's downstream face (x = Lp) is walled from the next pool's floor (-Delta) to the crest.
    fw = sim.scene.fishway
    kind = sim.particles.kind
    face = (np.abs(sim.pos[:, 0] - (fw.pool_length - 0.5 * sim.d0)) < 1e-9) & (kind == WALL)
    ys = np.sort(sim.pos[face, 1])
    assert ys.min() < -fw.drop and ys.max() > fw.weir_height - sim.d0
    # No fluid inside the weir and no particle of any kind at the same place as another.
    assert not (kind == DUMMY).sum() == 0
    key = np.round(sim.pos / sim.d0 * 2).astype(int)
    assert len(np.unique(key, axis=0)) == len(key)
    assert (kind == FLUID).sum() == sim.n_fluid


def test_section_crossings_counts_net_passages():
    L = 1.0
    x = np.array([0.2, 0.7, 0.9])
    passes = np.array([0, 0, 0])
    c0 = section_crossings(x, passes, 0.5, L)
    # particle 0 moves past 0.5 (+1), particle 1 goes back upstream of it (-1), particle 2 wraps
    # across the cut to 0.1 (passes += 1) without reaching 0.5 again (0); then it does (+1).
    x2 = np.array([0.6, 0.4, 0.1])
    passes2 = np.array([0, 0, 1])
    assert section_crossings(x2, passes2, 0.5, L) - c0 == 0
    x3 = np.array([0.6, 0.4, 0.55])
    assert section_crossings(x3, passes2, 0.5, L) - c0 == 1
    # The crest section (the cut) counts the wraps alone.
    assert section_crossings(x2, passes2, L, L) - section_crossings(x, passes, L, L) == 1


def _uniform_snapshots(fw, d0, u_surface, u_floor, times):
    """Synthetic developed flow: a lattice of water below y = P + h with speed varying linearly
    from u_floor at the floor to u_surface at the top (no eddies)."""
    L, P = fw.pool_length, fw.weir_height
    xs = np.arange(0.5 * d0, L, d0)
    ys = np.arange(0.5 * d0, P + 0.05, d0)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    keep = ~((X > L - fw.weir_thickness) & (Y < P))
    pos = np.column_stack([X[keep], Y[keep]])
    u = u_floor + (u_surface - u_floor) * pos[:, 1] / (P + 0.05)
    vel = np.column_stack([u, np.zeros_like(u)])
    return [Snapshot(t, pos, vel, n=np.full(len(pos), 10.0)) for t in times]


@pytest.mark.parametrize(
    "u_surface, u_floor, regime",
    [
        (1.0, -0.3, "streaming"),  # a surface jet's eddy returns upstream along the floor
        (1.0, -0.9, "streaming"),  # fast, but upstream: still the return current of a surface-driven eddy
        (0.02, 0.0, "streaming"),  # a still lower pool (R ~ 0.002 < 0.02): the floor flow is not a dive
        (1.0, 0.3, "plunging"),    # the floor flow runs downstream, as after a diving jet
        (1.0, 0.9, "plunging"),
    ],
)
def test_regime_criterion_reads_the_velocity_field(u_surface, u_floor, regime):
    s = scene("plunging")
    fw, d0 = s.fishway, s.geometry.d0
    times = [18.0 + 0.1 * k for k in range(11)]
    snaps = _uniform_snapshots(fw, d0, u_surface, u_floor, times)
    rows = [{"t": t, "crest_crossings": 100 * k, "mid_crossings": 100 * k, "q_crest_velocity": 0.01,
             "u_crest": 1.0} for k, t in enumerate(times)]
    out = analyse(s, rows, snaps, n0=6.0)
    assert out["regime"] == regime
    assert (out["R"] > REGIME_THRESHOLD) == (regime == "plunging")
    # 100 particles of d0^2 every 0.1 s: q = 0.1 m^2/s exactly, on both sections.
    assert out["q_crest"] == pytest.approx(100 * d0 * d0 / 0.1)
    assert out["q_mid_pool"] == pytest.approx(out["q_crest"])
    g = 9.81
    assert out["Qt"] == pytest.approx(out["q_crest"] / (fw.slope * fw.pool_length**1.5 * math.sqrt(g)))


def test_weir_coefficient_reads_the_head_over_the_head_section():
    """A surface standing h = 0.0625 m over the 0.12 m crest in the head section (0.39-0.45 m, the
    default 0.65-0.75 Lp) and anything elsewhere: C = q / (sqrt(g) h^1.5) exactly, and Rehbock's
    (2/3) sqrt(2) (0.611 + 0.08 h / P) beside it; a dry head section or a head at or below the
    crest gives no coefficient rather than a NaN or a negative head's power."""
    fw = scene("plunging").fishway
    xb = np.arange(0.01, 0.6, 0.02)
    eta = np.where((xb > 0.39) & (xb < 0.45), 0.1825, 0.30)  # 0.30: the nappe's and the weir's rows
    r = weir_coefficient(0.032, fw, xb, eta, 9.81)
    assert r["head_section"] == pytest.approx([0.39, 0.45])
    assert r["head_over_crest"] == pytest.approx(0.0625, rel=1e-12)
    assert r["weir_coefficient"] == pytest.approx(0.032 / (math.sqrt(9.81) * 0.0625**1.5), rel=1e-12)
    assert r["weir_coefficient_rehbock"] == pytest.approx(2 / 3 * math.sqrt(2) * (0.611 + 0.08 * 0.0625 / 0.12))
    shifted = weir_coefficient(0.032, scene("plunging", "fishway.head_section=[0.2, 0.3]").fishway, xb, eta, 9.81)
    assert shifted["head_over_crest"] == pytest.approx(0.18)
    dry = weir_coefficient(0.032, fw, xb, np.where((xb > 0.39) & (xb < 0.45), np.nan, 0.2), 9.81)
    low = weir_coefficient(0.032, fw, xb, np.full_like(xb, 0.11), 9.81)
    assert dry["weir_coefficient"] is None and dry["head_over_crest"] is None
    assert low["weir_coefficient"] is None and low["head_over_crest"] == pytest.approx(-0.01)


def test_circulation_sign_of_a_solid_body_vortex():
    """Gamma = integral of omega dA: a counter-clockwise vortex (omega = 2 Omega > 0) over a box of
    area A gives 2 Omega A; clockwise gives the opposite sign."""
    s = scene("plunging")
    fw, d0 = s.fishway, s.geometry.d0
    L = fw.pool_length
    xs = np.arange(0.5 * d0, L, d0 / 2)
    ys = np.arange(0.5 * d0, 0.2, d0 / 2)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    for omega in (2.0, -2.0):
        f = TimeMeanField(fw, d0)
        c = np.array([0.25, 0.1])
        vel = omega * np.column_stack([-(pos[:, 1] - c[1]), pos[:, 0] - c[0]])
        f.add(Snapshot(0.0, pos, vel, n=np.ones(len(pos))))
        box = ((0.1, 0.4), (0.04, 0.16))
        gamma = f.circulation(*box)
        area = 0.3 * 0.12
        assert gamma == pytest.approx(2 * omega * area, rel=0.1)  # cell-centre box edges: +-1 cell


@pytest.mark.parametrize("stirred_from, expected", [(0.3, 0.3), (0.0, 0.0), (None, 0.54)],
                         ids=["still-below-0.3", "stirred-to-the-floor", "still-to-the-crest"])
def test_still_layer_top_of_a_layered_pool(stirred_from, expected):
    """A streaming pool whose water moves at the crest velocity above ``stirred_from`` and at 1 %
    of it below: the still layer's top is where the fast rows begin; a pool stirred to the floor
    gives 0, one still up to the crest gives P."""
    s = scene("streaming")
    fw, d0 = s.fishway, s.geometry.d0
    u_crest = 1.0
    xs = np.arange(0.5 * d0, fw.pool_length - fw.weir_thickness, d0)
    ys = np.arange(0.5 * d0, fw.weir_height, d0)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    fast = np.zeros(len(pos), bool) if stirred_from is None else pos[:, 1] >= stirred_from
    u = np.where(fast, u_crest, 0.01 * u_crest)
    f = TimeMeanField(fw, d0)
    f.add(Snapshot(0.0, pos, np.column_stack([u, np.zeros_like(u)]), n=np.ones(len(pos))))
    xb = np.array([0.1, 0.3])
    m = flow_measures(fw, f, u_crest, xb, np.full_like(xb, fw.weir_height))
    # Rows are 2 d0 tall and the layers' edge lies on a row edge, so the top is exact to round-off.
    assert m["still_layer_top"] == pytest.approx(expected, abs=1e-9)
    below = [v for y, v in m["speed_by_height"] if y < expected]
    assert all(v < STILL_FRACTION for v in below)


def _channel(drop: float, gravity_x: float, end_time: float):
    """A periodic channel without weirs: water 0.05 m deep over a floor 0.3 m long.  With a drop
    it is a staircase (the floor steps down by Delta at the cut); otherwise gravity is tilted."""
    return scene_from_tree({
        "scene": {"name": "channel"},
        "geometry": {"d0": 0.01, "tank": {"length": 0.3, "height": 0.3, "side_walls": False},
                     "fluid": [{"x": [0.0, 0.3], "y": [0.0, 0.05]}]},
        "effects": {"gravity": {"acceleration": [gravity_x, -9.81]},
                    "periodic": {"x0": 0.0, "length": 0.3, "drop": drop}},
        "numerics": {"source_relaxation": 0.2, "collision": {}},
        "run": {"end_time": end_time, "output_interval": 0.1, "frames": False},
    })


# Tilted gravity: the layer accelerates freely, ~1700 crossings in 1.2 s.  Staircase: each step
# dissipates, ~450 crossings in 1.5 s (measured); each case must reach two thirds of that.
@pytest.mark.parametrize("drop, gravity_x, end_time, at_least", [(0.0, 4.0, 1.2, 1000), (0.05, 0.0, 1.5, 300)],
                         ids=["tilted", "staircase"])
def test_thousands_of_crossings_conserve_particles(drop, gravity_x, end_time, at_least):
    """Count and mass are conserved across the cut: every particle stays in the span, none is lost
    or duplicated, none ends inside a wall, and the water is not compressed (interior number
    density stays at n0 within the 3 % that standard MPS carries)."""
    sim = Simulation(_channel(drop, gravity_x, end_time=end_time))
    n_before = sim.n_fluid
    summary = sim.run()
    assert summary["status"] == "completed" and summary["ppe"]["failures"] == 0
    crossings = int(np.abs(sim.passes).sum())
    assert crossings >= at_least
    x = sim.pos[: sim.n_fluid, 0]
    assert sim.n_fluid == n_before and ((x >= 0) & (x < 0.3)).all()
    assert summary["max_wall_penetrations"] == 0 and summary["diagnostics"]["nonfinite"] == 0
    inner = sim.status[: sim.n_fluid] == 0  # not free surface
    ratio = sim.n[: sim.n_fluid][inner].mean() / sim.consts.n0_nd
    assert abs(ratio - 1.0) < 0.03


def test_resume_across_periodic_crossings_is_bit_for_bit(tmp_path):
    """Wraps re-point the neighbour list's images instead of rebuilding it, so the list is part
    of the checkpoint: a run resumed between crossings must repeat the uninterrupted one exactly."""
    from dataclasses import replace

    s = _channel(0.0, 4.0, end_time=0.4)
    s = replace(s, run=replace(s.run, checkpoint_wall_seconds=1e-9))
    full = Simulation(s)
    full.run()
    part = Simulation(s, out=tmp_path)
    part.run(until=0.2)
    assert int(np.abs(part.passes).sum()) > 0 and part.neighbours.builds < part.steps
    resumed = Simulation.resume(tmp_path)
    resumed.run()
    assert int(np.abs(resumed.passes).sum()) > int(np.abs(part.passes).sum())  # crossings after the resume
    assert resumed.steps == full.steps
    assert np.array_equal(resumed.pos, full.pos) and np.array_equal(resumed.vel, full.vel)


@pytest.fixture(scope="module")
def still_pool():
    """The plunging pool filled to 0.10 m, below its crest (0.12 m), at d0 = 0.02 m for 1.5 s."""
    s = scene("plunging", "geometry.d0=0.02", "fishway.fill_depth=0.10", "run.end_time=1.5",
              "run.frames=false", "run.output_interval=0.05")
    sim = Simulation(s)
    sim.run()
    return sim


def test_still_pool_below_the_crest_never_reaches_it(still_pool):
    """With the periodic cut on, water below the crest never crosses it and every particle stays
    in the pool."""
    rows = still_pool.rows
    assert all(r["crest_crossings"] == 0 for r in rows)
    assert all(r["in_span"] == r["n_fluid"] == still_pool.n_fluid for r in rows)
    assert (still_pool.passes == 0).all()


@pytest.mark.xfail(strict=True, reason="known defect (README 'MPS numerics'): particle-scale velocity "
                   "noise at d0 = 0.02 m (five rows deep) reaches 0.13 m/s max within 1.5 s with the "
                   "shell's pair pre-stress (0.26 m/s with the own one); at d0 = 0.01 m 0.041 m/s at 3 s. "
                   "The number density's radius 3.1 d0 (a closed tank churns alike; 2.1 d0 for it and the "
                   "Laplacian holds both, max 0.046 m/s, and runs the flowing pool stably, but the plunging "
                   "pool then streams: q 0.054 m^2/s, R -0.26; README 'MPS numerics', 2026-12-18)")
def test_still_pool_stays_at_rest(still_pool):
    """The seed's still pool must stay still: spurious speeds within 5 % of sqrt(g h), the level
    at mid-pool within one lattice row."""
    speeds = [r["max_speed"] for r in still_pool.rows]
    assert max(speeds) < 0.05 * math.sqrt(9.81 * 0.10), speeds
    levels = [r["level_mid_pool"] for r in still_pool.rows]
    assert max(levels) - min(levels) <= 1.01 * still_pool.d0


def _still_pool_rms(*overrides) -> tuple[float, dict]:
    """RMS speed (m/s) after 1 s in the plunging pool filled below its crest at d0 = 0.01 m."""
    s = scene("plunging", "fishway.fill_depth=0.10", "run.end_time=1.0", "run.output_interval=0.5",
              "run.frames=false", *overrides)
    sim = Simulation(s)
    summary = sim.run()
    v = sim.vel[: sim.n_fluid]
    return float(np.sqrt((v * v).sum(axis=1).mean())), summary


def test_fishway_numerics_are_quieter_than_the_standard_set():
    """The fishway scenes' numerics (re 3.1 d0, mixed source with the divergence weighted 0.5) were
    chosen because the seed's standard set (re 2.1 / 4.1 d0, density source 0.2) makes a still pool
    churn; this keeps that claim measured.  Measured at 1 s: 0.035 m/s against 0.111 m/s
    before the scenes took GC; with it (2026-12-14) 0.025 against 0.067 m/s; with the plunging
    scene's corrected_shell gradient (2026-12-15) 0.027 against 0.095 m/s (the standard set keeps
    the min-pressure form; its constants with corrected_shell give 0.002 m/s at 1 s, 0.042 by 3 s);
    with the shell's pair pre-stress (2026-12-15, later) 0.015 against 0.095 m/s."""
    quiet, summary = _still_pool_rms()
    standard, _ = _still_pool_rms("numerics.re_number_density=2.1", "numerics.re_laplacian=4.1",
                                  'numerics.source="density"', "numerics.source_relaxation=0.2",
                                  'numerics.gradient="min_pressure"')
    assert summary["ppe"]["failures"] == 0 and summary["diagnostics"]["nonfinite"] == 0
    assert quiet < 0.6 * standard, (quiet, standard)
    assert quiet < 0.05  # 5 % of sqrt(g h) = 0.0495 m/s for h = 0.10 m, rounded up


def test_still_fishway_pool_stays_quiet_for_three_seconds():
    """The plunging scene's numerics hold a still pool for 3 s (d0 = 0.01 m): rms speed measured
    0.013 m/s with the shell's pair pre-stress, against 0.069-0.079 with the particle's own
    pre-stress and 0.048 with the min-pressure gradient (docs/notes/2026-12-mps-numerics-measurements.md).  The bound,
    0.025 m/s (half of 5 % of sqrt(g h) for h = 0.10 m), fails both of those."""
    rms, summary = _still_pool_rms("run.end_time=3.0")
    assert summary["ppe"]["failures"] == 0 and summary["diagnostics"]["nonfinite"] == 0
    assert rms < 0.025, rms


def test_divergence_weight_outside_its_range_names_the_key():
    """The full weight (1, the textbook mixed source) is allowed; outside (0, 1] is an error."""
    with pytest.raises(SceneError, match=r"numerics\.divergence_relaxation"):
        scene("plunging", "numerics.divergence_relaxation=1.5")


@pytest.fixture(scope="module")
def short_fishway_run(tmp_path_factory):
    """The plunging scene at d0 = 0.02 m (258 particles) for 2 s, frames written, then analysed
    the way `make plunging` does (the developed period moved to 1 s)."""
    from mps import analyse_run

    out = tmp_path_factory.mktemp("fishway") / "run"
    s = scene("plunging", "geometry.d0=0.02", "run.end_time=2.0", "fishway.developed_from=1.0",
              "fishway.picture_times=[1.5, 2.0]")
    sim = Simulation(s, out=out, log=lambda m: None)
    summary = sim.run()
    result = analyse_run(out, log=lambda m: None)
    return out, summary, result


def test_short_fishway_run_end_to_end(short_fishway_run):
    out, summary, result = short_fishway_run
    assert summary["status"] == "completed" and summary["ppe"]["failures"] == 0
    assert summary["max_wall_penetrations"] == 0
    for f in ("fishway.json", "series.csv", "summary.json", "frames.pvd", "pictures/velocity.png",
              "pictures/surface.png", "pictures/discharge.png", "pictures/mean_velocity.png"):
        assert (out / f).exists(), f
    assert result["regime"] in ("plunging", "streaming") and math.isfinite(result["Qt"])
    assert result["q_crest"] > 0  # water over the crest flows downstream
    for key in ("head_over_crest", "weir_coefficient", "weir_coefficient_rehbock"):
        assert key in result and key in json.loads((out / "fishway.json").read_text()), key
    # The two sections pass the same water up to what is stored between them, and every crossing is
    # counted: q_crest - q_mid = (N(tb) - N(ta)) d0^2 / (tb - ta) over the averaging window, N the
    # fluid particles in 0 <= x < x_mid read from the frames.  Exact to the particle (1e-9: float sums).
    import meshio

    d0, x_mid = 0.02, scene("plunging", "geometry.d0=0.02").fishway.mid_pool_x

    def between(t):
        m = meshio.read(out / "frames" / f"frame_{round(t / 0.1):05d}.vtu")
        x = m.points[m.point_data["kind"] == 0, 0]
        return int(((x >= 0.0) & (x < x_mid)).sum())

    ta, tb = result["developed_period_s"]
    assert ta >= 1.0 and tb == pytest.approx(2.0)  # from fishway.developed_from or the detected start on
    stored = (between(tb) - between(ta)) * d0**2 / (tb - ta)
    assert result["q_crest"] - result["q_mid_pool"] == pytest.approx(stored, abs=1e-9)


def test_cli_analyse_reports_a_missing_run_in_one_line(tmp_path):
    import subprocess
    import sys

    from .conftest import ROOT

    proc = subprocess.run([sys.executable, "-m", "mps", "analyse", str(tmp_path / "nothing")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "nothing" in proc.stderr and "Traceback" not in proc.stderr
