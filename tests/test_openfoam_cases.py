"""The interFoam reference: case generation from the scene, split gravity, short runs (np 1 and 2),
resume, the still pool, and the summary keys shared with MPS."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fishway import Rectangle
from fishway.closures import CLOSURES
from mps import Simulation
from openfoam_cases import CaseError, PoolMesh, build_case, have_openfoam, split_gravity
from openfoam_cases._build import load_fishway_scene, slope_forces
from openfoam_cases._cascade import OUTFALL, CascadeMesh, build_cascade_case, cascade_check
from openfoam_cases._mesh import initial_alpha
from openfoam_cases._tank import covered_fraction, first_crossing

from .conftest import ROOT, SCENES, scene

# make test installs OpenFOAM and sets FISHWAY_REQUIRE_OPENFOAM=1, so there a missing interFoam
# fails the suite instead of skipping it.
needs_foam = pytest.mark.skipif(
    not have_openfoam() and os.environ.get("FISHWAY_REQUIRE_OPENFOAM") != "1",
    reason="interFoam not installed (make test installs it)",
)


@pytest.mark.parametrize("name", ["plunging", "streaming"])
def test_mesh_blocks_follow_the_scene(name):
    fw = scene(name).fishway
    m = PoolMesh.of(fw, 0.01)
    assert m.separation == (fw.pool_length, pytest.approx(-fw.drop))
    # The atmosphere is the scene's top rounded up to whole bands of the drop above the crest.
    assert fw.top - 1e-9 <= m.top < fw.top + fw.drop
    assert (m.top - fw.weir_height) / fw.drop == pytest.approx(m.bands)
    d = m.block_mesh_dict()
    patches = dict(d["boundary"])
    # Both cyclic halves have the same number of block faces (blockMesh matches them one to one).
    assert len(patches["upstream"]["faces"]) == len(patches["downstream"]["faces"]) == m.bands - 1
    nx = round((fw.pool_length - fw.weir_thickness) / 0.01)
    nw = round(fw.weir_thickness / 0.01)
    assert m.n_cells == nx * round(m.top / 0.01) + nw * round((m.top - fw.drop - fw.weir_height) / 0.01)


@pytest.mark.parametrize(
    "sets, dx, key",
    [
        ((), 0.02, "fishway.pool_length"),        # 0.57 m of pool is not a multiple of 0.02 m
        ((), 0.019, "fishway.weir_thickness"),    # 0.57 m is 30 cells of 0.019 m, the 0.03 m weir is not
        (("geometry.d0=0.015", "fishway.slope=0.125"), 0.01, "fishway.slope"),  # drop 0.075 m
        ((), -0.01, "--dx"),
        ((), float("nan"), "--dx"),
    ],
)
def test_mesh_size_that_does_not_fit_names_the_key(sets, dx, key):
    with pytest.raises(CaseError, match=key.replace(".", r"\.").replace("-", r"\-")):
        PoolMesh.of(scene("plunging", *sets).fishway, dx)


def test_split_gravity_makes_p_rgh_periodic():
    fw = scene("plunging").fishway
    T = (fw.pool_length, -fw.drop)
    g_perp, g_par = split_gravity((0.0, -9.81), T)
    assert g_perp @ np.array(T) == pytest.approx(0.0, abs=1e-12)        # p_rgh = p - rho g_perp.x periodic
    assert g_perp + g_par == pytest.approx(np.array([0.0, -9.81]))     # nothing lost
    # g_par drives the flow down the slope: |g_par| = g sin(theta), tan(theta) = S.
    theta = math.atan(fw.slope)
    assert np.linalg.norm(g_par) == pytest.approx(9.81 * math.sin(theta))
    assert g_par[0] > 0 > g_par[1]


def test_initial_fill_holds_the_mps_water_area():
    # Cells cut by the level get their fraction, so the area equals the MPS fluid area exactly.
    dx = 0.01
    yc = np.arange(0.005, 0.3, dx)
    centres = np.column_stack([np.zeros_like(yc), yc])
    for fill in (0.2, 0.205, 0.1234):
        assert initial_alpha(centres, fill, dx).sum() * dx == pytest.approx(fill, rel=1e-12)


def test_tank_cell_size_that_does_not_fit_names_the_key(tmp_path):
    # The dam-break tank is 0.584 m x 0.73 m: 0.01 m divides neither.
    with pytest.raises(CaseError, match=r"geometry\.tank\.length"):
        build_case(SCENES / "dam_break.toml", 0.01, tmp_path / "c")
    assert not (tmp_path / "c").exists()


@settings(max_examples=50, deadline=None)
@given(st.floats(0.0, 0.28), st.floats(0.01, 0.3), st.floats(0.0, 0.3), st.floats(0.01, 0.4))
def test_tank_fill_covers_the_scene_water_exactly(x0, w, y0, h):
    # Any rectangle inside the 0.584 m x 0.73 m tank, cut anywhere by the cells: its area exactly.
    dx = 0.0146
    xc, yc = np.arange(dx / 2, 0.584, dx), np.arange(dx / 2, 0.73, dx)
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    centres = np.column_stack([X.ravel(), Y.ravel()])
    r = Rectangle(x=(x0, x0 + w), y=(y0, y0 + h))
    alpha = covered_fraction(centres, dx, [r])
    assert alpha.min() >= 0.0 and alpha.max() <= 1.0
    assert alpha.sum() * dx * dx == pytest.approx(w * h, rel=1e-9)


def test_first_crossing_is_linear_between_centres():
    s = np.array([0.5, 1.5, 2.5, 3.5])
    assert first_crossing(s, np.array([1.0, 1.0, 0.0, 0.0]), 0.0) == pytest.approx(2.0)  # a full edge
    assert first_crossing(s, np.array([1.0, 0.75, 0.25, 0.0]), 0.0) == pytest.approx(2.0)
    assert first_crossing(s, np.array([0.2, 1.0, 1.0, 1.0]), 0.0) == 0.0    # dry at the wall
    assert first_crossing(s, np.ones(4), 0.0) == pytest.approx(4.0)          # wet to the far end


@needs_foam
def test_dam_break_tank_case_runs_and_measures_the_front(tmp_path):
    # a/10 (40 x 80 cells in the 4a x 8a tank) for 0.1 s: the front starts at a exactly, advances,
    # and no water is lost.
    c = build_case(SCENES / "dam_break.toml", 0.0146, tmp_path / "tank", end_time=0.1)
    info = json.loads((c / "case.json").read_text())
    assert info["kind"] == "tank" and info["cells"] == 40 * 80
    assert info["water_area_initial"] == pytest.approx(0.146 * 0.292, rel=1e-12)
    r = subprocess.run([sys.executable, "-m", "openfoam_cases", "run", str(c), "--no-progress"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((c / "summary.json").read_text())
    assert s["column_width"] == pytest.approx(0.146)
    assert abs(s["water_area_change"]) < 1e-4  # MULES keeps alpha bounded and conservative: round-off level
    rows = list(csv.DictReader(open(c / "series.csv")))
    front = [float(x["front_x"]) for x in rows]
    height = [float(x["column_height"]) for x in rows]
    assert front[0] == pytest.approx(0.146) and front[-1] > 0.2          # Z(T = 1.16) ~ 1.5 measured
    assert height[0] == pytest.approx(0.292) and height[-1] < height[0]
    assert math.isfinite(s["front_error_rms_a"]) and s["front_error_points"] >= 2
    # The water's kinetic energy (J/m), as MPS's series gives it: 0 at rest, then growing as t^2 (a
    # start at constant acceleration gives KE(0.02) / KE(0.01) = 4; measured 3.93 in both solvers, the
    # collapse's acceleration easing), and at 0.1 s within 15 % of MPS's at the same spacing (measured
    # interFoam 12.83, MPS 11.97 J/m, 7 % apart; MPS at a/20 12.05: not MPS's resolution).
    energy = {round(float(x["t"]), 6): float(x["kinetic_energy"]) for x in rows}
    assert energy[0.0] == 0.0 and 3.5 < energy[0.02] / energy[0.01] < 4.5
    sim = Simulation(scene("dam_break", "geometry.d0=0.0146", "run.frames=false", "run.end_time=0.1"))
    sim.run()
    assert energy[0.1] == pytest.approx(sim.record()["kinetic_energy"], rel=0.15)


def test_cli_bad_dx_is_one_line_naming_the_key(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "openfoam_cases", "build", str(SCENES / "plunging.toml"), "--dx", "0.02",
         "--out", str(tmp_path / "c")],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "fishway.pool_length" in r.stderr
    assert not (tmp_path / "c").exists()


def _short_case(tmp_path, name, end=1.0, developed=0.5, *sets):
    return build_case(SCENES / "plunging.toml", 0.01, tmp_path / name,
                      [f"fishway.developed_from={developed}", *sets], end_time=end)


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    if not have_openfoam():
        pytest.skip("interFoam not installed")
    from openfoam_cases._run import run_case

    case = _short_case(tmp_path_factory.mktemp("vof"), "serial")
    return case, run_case(case, np=1, progress=False, log=lambda *a: None)


@needs_foam
def test_generated_case_runs_and_conserves_water(serial_run):
    case, s = serial_run
    assert "Mesh OK." in (case / "log.checkMesh").read_text()
    assert s["status"] == "completed" and s["t"] == pytest.approx(1.0)
    # MULES keeps the water volume to the solver tolerance; 1e-4 of the area leaves room for
    # spray through the open top (none is expected in 1 s).
    assert abs(s["water_area_change"]) < 1e-4
    assert s["max_abs_water_area_change"] < 1e-4
    # The water starts to flow over the crest (fill 4 cm above it) and both sections see it.
    assert s["q_crest"] > 0.005 and s["q_mid_pool"] > 0.005
    assert (case / "summary.json").exists() and (case / "series.csv").exists()
    for pic in ("velocity.png", "surface.png", "discharge.png", "mean_velocity.png"):
        assert (case / "pictures" / pic).stat().st_size > 1000


@needs_foam
def test_summary_has_the_mps_keys_for_what_both_measure(serial_run):
    _, s = serial_run
    shared = ["developed_period_s", "q_crest", "q_mid_pool", "q_spread_1s", "q_windows_1s", "u_crest", "Qt",
              "Qt_says", "regime", "R", "x_impact", "circulation_upstream", "circulation_main",
              "surface_x", "surface_mean", "surface_std", "wall_time_s", "steps"]
    missing = [k for k in shared if k not in s]
    assert not missing
    json.dumps(s)  # plain JSON types only


@needs_foam
def test_progress_is_one_bar_over_the_whole_run(tmp_path, capsys):
    """The run's two stages (to the developed period, then through it at the output interval) show
    one bar whose total is the end time, not a bar per stage ending at the stage's end."""
    import re

    from openfoam_cases._run import run_case

    run_case(_short_case(tmp_path, "bar", 0.4, 0.1), np=1, progress=True, log=lambda *a: None)
    shown = re.findall(r"t = ([0-9.]+)/([0-9.]+) s", capsys.readouterr().err)
    assert shown and {total for _, total in shown} == {"0.40"}
    assert shown[-1][0] == "0.40"


