"""The hard-case suite's fast versions (``make hard_cases`` runs the long ones): every case with the
default option and every option on the cheapest case, at the quick sizes (coarse, short), through
the suite's own runner and report; and the wall pressure sensor on water at rest."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from compare._hard_cases import CASES, OPTIONS, A, plan, write_report
from compare._sweep import execute
from fishway import best_release_shift, front_error, martin_moyce
from mps import Simulation

from .conftest import scene

NOISE_CEILING = 0.5
"""pressure_noise / (rho g H) of any sound run: standard MPS's pressure spikes are single particles of
order rho g H (../shared/notes/mps-method.md); an RMS of half of that would be a field of spikes.
Measured at these sizes: 0.02-0.2."""
IMPROVED_SOURCE_RATIO = 0.8
"""HS and ECS against the density source on the still tank: the improved sources bring the noise to a
few percent of rho g H (Khayyer & Gotoh 2009, 2011); measured here 0.44 of plain's, the scenes without DS (0.018 against
0.041), the still tank at rest being deterministic (no chaotic spread to allow for)."""


@pytest.fixture(scope="module")
def quick_suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("hard_cases")
    cheapest = "still_tank"
    cases = [c for c in plan(quick=True) if c.option == "default" or c.group == cheapest]
    results = execute(cases, out, workers=2, progress=False)
    an = write_report(results, out, {"machine": "test", "workers": 2, "quick": True})
    return out, an


def test_every_case_with_the_default_and_every_option_on_the_cheapest_case_is_sound(quick_suite):
    out, an = quick_suite
    rows = an["cases"]
    assert {r["case"] for r in rows} == {h.name for h in CASES}
    assert {r["option"] for r in rows if r["case"] == "still_tank"} == set(OPTIONS)
    for r in rows:
        where = f"{r['case']} d0 {r['d0']:.4g} {r['option']}: {r['error']}"
        assert r["status"] == "ok", where
        assert r["nan_steps"] == 0 and r["lost_particles"] == 0 and r["wall_penetrations"] == 0, where
        assert r["unconverged_solves"] == 0, where
        assert 0 < r["pressure_noise"] < NOISE_CEILING, where


def test_the_improved_sources_are_quieter_than_the_density_source_in_a_still_tank(quick_suite):
    _, an = quick_suite
    noise = {r["option"]: r["pressure_noise"] for r in an["cases"] if r["case"] == "still_tank"}
    for option in ("hs", "ecs"):
        assert noise[option] < IMPROVED_SOURCE_RATIO * noise["plain"], noise


def test_the_suite_writes_its_summary_report_and_the_sensor_files(quick_suite):
    out, an = quick_suite
    summary = json.loads((out / "summary.json").read_text())
    keys = {"case", "option", "wall_seconds", "particles", "nan_steps", "lost_particles", "wall_penetrations",
            "unconverged_solves", "pressure_noise", "status"}
    assert summary["cases"] and all(keys <= set(r) for r in summary["cases"])
    report = (out / "report.md").read_text()
    assert "Lobovsky" in report and "Martin & Moyce" in report
    with open(out / "lobovsky" / "default" / "pressure.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["t", "p1", "p2", "p3", "p4"]
    t = np.array([float(r["t"]) for r in rows])
    assert np.diff(t).max() <= 5e-4 * (1 + 1e-9)  # the "at least every 0.5 ms"


def test_a_wall_sensor_reads_a_hydrostatic_field_at_its_face_centre():
    """The sensor operator alone: with the particles' pressures set to rho g (h - y) (fluid and wall
    alike), a sensor on the side wall and one on the floor read the field at their centres.  Shepard
    interpolation is exact for a linear field on a support symmetric about the point (the wall's
    particles mirror the fluid's across the face), and a linear field's mean over a face is its centre
    value: 0.5 % covers the last lattice row's asymmetry at the top.  (The run's own pressure beside a
    wall is 10 % above hydrostatic in the still tank at d0 = 0.01 m, 1 s: that is MPS's, not the sensor's.)"""
    sensors = ("pressure_sensors=[{name='side', position=[0.0, 0.05], normal=[1.0, 0.0], diameter=0.006}, "
               "{name='floor', position=[0.2, 0.0], normal=[0.0, 1.0], diameter=0.006}]")
    sim = Simulation(scene("still_tank", "run.frames=false", sensors))
    rho_g, h = 1000.0 * 9.81, 0.2
    sim.p[:] = rho_g * (h - sim.pos[:, 1])
    reading = sim.sensors.read(sim)
    assert reading["side"] == pytest.approx(rho_g * (h - 0.05), rel=0.005)
    assert reading["floor"] == pytest.approx(rho_g * h, rel=0.005)


def test_the_best_release_shift_finds_the_lead_of_a_front_that_starts_early():
    """A front that is Martin & Moyce's own, started 0.3 in T early, is brought back by a shift of 0.3
    with nothing left (the interpolation then lands on the measured points; tolerance: round-off and
    half the 0.005 grid step)."""
    mm = martin_moyce()
    g = 9.81
    t = (mm[:, 0] - 0.3) / np.sqrt(2 * g / A)
    keep = t >= 0
    best = best_release_shift(t[keep], mm[keep, 1] * A, A, g)
    assert best["shift"] == pytest.approx(0.3, abs=0.0026) and best["rms"] < 1e-9, best
    assert front_error(t[keep], mm[keep, 1] * A, A, g)["rms"] > 0.2  # the raw comparison sees the lead
