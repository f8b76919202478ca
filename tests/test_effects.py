"""Only the effects a scene declares are built and called."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mps import EFFECTS, Simulation
from mps import _kernels as K
from mps._scene import Effects

from .conftest import scene


def test_scene_without_viscosity_makes_no_viscosity_call(monkeypatch, small_dam_break):
    s = small_dam_break
    s = dataclasses.replace(s, effects=Effects(gravity=s.effects.gravity))  # gravity alone

    def forbidden(*args):
        raise AssertionError("viscous_acceleration called for a scene without viscosity")

    monkeypatch.setattr(K, "viscous_acceleration", forbidden)
    sim = Simulation(s)
    assert all(e.name != "viscosity" for e in sim.effects)
    assert not any("viscosity" in line for line in sim.plan())
    for _ in range(5):
        sim.step(sim.nominal_dt())
    assert "effect.viscosity" not in sim.timers
    assert sim.timers["effect.gravity"][1] == 5


def test_declared_viscosity_is_called(small_dam_break):
    sim = Simulation(small_dam_break)
    for _ in range(3):
        sim.step(sim.nominal_dt())
    assert sim.timers["effect.viscosity"][1] == 3
    assert any("viscosity" in line for line in sim.plan())


def test_no_effects_no_motion():
    s = scene("still_tank", "geometry.d0=0.02", "run.frames=false")
    s = dataclasses.replace(s, effects=Effects())
    sim = Simulation(s)
    p0 = sim.pos.copy()
    for _ in range(5):
        sim.step(sim.nominal_dt())
    assert sim.effects == [] and np.array_equal(sim.pos, p0)
    assert not any(k.startswith("effect.") for k in sim.timers)


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_every_registered_effect_describes_itself(name):
    s = scene("still_tank", "geometry.d0=0.02", "geometry.tank.side_walls=false",
              "effects.periodic={x0=0.0,length=0.4,drop=0.0}", "effects.turbulence={}")
    sim = Simulation(s)
    eff = [e for e in sim.effects if e.name == name]
    assert eff and eff[0].describe()


def test_eddy_viscosity_of_a_simple_shear():
    """u = (gamma y, 0): |S| = gamma, so nu_t = (Cs d0)^2 gamma on fully surrounded particles
    (the MPS gradient is exact for linear fields on a full lattice, to its lattice factor)."""
    s = scene("still_tank", "geometry.d0=0.01", "run.frames=false", "effects.turbulence={smagorinsky = 0.2}")
    sim = Simulation(s)
    gamma = 3.0
    sim.vel[: sim.n_fluid, 0] = gamma * sim.pos[: sim.n_fluid, 1]
    sim.vel[sim.n_fluid:] = 0.0
    eff = next(e for e in sim.effects if e.name == "turbulence")
    acc = np.zeros((sim.n_fluid, 2))
    eff.accelerate(sim, acc)
    x, y = sim.pos[: sim.n_fluid].T
    inner = (x > 0.06) & (x < 0.34) & (y > 0.06) & (y < 0.14)
    # The lattice gradient of a linear field is exact up to the factor d * sum(w x^2/r^2)/n0 = 1 on
    # the regular lattice (the d/n0 normalisation): 1e-9 covers round-off.
    assert np.allclose(eff.nu_t[inner], (0.2 * 0.01) ** 2 * gamma, rtol=1e-9)
    # A uniform nu_t and a linear u: no net stress divergence inside.
    assert np.abs(acc[inner]).max() < 1e-9


def test_scene_without_turbulence_computes_no_eddy_viscosity(monkeypatch, small_dam_break):
    def forbidden(*args):
        raise AssertionError("eddy_viscosity called for a scene without turbulence")

    monkeypatch.setattr(K, "eddy_viscosity", forbidden)
    sim = Simulation(small_dam_break)
    sim.step(sim.nominal_dt())
    assert "effect.turbulence" not in sim.timers


@pytest.mark.parametrize("override, key", [("effects.turbulence={smagorinsky = 0.0}", "smagorinsky"),
                                           ("effects.turbulence={filter_width = -1.0}", "filter_width")])
def test_bad_turbulence_values_name_the_key(override, key):
    from mps import SceneError

    with pytest.raises(SceneError, match=f"effects.turbulence.{key}"):
        scene("still_tank", override)
