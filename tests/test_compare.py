"""compare/: metrics on synthetic inputs with known answers, and one short run of both solvers."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compare import (
    Grid,
    TimeMeanOnGrid,
    dips_then_peaks,
    interpolate,
    relative_difference,
    surface_difference,
    surface_peak,
    velocity_difference,
)
from fishway import Snapshot
from openfoam_cases import have_openfoam

from .test_openfoam_cases import needs_foam


def _field(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 2))


def test_identical_fields_give_zero_difference_and_full_correlation():
    u = _field()
    m = velocity_difference(u, u.copy(), u_ref=0.7)
    assert m["rms_difference"] == 0.0 and m["correlation"] == pytest.approx(1.0)
    assert m["nodes"] == len(u)


def test_velocity_difference_known_answers():
    u = _field()
    # A uniform offset du gives rms = |du| / u_ref exactly; a reversed field correlates at -1.
    du = np.array([0.3, -0.4])
    assert velocity_difference(u, u + du, u_ref=2.0)["rms_difference"] == pytest.approx(0.25)
    assert velocity_difference(u, -u, u_ref=1.0)["correlation"] == pytest.approx(-1.0)
    # Only nodes both call water count.
    v = u.copy()
    v[:50] = np.nan
    assert velocity_difference(u, v, 1.0)["nodes"] == len(u) - 50


def test_shifted_surface_gives_its_shift():
    x = np.linspace(0, 0.5, 26)
    eta = 0.2 + 0.02 * np.sin(8 * x)
    m = surface_difference(eta, eta + 0.015, mean_depth=0.2)
    assert m["rms_over_depth"] == pytest.approx(0.015 / 0.2)
    assert m["max_abs"] == pytest.approx(0.015)


def test_surface_dip_and_peak_before_the_weir():
    x = np.linspace(0.0, 0.56, 29)
    dip_peak = 0.6 - 0.05 * np.exp(-(((x - 0.35) / 0.05) ** 2)) + 0.04 * np.exp(-(((x - 0.5) / 0.03) ** 2))
    assert dips_then_peaks(x, dip_peak, 0.28, 0.56)
    assert surface_peak(x, dip_peak, 0.28, 0.56)["x"] == pytest.approx(0.5, abs=0.02)
    falling = 0.6 - 0.1 * x
    assert not dips_then_peaks(x, falling, 0.28, 0.56)


def test_relative_difference():
    assert relative_difference(0.9, 1.1) == pytest.approx(0.2)
    assert relative_difference(0.0, 0.0) == 0.0


@settings(max_examples=25, deadline=None)
@given(a=st.floats(-2, 2), b=st.floats(-3, 3), c=st.floats(-3, 3), seed=st.integers(0, 1000))
def test_interpolation_reproduces_a_linear_field(a, b, c, seed):
    # Scattered samples (particles) or a lattice (cells): the linear least-squares fit is exact.
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, 0.4, size=(600, 2))
    nodes = np.array([[0.1, 0.1], [0.2, 0.25], [0.3, 0.15]])
    f = a + b * pts[:, 0] + c * pts[:, 1]
    got = interpolate(pts, f, nodes, radius=0.05)
    assert np.allclose(got, a + b * nodes[:, 0] + c * nodes[:, 1], atol=1e-9)
    xs = np.arange(0.005, 0.4, 0.01)
    lattice = np.array(np.meshgrid(xs, xs, indexing="ij")).reshape(2, -1).T
    got = interpolate(lattice, a + b * lattice[:, 0] + c * lattice[:, 1], nodes, radius=0.03)
    assert np.allclose(got, a + b * nodes[:, 0] + c * nodes[:, 1], atol=1e-9)


def test_nodes_without_water_around_them_are_dry():
    pts = np.column_stack([np.linspace(0, 0.1, 50), np.zeros(50)])  # samples on a line only
    got = interpolate(pts, np.ones(50), np.array([[0.05, 0.0], [0.5, 0.5]]), radius=0.03)
    assert np.isnan(got).all()  # on the line a plane is not determined; far away there are no samples


def test_time_mean_and_fluctuation_on_the_grid():
    grid = Grid(0.0, 0.2, 0.0, 0.2, 0.04)
    xs = np.arange(0.005, 0.2, 0.01)
    pts = np.array(np.meshgrid(xs, xs, indexing="ij")).reshape(2, -1).T
    acc = TimeMeanOnGrid(grid, radius=0.03)
    for k in range(10):  # u alternates 1 +- 0.5, v = 0: mean (1, 0), RMS fluctuation 0.5
        u = np.column_stack([np.full(len(pts), 1.0 + (0.5 if k % 2 else -0.5)), np.zeros(len(pts))])
        acc.add(Snapshot(t=0.1 * k, pos=pts, vel=u, solver="test"))
    mean = acc.mean()
    assert np.allclose(mean[np.isfinite(mean[:, 0])], [1.0, 0.0])
    fl = acc.fluctuation()
    assert np.allclose(fl[np.isfinite(fl)], 0.5)
    assert acc.wet_fraction.max() == 1.0


def test_uniform_flux_gives_its_discharge(tmp_path):
    # The interFoam reader: a flux table of constant value Q (m^3/s) gives q = Q / dz over any window.
    from openfoam_cases._results import cumulative, read_dat

    d = tmp_path / "postProcessing" / "crest" / "0"
    d.mkdir(parents=True)
    t = np.cumsum(np.full(400, 0.0025))
    np.savetxt(d / "surfaceFieldValue.dat", np.column_stack([t, np.full_like(t, 2.5e-4)]), header="Time sum")
    tc, vc = cumulative(read_dat(tmp_path, "crest"), 1)
    q = (np.interp(0.9, tc, vc) - np.interp(0.3, tc, vc)) / 0.6 / 0.01
    assert q == pytest.approx(0.025, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# End to end: both solvers on the plunging scene for 1.5 s, then the report.


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    if not have_openfoam():
        pytest.skip("interFoam not installed")
    from compare import compare_runs
    from mps import Simulation, analyse_run
    from openfoam_cases import build_case
    from openfoam_cases._run import run_case

    from .conftest import SCENES, scene

    root = tmp_path_factory.mktemp("compare")
    sets = ["fishway.developed_from=1.0", "fishway.picture_times=[1.2, 1.5]"]
    s = scene("plunging", "geometry.d0=0.02", "run.end_time=1.5", *sets)
    Simulation(s, out=root / "mps", log=lambda m: None).run()
    analyse_run(root / "mps", log=lambda m: None)
    case = build_case(SCENES / "plunging.toml", 0.01, root / "vof", sets, end_time=1.5)
    run_case(case, progress=False, log=lambda *a: None)
    return root, compare_runs(root / "mps", case, root, log=lambda *a: None)


@needs_foam
def test_short_comparison_writes_the_report(compared):
    root, c = compared
    for f in ("report.md", "report.html", "comparison.json", "pictures/velocity_side_by_side.png",
              "pictures/mean_velocity.png", "pictures/surface.png", "pictures/discharge.png"):
        assert (root / f).exists(), f
    saved = json.loads((root / "comparison.json").read_text())
    for name, m in saved["metrics"].items():
        assert {"value", "tolerance", "pass"} <= set(m), name
    # Every judged metric is finite: both solvers had water on common nodes and a surface.
    for name in ("q_relative_difference", "surface_rms_over_mean_depth", "velocity_mean_correlation"):
        assert math.isfinite(saved["metrics"][name]["value"]), name
    assert saved["metrics"]["Qt_in_seed_regime_mps"]["seed_regime"] == "plunging"
    # The crest's rating of each solver, side by side (reported, not judged).
    rating = saved["metrics"]["weir_coefficient_relative_difference"]
    assert rating["pass"] is None and {"mps", "interFoam", "head_mps", "head_interFoam"} <= set(rating)
    assert "weir coefficient q / (sqrt(g) h^1.5)" in (root / "report.md").read_text()
    assert "<table>" in (root / "report.html").read_text()
    assert set(saved["wall_time"]) == {"mps_s", "interFoam_s", "comparison_s"}
    # The scene declares k-epsilon for the interFoam reference only; MPS runs as the seed's, without one.
    mps_closure = "none (the particle-scale dissipation, as the seed's MPS)"
    assert saved["turbulence_closure"] == {"mps": mps_closure, "interFoam": "k_epsilon"}
    assert f"Turbulence: MPS {mps_closure}, interFoam k_epsilon (different closures" in (root / "report.md").read_text()


@needs_foam
def test_the_report_shows_both_solvers_fields_rendered_with_pyvista(compared):
    """Issue 34: four field panels per solver at one time, on the same colour scales, and a GIF of
    each run's speed over its averaging window, embedded in the report."""
    from PIL import Image

    root, c = compared
    r = c["rendered"]
    for name in ("mps", "interFoam"):
        png = Image.open(root / "pictures" / r[f"fields_{name}"])
        assert png.size == (1100, 700)
        # Not a blank canvas: the panels hold many colours (a colour map over the water).
        assert len(png.convert("RGB").getcolors(maxcolors=1 << 20)) > 50
        gif = Image.open(root / "pictures" / r[f"animation_{name}"])
        assert gif.n_frames >= 2  # every output time of the averaging window (1-1.5 s here)
    html = (root / "report.html").read_text()
    for f in ("fields_mps.png", "fields_interFoam.png", "animation_mps.gif", "animation_interFoam.gif"):
        assert f'src="pictures/{f}"' in html


