"""The regime map (issue 36): the interFoam level step, a branch's plan, the transition, band and
hysteresis arithmetic, and the map's report from synthetic branches."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from compare._regime_map import gather_map, hysteresis, level_fraction, map_picture, report_markdown, transition
from compare._regime_runs import Branch, level_name, run_branch, same_settings
from compare.regime_map import branches
from compare.status import _regime_map_figures, regime_map_rows
from fishway import REGIME_THRESHOLD, load_scene, read_csv_rows, read_json, write_json
from openfoam_cases import CaseError, have_openfoam, step_alpha

# make test sets FISHWAY_REQUIRE_OPENFOAM=1: there a missing interFoam fails instead of skipping.
needs_foam = pytest.mark.skipif(not have_openfoam() and os.environ.get("FISHWAY_REQUIRE_OPENFOAM") != "1",
                                reason="interFoam not installed (make test installs it)")


@pytest.fixture(scope="module")
def pool():
    return load_scene("scenes/plunging.toml").fishway


def _cells(pool, dx: float = 0.01, level: float = 0.155):
    """The periodic pool's cell centres (the weir's cells left out) and alpha of still water up to
    ``level`` (a half-full cell at the surface), moving at 0.2 m/s along x."""
    L, P, tw = pool.pool_length, pool.weir_height, pool.weir_thickness
    x, y = np.meshgrid(np.arange(0.5 * dx, L, dx), np.arange(0.5 * dx, 0.4, dx), indexing="ij")
    c = np.column_stack([x.ravel(), y.ravel()])
    c = c[~((c[:, 0] > L - tw) & (c[:, 1] < P))]
    alpha = np.clip((level - (c[:, 1] - 0.5 * dx)) / dx, 0.0, 1.0)
    vel = np.zeros((len(c), 3))
    vel[alpha > 0, 0] = 0.2
    return c, alpha, vel


def test_an_interfoam_level_step_adds_exactly_the_area_on_the_surface_of_the_stretch(pool):
    """Added water: its area exactly (to round-off), only in L/2 < x < L - t_w, only above the
    old surface, the lowest columns first (a flat surface rises evenly: 0.0081 m^2 over the 27
    columns of 1 cm is 3 cm), moving with the water beneath it."""
    dx = 0.01
    c, alpha, vel = _cells(pool, dx)
    new, u = step_alpha(alpha, vel, c, pool, dx, 0.0081)
    assert (new.sum() - alpha.sum()) * dx * dx == pytest.approx(0.0081, rel=1e-9)
    changed = np.abs(new - alpha) > 1e-12
    assert (c[changed, 0] > 0.5 * pool.pool_length).all()
    assert (c[changed, 0] < pool.pool_length - pool.weir_thickness).all()
    assert (c[changed, 1] > 0.15).all()  # above the old top wet cell's bottom: on the surface, not in the water
    stretch = (c[:, 0] > 0.3) & (c[:, 0] < 0.57)
    level = [(new[stretch & (np.abs(c[:, 0] - x) < 1e-9)]).sum() * dx for x in np.unique(c[stretch, 0])]
    assert np.allclose(level, 0.155 + 0.03, atol=1e-9)  # even: the lowest column first, a cell at a time
    assert np.allclose(u[changed & (alpha < 0.5), 0], 0.2)  # a filled air cell moves with the water beneath


def test_an_interfoam_level_step_removes_from_the_highest_columns(pool):
    dx = 0.01
    c, alpha, vel = _cells(pool, dx)
    alpha[(np.abs(c[:, 0] - 0.455) < 1e-9) & (np.abs(c[:, 1] - 0.165) < 1e-9)] = 1.0  # one column stands higher
    new, _ = step_alpha(alpha, vel, c, pool, dx, -0.0001)
    changed = np.flatnonzero(np.abs(new - alpha) > 1e-12)
    assert (alpha.sum() - new.sum()) * dx * dx == pytest.approx(0.0001, rel=1e-9)
    assert np.allclose(c[changed, 0], 0.455)  # the high column, from its top
    with pytest.raises(CaseError, match=r"area = -1 m\^2: more water than the stretch 0.3-0.57 m holds \(0.0"):
        step_alpha(alpha, vel, c, pool, dx, -1.0)


def test_a_branch_rises_then_falls_from_its_top():
    b = Branch("mps", 0.1, levels=3)
    assert b.plan() == [("rising", 0), ("rising", 1), ("rising", 2), ("rising", 3), ("falling", 2), ("falling", 1),
                        ("falling", 0)]
    assert "fishway.slope=0.1" in b.level_sets(True) and "run.end_time=18.0" in b.level_sets(True)
    assert "run.end_time=12.0" in b.level_sets(False)
    assert level_name(4, "falling", 2) == "04_falling_2" and level_name(4, "falling", 2, 1) == "04_falling_2_more1"
    ran = b.to_json()
    del ran["extensions"]  # a branch run before a setting was added: the same if the default holds
    assert same_settings(ran, b) and not same_settings({**ran, "area_step": 0.01}, b)
    got = branches(repeats=2)
    assert len(got) == 12 and len({g.id for g in got}) == 12
    assert [g.repeat for g in got[:6]] == [0] * 6  # every slope once before any repeat


def _level(side, k, qt, f, regime=None, nappe=None):
    """A measured level: plunging fraction ``f``; its nappe fraction ``nappe`` (default: ``f``, the
    surface agreeing with the floor flow)."""
    return {"branch": side, "level": k, "status": "completed", "Qt": qt, "plunging_fraction": f, "regime": regime,
            "nappe_fraction": f if nappe is None else nappe, "extension": 0, "windows": [], "disagreeing_windows": [],
            "steady_state": {"settled": True}}


def test_the_transition_is_where_the_plunging_fraction_crosses_a_half():
    levels = [_level("rising", k, q, f) for k, (q, f) in enumerate([(0.1, 1.0), (0.2, 1.0), (0.3, 0.5 + 0.25),
                                                                   (0.4, 0.25), (0.5, 0.0), (0.6, 0.0)])]
    t = transition(levels)
    assert t["Qt"] == pytest.approx(0.35) and t["bracket"] == [0.3, 0.4]  # halfway between 0.75 and 0.25
    assert t["band"] == [0.2, 0.5] and t["band_width"] == pytest.approx(0.3) and t["band_levels_between"] == 2
    assert t["crossings"] == 1 and t["direction"] == "plunging to streaming"
    assert transition(levels[:2])["why"] == "plunges at every level"
    switching = [_level("rising", k, q, f) for k, (q, f) in enumerate([(0.37, 0.0), (0.52, 0.0), (0.45, 1.0),
                                                                      (0.79, 0.0), (0.9, 0.0)])]
    t = transition(switching)  # streams, plunges at less discharge, streams again: no change of regime
    assert t["Qt"] is None and t["why"] == "streams at its first and last levels (2 crossings between)"
    t = transition(switching[2:] + [_level("rising", 5, 1.0, 0.0)])
    assert t["Qt"] == pytest.approx(0.62) and t["band"] == [0.45, 0.79]
    pair = [_level("rising", 3, 0.3, 1.0) | {"water_area": 0.110},
            _level("rising", 4, 0.5, 0.0) | {"water_area": 0.116}]
    assert transition(pair)["water"] == pytest.approx(0.113)  # the crossing in the water held, as in Qt
    falling = [_level("falling", k, q, f) for k, (q, f) in enumerate([(0.5, 0.0), (0.3, 1.0)])]
    assert transition(falling)["Qt"] == pytest.approx(0.4)
    assert transition(falling)["direction"] == "streaming to plunging"
    assert level_fraction({"plunging_fraction": None, "regime": "streaming"}) == 0.0


def test_hysteresis_needs_a_gap_beyond_the_scatter():
    assert hysteresis([0.40, 0.42], [0.30, 0.31])["verdict"] == "hysteresis"
    h = hysteresis([0.40, 0.30], [0.33, 0.36])
    assert h["verdict"] == "none beyond the scatter" and h["scatter"] == pytest.approx(0.10)
    assert hysteresis([0.4], [0.3])["verdict"] == "scatter not measured (one repeat)"
    assert hysteresis([None], [0.3])["verdict"] == "no transition on one branch"


def test_the_map_report_from_synthetic_branches(tmp_path):
    """Two repeats of one branch that plunges up to Qt 0.3 and streams from 0.4 on the way up,
    back to plunging only at 0.2 on the way down, while its surface is a nappe again at 0.3: the
    report names the transitions of both indicators, the hysteresis of the floor flow, the levels
    where the indicators disagree, and the map is drawn."""
    def branch(repeat, shift):
        up = [_level("rising", k, q + shift, f) for k, (q, f) in enumerate([(0.2, 1.0), (0.3, 1.0), (0.4, 0.0),
                                                                            (0.5, 0.0)])]
        down = [_level("falling", 2, 0.4 + shift, 0.0), _level("falling", 1, 0.3 + shift, 0.0, nappe=1.0),
                _level("falling", 0, 0.2 + shift, 1.0)]
        return {"status": "completed", "error": None, "id": f"mps_{repeat}",
                "branch": Branch("mps", 0.1, repeat=repeat).to_json(), "levels": up + down}

    g = gather_map([branch(0, 0.0), branch(1, 0.01)])
    (grp,) = g["groups"]
    assert grp["repeats"][0]["rising"]["transition"]["Qt"] == pytest.approx(0.35)
    assert grp["repeats"][0]["falling"]["transition"]["Qt"] == pytest.approx(0.25)
    assert grp["hysteresis"]["verdict"] == "hysteresis" and grp["hysteresis"]["gap"] == pytest.approx(0.1)
    assert grp["repeats"][0]["falling"]["surface_transition"]["Qt"] == pytest.approx(0.35)
    assert grp["surface_hysteresis"]["verdict"] == "none beyond the scatter"  # 0.355 both ways
    assert grp["disagreeing_levels"] == [(0, "falling", 1), (1, "falling", 1)]
    loop = grp["discharge_loop"]  # the synthetic levels hold no water: nothing to pair
    assert loop["levels"] == [] and loop["verdict"] is None
    settings = {"area_step": 0.0075, "base_fill": 0.15, "base_time": 18.0, "level_time": 12.0, "resolution": 0.01,
                "pool_length": 0.6, "weir_height": 0.12, "weir_thickness": 0.03}
    md = report_markdown(g, {}, settings)
    assert "| mps | 1/10 | floor flow | 0.355 | 0.255 | 0.100 | 0.010 | hysteresis |" in md  # means 0.01 apart
    assert "| mps | 1/10 | 0 | 0.350 (between 0.300 and 0.400) | 0.300-0.400 (width 0.100) | " in md
    assert "| 0.250 (between 0.200 and 0.300) | 0.200-0.300 (width 0.100) | 0.350 (between 0.300 and 0.400) |" in md
    assert "levels whose floor flow and surface disagree: repeat 0 falling 1, repeat 1 falling 1." in md
    map_picture(g, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 5000
    write_json(tmp_path / "regime_map.json", g)  # README's status row, from the recorded figures
    (row,) = regime_map_rows(_regime_map_figures(tmp_path / "regime_map.json"))
    assert row[0].startswith("regime map, slope 1/10")
    assert "MPS floor 0.35 / 0.26, surface 0.35 / 0.35" in row[1]  # 0.355 is 0.35499... in binary
    assert row[3] == "MPS: hysteresis (transition)"  # the synthetic levels hold no water: no discharge loop


def _area_at(level: dict, end: bool) -> float:
    """The water an MPS level's run held at its start (or ``end``), m^2: its series' first (last) row."""
    folder = Path(level["run"])
    rows = read_csv_rows(folder / "series.csv", "a level's series")
    return float(rows[-1 if end else 0]["water_area"])


@pytest.mark.parametrize("solver", ["mps", pytest.param("interFoam", marks=needs_foam)])
def test_a_coarse_pool_plunges_below_the_transition_and_streams_above_it(solver, tmp_path):
    """The fast regime map (issue 36): the plunging pool at 15 mm from 0.16 m of still water (12 s
    from rest), two rising steps of 0.0325 m^2 (to 0.27 m of still water's worth: past the
    transition, which the 10 mm pool crosses between 0.18 and 0.22 m) and two falling steps back
    (5 s each; one step of 0.065 m^2 would ask more water than the downstream half may hold).

    The steps run and move exactly the water asked at the level's start (MPS: whole particles,
    so to half a particle's area; interFoam: alpha, to 1e-6 of the area, MULES's bound on alpha).
    The two sides are classified differently by the floor flow: R above the regime threshold (0.02)
    below the transition, below it above.  Measured over three starts (repeats 0-2: perturbed by up
    to 1 mm/s): MPS R = 0.126 to 0.163 below, -0.230 to -0.242 above; interFoam 0.046 to 0.056 and
    -0.015 to -0.016, so its nearest bound is 0.026 off, 2.6 times its spread.  The surface above
    is a surface jet in both (trough 0.010-0.048 m deep, away from the upstream third).  The
    falling levels' regime is not asserted: back at the first level's water MPS streamed in one
    start of three (R = -0.057), which is what the map's hysteresis measures."""
    b = Branch(solver, 0.1, resolution=0.015, base_fill=0.16, area_step=0.0325, levels=2, base_time=12.0,
               base_developed=6.0, level_time=5.0, level_developed=2.0, extensions=0)
    r = run_branch(b, tmp_path)
    assert r["status"] == "completed", r["error"]
    low, middle, high, back, bottom = r["levels"]
    assert [(lv["branch"], lv["level"]) for lv in r["levels"]] == [("rising", 0), ("rising", 1), ("rising", 2),
                                                                   ("falling", 1), ("falling", 0)]
    cell = b.resolution**2
    for before, after, step in ((low, middle, b.area_step), (middle, high, b.area_step), (high, back, -b.area_step),
                                (back, bottom, -b.area_step)):
        if solver == "mps":
            moved = _area_at(after, end=False) - _area_at(before, end=True)
            assert abs(moved - step) <= 0.5 * cell + 1e-12  # whole particles of d0^2
        else:
            info = read_json(Path(after["run"]) / "case.json", "the level's case")
            moved = info["water_area_initial"] - info["started_from"]["water_area"]
            assert moved == pytest.approx(step, abs=1e-6 * info["water_area_initial"])
    assert low["R"] > REGIME_THRESHOLD and low["regime"] == "plunging"
    assert high["R"] < REGIME_THRESHOLD and high["regime"] == "streaming"
    assert high["surface_over_window"] == "surface_jet"
    # Back where it began: no water leaves the pool (measured: MPS none, interFoam 1e-6 of it); 1e-3 of
    # the water is 0.3 % of a step.
    assert bottom["water_area"] == pytest.approx(low["water_area"], rel=1e-3)