@needs_foam
def test_two_ranks_give_the_serial_result(serial_run, tmp_path):
    from openfoam_cases._run import run_case

    _, s1 = serial_run
    s2 = run_case(_short_case(tmp_path, "np2"), np=2, progress=False, log=lambda *a: None)
    assert s2["np"] == 2
    # Only the order of floating-point sums differs between 1 and 2 ranks (PCG to 1e-7): after 1 s
    # of developing flow the discharge agrees to 1 %.
    assert s2["q_crest"] == pytest.approx(s1["q_crest"], rel=0.01)
    assert s2["water_area_final"] == pytest.approx(s1["water_area_final"], rel=1e-5)


@needs_foam
def test_stopped_run_resumes_from_its_latest_time(serial_run, tmp_path, monkeypatch):
    from openfoam_cases import _run

    _, s1 = serial_run
    case = _short_case(tmp_path, "resumed")
    real = _run.stages
    monkeypatch.setattr(_run, "stages", lambda info: real(info)[:1])  # stop after the first stage
    with pytest.raises(_run.FoamError, match="before its end time"):
        _run.run_case(case, progress=False, log=lambda *a: None)
    assert _run.latest_time(case) == pytest.approx(0.5)
    monkeypatch.setattr(_run, "stages", real)
    s = _run.run_case(case, progress=False, log=lambda *a: None)
    # Binary fields restart exactly; the first resumed step recomputes dt from the saved Courant
    # number, so the discharge agrees closely, not bit for bit.
    assert s["q_crest"] == pytest.approx(s1["q_crest"], rel=0.01)
    assert s["wall_time_s"] > 0