@needs_foam
def test_every_folder_of_the_comparison_records_its_provenance(compared):
    """Issue 34: provenance.json in the MPS run, the interFoam case and the comparison: the commit,
    versions, host, threads, the resolved scene, the command, start and end; the report's footer."""
    import fishway

    root, c = compared
    for folder, tool in ((root / "mps", "mps"), (root / "vof", "interFoam"), (root, "comparison")):
        p = json.loads((folder / "provenance.json").read_text())
        assert p["tool"] == tool and p["started"] <= p["ended"]
        assert p["packages"]["numpy"] == np.__version__ and p["python"].count(".") == 2
        assert p["host"]["cpu_count"] >= 1 and p["command"] and p["scene"]["scene"]["name"] == "plunging"
        assert set(p["source"]) == {"commit", "dirty", "changed_files"}
    assert json.loads((root / "mps" / "provenance.json").read_text())["threads"]["numba"] >= 1
    vof = json.loads((root / "vof" / "provenance.json").read_text())
    assert vof["openfoam"].startswith("v1912") and vof["status"] == "completed"
    md = (root / "report.md").read_text()
    assert "## Provenance" in md and md.count("started 2") == 3
    assert fishway.read_provenance(root / "mps")["scene"] == json.loads((root / "mps" / "provenance.json").read_text())[
        "scene"]


