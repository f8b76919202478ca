"""The regime map (issue 36): the interFoam level step, a branch's plan, the transition, band and
hysteresis arithmetic, and the map's report from synthetic branches."""

from __future__ import annotations

import numpy as np
import pytest

from compare._regime_map import gather_map, hysteresis, level_fraction, map_picture, report_markdown, transition
from compare._regime_runs import Branch, level_name, same_settings
from compare.regime_map import branches
from fishway import load_scene
from openfoam_cases import CaseError, step_alpha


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
    with pytest.raises(CaseError, match="more water than the stretch holds"):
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


def _level(side, k, qt, f, regime=None):
    return {"branch": side, "level": k, "status": "completed", "Qt": qt, "plunging_fraction": f, "regime": regime,
            "extension": 0, "windows": [], "disagreeing_windows": [], "steady_state": {"settled": True}}


def test_the_transition_is_where_the_plunging_fraction_crosses_a_half():
    levels = [_level("rising", k, q, f) for k, (q, f) in enumerate([(0.1, 1.0), (0.2, 1.0), (0.3, 0.5 + 0.25),
                                                                   (0.4, 0.25), (0.5, 0.0), (0.6, 0.0)])]
    t = transition(levels)
    assert t["Qt"] == pytest.approx(0.35) and t["bracket"] == [0.3, 0.4]  # halfway between 0.75 and 0.25
    assert t["band"] == [0.2, 0.5] and t["band_width"] == pytest.approx(0.3) and t["band_levels_between"] == 2
    assert t["crossings"] == 1 and t["direction"] == "plunging to streaming"
    assert transition(levels[:2])["why"] == "plunges at every level"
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
    back to plunging only at 0.2 on the way down: the report names the transitions and the
    hysteresis, and the map is drawn."""
    def branch(repeat, shift):
        up = [_level("rising", k, q + shift, f) for k, (q, f) in enumerate([(0.2, 1.0), (0.3, 1.0), (0.4, 0.0),
                                                                            (0.5, 0.0)])]
        down = [_level("falling", k, q + shift, f) for k, (q, f) in zip((2, 1, 0), [(0.4, 0.0), (0.3, 0.0),
                                                                                      (0.2, 1.0)], strict=True)]
        return {"status": "completed", "error": None, "id": f"mps_{repeat}",
                "branch": Branch("mps", 0.1, repeat=repeat).to_json(), "levels": up + down}

    g = gather_map([branch(0, 0.0), branch(1, 0.01)])
    (grp,) = g["groups"]
    assert grp["repeats"][0]["rising"]["transition"]["Qt"] == pytest.approx(0.35)
    assert grp["repeats"][0]["falling"]["transition"]["Qt"] == pytest.approx(0.25)
    assert grp["hysteresis"]["verdict"] == "hysteresis" and grp["hysteresis"]["gap"] == pytest.approx(0.1)
    settings = {"area_step": 0.0075, "base_fill": 0.15, "base_time": 18.0, "level_time": 12.0, "resolution": 0.01,
                "pool_length": 0.6, "weir_height": 0.12, "weir_thickness": 0.03}
    md = report_markdown(g, {}, settings)
    assert "| mps | 1/10 | 0.355 | 0.255 | 0.100 | 0.010 | hysteresis |" in md  # the repeats' means 0.01 apart
    assert ("| mps | 1/10 | 0 | 0.350 (between 0.300 and 0.400) | 0.300-0.400 (width 0.100) | 0.250 (between 0.200 "
            "and 0.300) |") in md
    map_picture(g, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 5000