def test_slope_forces_pull_the_water_and_leave_the_air(tmp_path):
    """rho g_w (rho-weighted) plus the per-volume -rho_a g_w: alpha rho_w g_par in any mixture of
    the template's fluids, the water's full weight along the slope and nothing on the air."""
    import shutil

    from openfoam_cases._case import TEMPLATE

    (tmp_path / "constant").mkdir()
    shutil.copy(TEMPLATE / "constant" / "transportProperties", tmp_path / "constant")
    g_par = np.array([0.97, -0.097])
    g_w, f_a = slope_forces(tmp_path, g_par)
    rho_w, rho_a = 1000.0, 1.0  # the template's water and air
    for alpha in (0.0, 0.3, 1.0):
        rho = alpha * rho_w + (1 - alpha) * rho_a
        assert np.allclose(rho * g_w + f_a, alpha * rho_w * g_par, rtol=1e-12, atol=1e-12)


@needs_foam
def test_still_pool_below_the_crest_stays_nearly_still(tmp_path):
    """Fill 4 cm below the crest: nothing may cross it, the water keeps its volume and stays nearly
    still.  With fixedFluxPressure walls split gravity left a spurious current of 0.034 m/s rms
    (0.09 m/s at most, a near-wall checkerboard at the upstream weir): that condition balances the
    wall flux with HbyA's wall value and never sees the rho g_par body force.  The walls are now
    fixedFluxExtrapolatedPressure: 0.003 m/s rms (0.008 max) at 2 s, 0.005 (0.017) at 5 s.
    The air stays still too: with rho g_par on it (before the airBalance source) it drifted
    down-slope at 0.89 m/s rms (1.15 max) by 1 s; held, 0.0007 rms (0.009 max)."""
    from foamlib import FoamFieldFile

    from openfoam_cases import run_case, water_snapshots

    case = _short_case(tmp_path, "still", 1.0, 0.5, "fishway.fill_depth=0.08")
    s = run_case(case, progress=False, log=lambda *a: None)
    assert abs(s["q_crest"]) < 1e-6     # m^2/s: no water over a crest 4 cm above the surface
    assert abs(s["water_area_change"]) < 1e-5
    *_, last = water_snapshots(case, 0.0)
    speed = np.hypot(*last.vel.T)
    # m/s: twice the level measured at 2-5 s; the fixedFluxPressure walls (0.034 / 0.09) fail both.
    assert np.sqrt((speed**2).mean()) < 0.01
    assert speed.max() < 0.04
    last = max((d for d in case.iterdir() if d.name.replace(".", "").isdigit()), key=lambda d: float(d.name))
    u = np.hypot(*np.asarray(FoamFieldFile(last / "U").internal_field)[:, :2].T)
    air = np.asarray(FoamFieldFile(last / "alpha.water").internal_field) < 0.01
    assert u[air].max() < 0.05  # m/s: 5x the measured 0.009; the drifting air (1.15) fails it