@needs_foam
def test_each_solvers_averaging_window_is_detected_and_reported(compared):
    root, c = compared
    for run in (root / "mps" / "fishway.json", root / "vof" / "summary.json"):
        w = json.loads(run.read_text())["steady_state"]
        # The run is 1.5 s from rest: the window starts at the scene's developed_from (1 s) or later.
        assert w["start_s"] >= w["earliest_s"] == 1.0 and "MSER-5" in w["method"]
        assert json.loads(run.read_text())["developed_period_s"][0] == pytest.approx(w["start_s"], abs=0.051)
    assert "| averaging window (s) |" in (root / "report.md").read_text()


@needs_foam
def test_both_solvers_series_follow_the_one_gauge_schema(compared):
    """Issue 34: the same series.csv columns in both solvers (fishway.SERIES_COLUMNS), with the same
    units and signs: measured here on the fixture's 1.5 s from rest of the same pool."""
    import fishway

    root, _ = compared
    series = {n: fishway.read_csv_rows(root / d / "series.csv", n) for n, d in (("mps", "mps"), ("vof", "vof"))}
    for name, rows in series.items():
        assert not fishway.missing_columns(rows[0]), (name, fishway.missing_columns(rows[0]))
        assert [r["t"] for r in rows] == pytest.approx([0.1 * k for k in range(16)], abs=1e-9)
        for c in fishway.SERIES_COLUMNS:
            if not c.name.startswith("level_"):  # a surface gauge may be dry (NaN, said so in docs/series.md)
                assert all(math.isfinite(r[c.name]) for r in rows), (name, c.name)
    m, v = series["mps"], series["vof"]
    # The same pool and fill: the water held agrees to the lattices' rounding of the weir (0.03 m
    # thick on the d0 = 0.02 m lattice: up to d0 P = 0.0024 m^2 of water, 2.3 %; measured 1.1 %)
    # and stays constant (a periodic span).
    assert m[0]["water_area"] == pytest.approx(v[0]["water_area"], rel=0.023)
    assert all(r["water_area"] == pytest.approx(m[0]["water_area"], rel=0.02) for r in m + v)
    # Downstream positive: the spilling water crosses the crest in +x in both; the energy grows from
    # rest in both and is of one size at 1.5 s (both are the same pool accelerating from rest: a
    # factor 2 apart at most; measured 0.67 MPS / interFoam at 1.5 s, 1.06 at 0.1 s).
    assert sum(r["q_crest"] for r in m[1:]) > 0 and sum(r["q_crest"] for r in v[1:]) > 0
    assert m[0]["kinetic_energy"] == v[0]["kinetic_energy"] == 0.0
    assert 0.5 < m[-1]["kinetic_energy"] / v[-1]["kinetic_energy"] < 2.0
    # The surface gauges: the still fill at t = 0, within a spacing of it 0.1 s later (measured
    # 0.176-0.181 m in both).
    for rows, h in ((m, 0.02), (v, 0.01)):
        assert rows[0]["level_mid_pool"] == pytest.approx(0.18, abs=1e-9)
        assert rows[1]["level_mid_pool"] == pytest.approx(0.18, abs=h)


