"""The linear stability probe (mps._stability) and what it measures about the gradient forms."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import pytest

from mps import Simulation
from mps._stability import energy_budget, lattice_shear_growth_rate, probe, projection_spectrum
from mps.kernels import lattice_constants

from .conftest import ROOT, SCENES, scene

# The still layer cut to 0.1 m (10 x 20 particles): the shortest periodic span that holds the
# Laplacian's radius twice (2 x 4.1 d0), so the Jacobian is 800 x 800 and the probe takes seconds.
SHORT = ("geometry.tank.length=0.1", "geometry.fluid=[{x=[0.0,0.1],y=[0.0,0.2]}]", "effects.periodic.length=0.1")
G, D0 = 9.81, 0.01


def _layer(*overrides: str):
    # Without the scene's DS: its threshold (pairs pushed to exactly 0.8 d0) has no derivative where it
    # leaves them, so a finite-difference Jacobian of a settled layer with it measures that kink.
    return scene("still_layer", *SHORT, "numerics.regularisation=[]", *overrides)


def test_probe_is_neutral_without_gravity():
    """Water without gravity has no pressure to speak of: the step is r += dt u, every eigenvalue
    is 1 and nothing may grow.  This checks the probe itself (its differences and its restore)."""
    s = _layer()
    s = replace(s, effects=replace(s.effects, gravity=None))
    report = probe(s, settle_steps=5)
    # Jordan blocks of eigenvalue 1 split by sqrt(difference error x dt) ~ 1e-6: growth ~ 1e-3 1/s.
    assert abs(report.growth_rate) < 0.05, report.lines()


@pytest.mark.parametrize("re_nd", [2.1, 3.1])
def test_min_pressure_gradient_shears_the_loaded_lattice_at_the_predicted_rate(re_nd):
    """Koshizuka's min-pressure gradient makes a hydrostatically loaded square lattice unstable to
    alternate rows sliding past each other, at sigma = sqrt(2 d k g S / (n0 d0))
    (``lattice_shear_growth_rate``): 29.3 1/s at re = 2.1 d0, 24.2 at 3.1 d0 (d0 = 0.01 m)."""
    report = probe(_layer("numerics.gradient='min_pressure'", f"numerics.re_number_density={re_nd}"))
    top = report.modes[0]
    predicted = lattice_shear_growth_rate(re_nd, G, D0)
    # The theory takes the pressure step to the lowest neighbour as exactly k rho g d0 and ignores the
    # free-surface rows; the probe measured 28.7 and 23.9 (2 % and 1 % below): 5 % allowed.
    assert top.growth_rate == pytest.approx(predicted, rel=0.05), report.lines()
    # The mode grows without turning and moves particles sideways (rows sliding), as derived.
    assert top.frequency < 0.1 and top.horizontal_share > 0.95


def test_growth_rate_scales_as_one_over_root_d0():
    """sigma^2 ~ g / d0: doubling d0 must slow the shear instability by sqrt(2)."""
    coarse = scene("still_layer", "geometry.d0=0.02", "geometry.tank.length=0.2",
                   "geometry.fluid=[{x=[0.0,0.2],y=[0.0,0.2]}]", "effects.periodic.length=0.2",
                   "numerics.gradient='min_pressure'")
    sigma = probe(coarse).growth_rate
    # Measured 19.9 against 29.3 / sqrt(2) = 20.7; the 5 % of the test above.
    assert sigma == pytest.approx(lattice_shear_growth_rate(2.1, G, 0.02), rel=0.05)


def test_corrected_shell_gradient_holds_the_lattice():
    """The 'corrected_shell' gradient confines the repulsion to the first shell (S < 0 there): no
    mode grows without turning (measured 0.24 1/s, against 29 for the standard gradient).

    What else the probe reports for this gradient is not asserted: its step is not differentiable
    at the settled lattice (the pre-stress takes a minimum over neighbours whose pressures are
    equal row by row), and its central differences average the two one-sided derivatives, which
    disagree (2026-12-15: with the particle's own pre-stress, central 1.79 1/s at 28 rad/s,
    forward 9.3, backward 18.4; with the pair pre-stress central 6.45 at 78 rad/s, forward 60,
    backward 33).  The time runs decide (``test_short_still_layer_stays_at_rest_for_eight_seconds``:
    the pair pre-stress's 6.45 1/s would take round-off to metres per second by 6 s)."""
    report = probe(_layer())
    # The lattice shear modes (turning slower than 1 rad/s) grow below 1 1/s (measured 0.24) against
    # 29 with the standard gradient.
    assert all(m.growth_rate < 1.0 for m in report.modes if m.frequency < 1.0), report.lines()


def test_short_still_layer_stays_at_rest_for_eight_seconds():
    """The probe's 0.1 m layer in time, 8 s: with the shell's pair pre-stress it stays at rest
    (measured max 0.0005 m/s), where the particle's own pre-stress let its 0.1 m wave grow at about
    1.8 1/s (docs/notes/2026-12-mps-numerics-measurements.md)."""
    sim = Simulation(_layer("run.end_time=8.0", "run.output_interval=0.5", "run.frames=false"))
    summary = sim.run()
    # 5 % of sqrt(g h), the still tank's bound.
    assert max(r["max_speed"] for r in sim.rows) < 0.05 * math.sqrt(G * 0.2)
    assert summary["ppe"]["failures"] == 0


def test_still_layer_stays_at_rest_with_the_corrected_shell_gradient():
    """The periodic still layer (no corners) keeps still for 2 s: the circulation of the still tank
    is not in its interior or its free surface once the lattice instability is gone."""
    sim = Simulation(scene("still_layer", "run.frames=false"))
    summary = sim.run()
    h = 0.2
    # Within 5 % of sqrt(g h), the still tank's bound (measured 0.001 m/s; the standard gradient
    # reaches 0.38 m/s on this layer by 2 s).
    assert max(r["max_speed"] for r in sim.rows) < 0.05 * math.sqrt(G * h)
    # Layer-mean pressure within 5 % of rho g h of rho g (h - y) (measured 2.6 %; as the still tank).
    assert sim.rows[-1]["hydrostatic_error"] < 0.05
    assert summary["ppe"]["failures"] == 0


def test_energy_budget_explains_the_growth_of_a_turning_mode():
    """The budget's circulatory and damping parts, summed over the terms, give the fastest mode's
    growth (measured 6.27 against 6.45 1/s for the still layer's 78 rad/s mode: what the probe's
    central differences give, the limits of test_corrected_shell_gradient_holds_the_lattice aside).
    10 %: the rest is the time step's own share, which the split of the continuous-time
    accelerations leaves out (3 % here)."""
    b = energy_budget(_layer())
    assert b["frequency"] > 1.0 and b["growth_rate"] > 0
    assert set(b["terms"]) == {"predict", "pressure GC", "pressure shell"}
    assert b["explained_growth_rate"] == pytest.approx(b["growth_rate"], rel=0.1), b
    # Gravity and the molecular viscosity store nothing and feed nothing (a constant force).
    assert abs(b["terms"]["predict"]["circulatory"]) < 1e-3 * abs(b["terms"]["pressure shell"]["circulatory"])


def test_cli_prints_and_writes_the_report(tmp_path):
    out = tmp_path / "stability.json"
    cmd = [sys.executable, "-m", "mps", "stability", str(SCENES / "still_layer.toml"), "--settle-steps", "50",
           "--modes", "2", "--out", str(out), "--set", "geometry.d0=0.02", "--set", "geometry.tank.length=0.2",
           "--set", "geometry.fluid=[{x=[0.0,0.2],y=[0.0,0.2]}]", "--set", "effects.periodic.length=0.2"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "growth (1/s)" in r.stdout
    data = json.loads(out.read_text())
    assert len(data["modes"]) == 2 and data["gradient"] == "corrected_shell" and data["n_fluid"] == 100


def test_cli_refuses_a_scene_too_large_for_the_probe():
    r = subprocess.run([sys.executable, "-m", "mps", "stability", str(SCENES / "dam_break.toml")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2 and "stability:" in r.stderr and "geometry.d0" in r.stderr
    assert "Traceback" not in r.stderr


def test_the_projection_removes_142_percent_of_a_long_wave_divergence_and_cmps_almost_none():
    """The Fourier symbols of one pressure step on the full lattice (``projection_spectrum``): the
    kernel's divergence, the gradient and the Laplacian give a long-wave gain a.G/L of
    (n0 + N)/(2 n0) = 1.417 at re = 2.1 d0 (HS's Dn/Dt is stiffer than n0 div u, docs/hard_cases.md),
    the same with HL (both Laplacians are scaled exactly); CMPS about a hydrostatic field is the
    gradient of p - p_hat, so its gain falls to O(k d0) and the step grows in most of the zone.
    Deterministic sums: the tolerances are the finite k (1e-3) and the k grid's spacing."""
    n0, _, count = lattice_constants(2.1)
    for lap in ("standard", "higher_order"):
        std = projection_spectrum("higher_order", lap, "standard")
        for g in std["gain_long_wave"]:
            assert g.real == pytest.approx((n0 + count) / (2 * n0), rel=1e-3) and abs(g.imag) < 1e-6
        # The overshoot stays below 2: HS with the standard gradient amplifies no mode by more than 1 %.
        assert std["gain_real_range"][1] < 1.5 and std["max_radius"] < 1.01, std
        cmps = projection_spectrum("density", lap, "cmps")
        assert max(abs(g) for g in cmps["gain_long_wave"]) < 0.01, cmps
        assert cmps["max_radius"] > 1.2 and cmps["unstable_share"] > 0.5, cmps
    with pytest.raises(ValueError, match="unknown option"):
        projection_spectrum("mixed", "standard", "standard")