@needs_foam
def test_collapsing_time_step_is_reported_as_divergence(tmp_path, monkeypatch):
    # A diverging interFoam run shrinks dt without end instead of stopping; the runner kills it.
    # Here every step counts as collapsed, so the guard must fire within its first 5 steps.
    from openfoam_cases import _run

    case = _short_case(tmp_path, "diverge")
    monkeypatch.setattr(_run, "COLLAPSED_DT", 1.0)
    monkeypatch.setattr(_run, "COLLAPSED_STEPS", 5)
    with pytest.raises(_run.FoamError, match="diverged"):
        _run.run_case(case, progress=False, log=lambda *a: None)
    assert not (case / "summary.json").exists()


@needs_foam
def test_crashed_run_reports_the_log_tail(tmp_path):
    from openfoam_cases import FoamError
    from openfoam_cases._run import run_case

    case = _short_case(tmp_path, "crash")
    (case / "0" / "U").unlink()
    with pytest.raises(FoamError, match="interFoam failed") as e:
        run_case(case, progress=False, log=lambda *a: None)
    assert "log.interFoam" in str(e.value) and "U" in str(e.value)
    assert not (case / "summary.json").exists()


def test_smagorinsky_coefficient_matches_the_mps_effect():
    from fishway.closures.smagorinsky import CE, openfoam_ck

    # OpenFOAM's defaults Ck = 0.094, Ce = 1.048 are Cs = (Ck^1.5 / Ce^0.5)^0.5 = 0.1678.
    cs_default = (0.094**1.5 / CE**0.5) ** 0.5
    assert openfoam_ck(cs_default) == pytest.approx(0.094, rel=1e-12)  # float round-off only
    for cs in (0.1, 0.12, 0.2):
        ck = openfoam_ck(cs)
        assert ck**1.5 / CE**0.5 == pytest.approx(cs**2, rel=1e-12)