@needs_foam
def test_comparison_refuses_runs_of_different_pools(compared, tmp_path):
    from compare import CompareError, compare_runs

    root, _ = compared
    other = tmp_path / "other"
    (other).mkdir()
    text = (root / "vof" / "scene.toml").read_text()
    other_text = re.sub(r"fill_depth = [0-9.eE+-]+", "fill_depth = 0.123", text)
    assert other_text != text  # the pools differ in their fill only
    (other / "scene.toml").write_text(other_text)
    with pytest.raises(CompareError, match="fishway.fill_depth"):
        compare_runs(root / "mps", other, tmp_path / "out", log=lambda *a: None)


def test_cross_section_profiles_known_offset():
    # Two fields on a grid differing by 0.1 m/s in u everywhere: every station's RMS is 0.1 / u_ref,
    # taken in the grid column nearest the station.
    from compare._metrics import cross_section_profiles

    grid = Grid(0.0, 0.4, 0.0, 0.2, 0.02)
    n = len(grid.nodes)
    ua = np.column_stack([grid.nodes[:, 1], np.zeros(n)])  # u = y: a shear profile
    ub = ua + np.array([0.1, 0.0])
    p = cross_section_profiles(grid, {"mps": ua, "interFoam": ub}, [0.104, 0.296], u_ref=0.5)
    assert list(p) == pytest.approx([0.11, 0.29])  # the nearest node columns
    for prof in p.values():
        assert prof["rms_over_u_ref"] == pytest.approx(0.2)
        assert prof["mps"] == pytest.approx(prof["y"])


@needs_foam
def test_scene_text_is_escaped_in_the_report_and_pictures(compared, tmp_path):
    """A scene name with HTML, Markdown and mathtext in it reaches the report as text: no tag, no
    emphasis, no link, and the pictures still render ('$' would start a formula)."""
    import shutil

    from compare import compare_runs

    root, _ = compared
    mps_dir = tmp_path / "mps"
    shutil.copytree(root / "mps", mps_dir)
    nasty = "<script>alert(1)</script> *x* [a](javascript:y) $\\\\frac{1}$ </title>"
    text = (mps_dir / "scene.toml").read_text()
    (mps_dir / "scene.toml").write_text(re.sub(r'name = "[^"]*"', f'name = "{nasty}"', text, count=1))
    c = compare_runs(mps_dir, root / "vof", tmp_path / "out", log=lambda *a: None)
    assert c["scene"].startswith("<script>")
    html = (tmp_path / "out" / "report.html").read_text()
    assert "<script" not in html and "<em>" not in html and "<a href" not in html
    assert html.count("</title>") == 1
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert (tmp_path / "out" / "pictures" / "surface.png").stat().st_size > 1000