@needs_foam
def test_turbulence_is_modelled_only_when_the_scene_declares_it(tmp_path):
    from foamlib import FoamFile

    laminar = _short_case(tmp_path, "laminar", 1.0, 0.5, "effects.turbulence=false")
    assert FoamFile(laminar / "constant" / "turbulenceProperties")["simulationType"] == "laminar"
    assert not (laminar / "0" / "nut").exists()
    les = _short_case(tmp_path, "les", 1.0, 0.5, "effects.turbulence={smagorinsky=0.15, filter_width=3.1}")
    tp = FoamFile(les / "constant" / "turbulenceProperties")
    assert tp["simulationType"] == "LES" and tp["LES", "LESModel"] == "Smagorinsky"
    # The same physical filter width as MPS: 3.1 d0 with d0 = dx = 0.01 m.
    assert tp["LES", "cubeRootVolCoeffs", "deltaCoeff"] == pytest.approx(3.1)
    assert (les / "0" / "nut").exists()


@needs_foam
@pytest.mark.parametrize("model", sorted(CLOSURES))
def test_every_closure_is_written_as_its_module_says_and_runs(tmp_path, model):
    from foamlib import FoamFile

    from openfoam_cases._run import run_case

    told = CLOSURES[model].interfoam
    case = _short_case(tmp_path, "closure", 1.0, 0.5, f'effects.turbulence={{model="{model}"}}')
    tp = FoamFile(case / "constant" / "turbulenceProperties").as_dict()
    written = load_fishway_scene(case / "scene.toml")
    expected = told.properties(written.effects.turbulence, written.geometry.d0, 0.01)  # the case's dx
    assert {k: tp[k] for k in expected} == expected
    assert all((case / "0" / f).exists() for f in ("nut", *told.transported))
    schemes = FoamFile(case / "system" / "fvSchemes")
    assert all(("divSchemes", f"div(phi,{f})") in schemes for f in told.transported)
    s = run_case(case, progress=False, log=lambda *a: None)
    # 1 s from rest: water has begun to pass the crest (the full run: 0.010-0.015 m^2/s);
    # the water area is kept to the solver's tolerance (spray through the top is not expected yet).
    assert s["q_crest"] > 0.005 and abs(s["water_area_change"]) < 1e-4


def test_k_epsilon_has_the_same_seed_values_in_both_solvers():
    """interFoam's k and epsilon start from the values the MPS closure starts from."""
    from foamlib import FoamFieldFile

    from fishway.closures import k_epsilon
    from mps.closures import KEpsilon
    from openfoam_cases._build import CLOSURE_FIELDS

    k = FoamFieldFile(CLOSURE_FIELDS / "k_epsilon" / "0" / "k").internal_field
    eps = FoamFieldFile(CLOSURE_FIELDS / "k_epsilon" / "0" / "epsilon").internal_field
    assert float(k) == k_epsilon.K_INITIAL == KEpsilon.K_INITIAL
    assert float(eps) == k_epsilon.EPS_INITIAL == KEpsilon.EPS_INITIAL


def test_mps_refuses_a_closure_it_does_not_have():
    from mps import SceneError, Simulation

    with pytest.raises(SceneError, match="effects.turbulence.model"):
        Simulation(scene("plunging", 'effects.turbulence={model="k_omega_sst"}'))
    with pytest.raises(SceneError, match="effects.turbulence.model"):
        Simulation(scene("plunging", 'effects.turbulence={model="realizable_k_epsilon"}'))
    with pytest.raises(SceneError, match="effects.turbulence.model"):
        scene("plunging", 'effects.turbulence={model="spalart_allmaras"}')


# ---------------------------------------------------------------------------------------------
# The cascade cross-check (issue 4 item 6).


def test_cascade_mesh_is_the_pools_in_a_row():
    fw = scene("plunging").fishway
    dx, n = 0.01, 5
    m = CascadeMesh.of(fw, dx, n)
    L, t, P, D, top = fw.pool_length, fw.weir_thickness, fw.weir_height, fw.drop, m.top
    assert top == PoolMesh.of(fw, dx).top  # every pool has the periodic pool's air
    expected = sum(round((L - t) / dx) * round((top + i * D) / dx)            # water column of pool i
                   + round(t / dx) * round((top - P + i * D) / dx) for i in range(n))  # over its weir
    expected += round(OUTFALL / dx) * round((top + n * D) / dx)               # the outfall chamber
    assert m.n_cells == expected
    patches = dict(m.block_mesh_dict()["boundary"])
    # The inlet is a band of pool 0's upstream face over the crest of the pool before it (P + Delta):
    # two cells at least, the critical depth rounded up to whole cells.
    assert m.inlet_depth == pytest.approx(2 * dx)
    assert len(patches["inlet"]["faces"]) == 1
    assert min(abs(y - (P + D + m.inlet_depth)) for y in m.y_levels) < 1e-12  # m: a level, to rounding
    q = 0.03  # critical depth (q^2/g)^(1/3) = 0.045 m -> 5 cells
    assert CascadeMesh.of(fw, dx, n, q, 9.81).inlet_depth == pytest.approx(5 * dx)
    assert CascadeMesh.of(fw, dx, n, q, 9.81).n_cells == expected  # the band splits blocks, not cells


@pytest.mark.parametrize(("shift", "scatter", "agrees"), [(0.0, 0.0, True), (0.004, 0.0, True),
                                                        (0.006, 0.0, False), (0.006, 0.01, True)])
def test_cascade_check_judges_the_surface_against_scatter_or_half_a_cell(shift, scatter, agrees):
    # dx = 0.01 m: a steady pair (no scatter) agrees within half a cell (5 mm), a scattered one within
    # its scatter; the RMS difference of a uniformly shifted surface is the shift.
    fw = scene("plunging").fishway
    x = np.linspace(0.01, 0.49, 25)
    eta = 0.2 + 0.01 * np.sin(8 * x)
    periodic = {"surface_x": x.tolist(), "surface_mean": eta.tolist(), "surface_std": [0.0] * 25, "q_crest": 0.01}
    cascade = {"surface_x": x.tolist(), "surface_mean": (eta + shift).tolist(), "surface_std": [scatter] * 25,
               "dx": 0.01, "inflow_measured": 0.01, "q_crest_per_pool": [0.01] * 5, "middle_pool": 2}
    c = cascade_check(cascade, periodic, fw)
    assert c["surface_rms"] == pytest.approx(shift, abs=1e-12)
    assert c["agrees"] is agrees


@pytest.mark.parametrize("pools", [4, 0])
def test_cascade_refuses_too_few_pools(pools):
    with pytest.raises(CaseError, match="--cascade"):
        CascadeMesh.of(scene("plunging").fishway, 0.01, pools)


@needs_foam
def test_cascade_case_runs_and_reports_each_pool(tmp_path):
    # 0.3 s of the 5-pool cascade fed with a known inflow: the case runs, every crest has a flux
    # series and the summary measures the middle pool (the physics check is make-free: README).
    sc = load_fishway_scene(SCENES / "plunging.toml", ["fishway.developed_from=0.1"])
    # q = 0.0069 m^2/s: critical depth 0.017 m, so the old variable-height inlet had a part-wet top cell
    # and delivered 0.9955 of the rate over these 0.3 s (0.90 in the developed k-epsilon pool).
    q = 0.0069
    c = build_cascade_case(sc, 0.01, tmp_path / "cascade", 5, inflow=q, end_time=0.3)
    info = json.loads((c / "case.json").read_text())
    assert info["kind"] == "cascade" and info["cells"] == info["cells_expected"]
    r = subprocess.run([sys.executable, "-m", "openfoam_cases", "run", str(c), "--no-progress"],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((c / "summary.json").read_text())
    assert len(s["q_crest_per_pool"]) == 5 and all(math.isfinite(q) for q in s["q_crest_per_pool"])
    assert s["middle_pool"] == 2 and np.isfinite(s["surface_mean"]).sum() > 10
    # The inlet band delivers the rate asked: 1e-3 is round-off and the flux log's precision, far
    # below the 0.45 % the variable-height inlet lost here.
    assert s["inflow_measured"] == pytest.approx(q, rel=1e-3)
