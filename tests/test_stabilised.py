"""The stabilised MPS family as implemented: each option's defining property, measured on small
particle sets (docs/hard_cases.md gives the equations), and each run in the periodic fishway."""

from __future__ import annotations

import numpy as np
import pytest

from mps import GRADIENTS, LAPLACIANS, REGULARISERS, SOURCES, Simulation
from mps import kernels as K
from mps.stages.laplacians import HIGHER_ORDER, STANDARD, lattice_sum_wr2

from .conftest import scene
from .test_registries import _set


def _lattice(n: int, d0: float = 1.0) -> np.ndarray:
    g = (np.arange(n) + 0.5) * d0
    x, y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel()])


def _pairs(pos: np.ndarray, cutoff: float):
    """The neighbour structure of ``pos`` (every pair within cutoff, no periodic image), brute force."""
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    nbr, start = [], [0]
    for i in range(len(pos)):
        js = np.nonzero((d[i] < cutoff) & (np.arange(len(pos)) != i))[0]
        nbr.extend(js)
        start.append(len(nbr))
    return (np.zeros((1, 2)), np.array(start, np.int64), np.array(nbr, np.int32), np.zeros(len(nbr), np.int32))


@pytest.mark.parametrize("re", [2.1, 3.1, 4.1])
def test_the_higher_order_laplacian_is_exact_for_r_squared_on_the_lattice_and_the_printed_one_is_not(re):
    """<lap r^2> = 2d = 4 on a full lattice with the lattice sum S as scale (the rule of both
    Laplacians); HL's printed 1/n0 gives sum (3 re / r^3) r^2 / n0 instead, measured here."""
    m = int(np.ceil(re)) + 1
    pts = [(a, b) for a in range(-m, m + 1) for b in range(-m, m + 1) if 0 < np.hypot(a, b) < re]
    r = np.array([np.hypot(a, b) for a, b in pts])
    for kind, w in ((STANDARD, re / r - 1.0), (HIGHER_ORDER, 3.0 * re / r**3)):
        lap = 4.0 / lattice_sum_wr2(kind, re) * np.sum(w * r * r)
        assert lap == pytest.approx(4.0, rel=1e-12)  # the scale is defined by it: round-off only
    n0 = np.sum(re / r - 1.0)
    printed = np.sum(3.0 * re / r**3 * r * r) / n0 / 4.0
    assert printed == pytest.approx({2.1: 2.126, 3.1: 1.857, 4.1: 1.705}[re], abs=1e-3)  # docs/hard_cases.md


def test_the_higher_order_source_is_the_rate_of_the_number_density():
    """Dn/Dt of ``number_density_rate`` against a central difference of n over +-h of the same motion
    (a random velocity field on a jittered lattice): the two agree to O(h^2); h = 1e-6 d0."""
    rng = np.random.default_rng(1)
    pos = _lattice(9) + rng.uniform(-0.2, 0.2, (81, 2))
    vel = rng.normal(size=(81, 2))
    re = 2.1
    pairs = _pairs(pos, re + 0.5)
    n, rate = np.empty(81), np.empty(81)
    K.number_density_rate(pos, vel, pairs, 81, re, n, rate)
    h = 1e-6
    n_plus, n_minus = np.empty(81), np.empty(81)
    K.number_density(pos + h * vel, pairs, 81, re, n_plus)
    K.number_density(pos - h * vel, pairs, 81, re, n_minus)
    # pairs that cross re within +-h would break the difference: none at this jitter (checked by the n's)
    np.testing.assert_allclose(rate, (n_plus - n_minus) / (2 * h), rtol=1e-5, atol=1e-5)


def test_the_error_compensating_source_is_hs_at_n0_and_adds_the_density_error():
    """ECS: s = (1 + |e|) hs + |hs| e; with e = 0 it is HS exactly, and a particle compressed at rest
    (hs = 0) gets no extra source (the terms are products of the two errors)."""
    sim = Simulation(scene("still_tank", "geometry.d0=0.02", "numerics.source='error_compensating'",
                           "run.frames=false"))
    src = sim.ppe_source
    src.sweep()
    n0 = sim.consts.n0_nd
    src.rate[:] = 3.0
    sim.n[: sim.n_solve] = n0
    np.testing.assert_allclose(src.source(1e-3), 1e-3 / n0 * 3.0)
    sim.n[: sim.n_solve] = 1.1 * n0
    hs = 1e-3 / n0 * 3.0
    np.testing.assert_allclose(src.source(1e-3), 1.1 * hs + hs * 0.1)
    src.rate[:] = 0.0
    np.testing.assert_allclose(src.source(1e-3), 0.0)


def test_the_cmps_gradient_conserves_momentum_and_the_min_pressure_one_does_not():
    """Over a cloud of fluid particles alone (no walls) with random pressures, the forces of CMPS's
    antisymmetric pair terms sum to zero (round-off: 1e-12 of the largest); min-pressure's do not."""
    rng = np.random.default_rng(2)
    pos = _lattice(10) + rng.uniform(-0.15, 0.15, (100, 2))
    p = rng.uniform(0, 100, 100)
    pairs = _pairs(pos, 2.6)
    n0 = K.lattice_constants(2.1)[0]
    grad = np.empty((100, 2))
    K.pressure_gradient_cmps(pos, pairs, 100, 100, p, 2.1, n0, False, np.empty(100), grad)
    assert np.abs(grad.sum(axis=0)).max() < 1e-12 * np.abs(grad).max() * 100
    std = np.empty((100, 2))
    K.pressure_gradient(pos, pairs, 100, 100, p, 2.1, n0, True, False, std)
    assert np.abs(std.sum(axis=0)).max() > 1e-3 * np.abs(std).max()


def test_dynamic_stabilisation_restores_the_distance_of_a_close_pair_and_leaves_the_rest():
    """A fluid pair at 0.5 d0 approaching at 0.1 d0/dt leaves one DS correction exactly at r_DS, its
    momentum unchanged; a pair at 0.9 d0 (beyond r_DS = 0.8 d0) is not touched."""
    dt, r_ds = 1e-3, 0.8
    for gap, touched in ((0.5, 1), (0.9, 0)):
        pos = np.array([[0.0, 0.0], [gap, 0.0]])
        vel = np.array([[0.05, 0.0], [-0.05, 0.0]]) / dt
        before = vel.sum(axis=0).copy()
        moved = K.dynamic_stabilisation(pos, vel, _pairs(pos, 2.0), 2, 2, r_ds, dt, np.empty((2, 2)))
        assert moved == 2 * touched
        np.testing.assert_allclose(vel.sum(axis=0), before, atol=1e-9)
        expected = r_ds if touched else gap
        assert pos[1, 0] - pos[0, 0] == pytest.approx(expected, rel=1e-12)


def test_shifting_evens_a_displaced_particle_and_does_not_move_still_water():
    """A particle pushed 0.2 d0 off its lattice site moves back towards it (the lattice's mean
    neighbour-distance error falls); with every velocity zero nothing moves (the shift scales with |u|)."""
    pos = _lattice(11)
    c = 60
    pos[c, 0] += 0.2
    pairs = _pairs(pos, 4.2)
    n0 = K.lattice_constants(2.1)[0]
    n0_wide = K.lattice_constants(4.1)[0]
    vel = np.zeros_like(pos)
    still = pos.copy()
    assert K.shift_particles(still, vel.copy(), pairs, 121, 121, 2.1, 4.1, n0, 0.97 * n0_wide, 1.0, 0.1,
                             np.empty((121, 2))) == 0
    np.testing.assert_array_equal(still, pos)
    moving = pos.copy()
    vel[:, 0] = 1.0  # uniform flow: no velocity gradient, so the Taylor term is zero
    K.shift_particles(moving, vel, pairs, 121, 121, 2.1, 4.1, n0, 0.97 * n0_wide, 0.1, 0.1, np.empty((121, 2)))
    assert moving[c, 0] < pos[c, 0]  # back towards its site at +0.0
    assert moving[c, 0] > pos[c, 0] - 0.2  # not past it


UNSTABLE = {("numerics.gradient", "seed"): "the seed's p_j - p_i is not repulsive where p_j < p_i (tensile "
            "instability): 2 particles inside the weir by 0.3 s here; the dam break blows up at t = 0.09 s "
            "(docs/accuracy.md)"}
"""Options known to fail the fishway, with why: strict xfails, so a fix shows."""
FISHWAY_OPTIONS = [
    pytest.param(k, n, id=f"{k}={n}", marks=[pytest.mark.xfail(strict=True, reason=UNSTABLE[k, n])]
                 if (k, n) in UNSTABLE else [])
    for k, reg in (("numerics.gradient", GRADIENTS), ("numerics.source", SOURCES),
                   ("numerics.laplacian", LAPLACIANS), ("numerics.regularisation", REGULARISERS))
    for n in reg
]


def _fishway_run(*sets: str) -> Simulation:
    return Simulation(scene("plunging", "geometry.d0=0.02", "run.end_time=0.3", "run.frames=false", *sets))


@pytest.mark.parametrize("key, name", FISHWAY_OPTIONS)
def test_every_option_runs_in_the_periodic_fishway(key, name):
    """The plunging pool at d0 = 0.02 m, 0.3 s (water over the crest and through the periodic cut):
    no NaN, nothing lost, every solve converged.  Each option alone: without the scene's DS unless
    the option is a regulariser (DS holds even the seed's gradient, next test)."""
    alone = () if key == "numerics.regularisation" else ("numerics.regularisation=[]",)
    sim = _fishway_run(*alone, _set(key, name))
    _assert_sound(sim)


def test_dynamic_stabilisation_keeps_the_seed_gradient_out_of_the_weir():
    """The seed's gradient, a strict xfail alone (tensile instability: 2 particles inside the weir
    by 0.3 s), runs sound with the scene's DS, which pushes every pair closer than 0.8 d0 apart."""
    sim = _fishway_run("numerics.gradient='seed'")
    assert sim.scene.numerics.regularisation == ("dynamic_stabilisation",)
    _assert_sound(sim)


def _assert_sound(sim: Simulation) -> None:
    n = sim.n_fluid
    sim.run()
    assert sim.n_fluid == n and np.isfinite(sim.pos).all() and np.isfinite(sim.p).all()
    assert sim.escaped_mask().sum() == 0 and sim.ppe["failures"] == 0
    assert sim.rows[-1]["wall_penetrations"] == 0


@pytest.mark.xfail(strict=True, reason="CMPS as published, (p_i + p_j) - (p_hat_i + p_hat_j) with p_hat the "
                   "least pressure within re, gives 0 for a linear field on a full lattice: p - p_hat is the "
                   "same for every particle there, so the pair terms cancel (docs/hard_cases.md)")
def test_the_cmps_gradient_of_a_linear_field_is_its_slope():
    """p = 1000 x + 5000 Pa on a 15 x 15 lattice: <grad p> at the centre should be (1000, 0) Pa/m, as the
    min-pressure gradient gives to round-off.  Measured: (0, 0)."""
    pos = _lattice(15)
    p = 1000.0 * pos[:, 0] + 5000.0
    pairs = _pairs(pos, 2.6)
    n0 = K.lattice_constants(2.1)[0]
    grad = np.empty((225, 2))
    K.pressure_gradient_cmps(pos, pairs, 225, 225, p, 2.1, n0, False, np.empty(225), grad)
    np.testing.assert_allclose(grad[112], (1000.0, 0.0), atol=1.0)


def test_the_higher_order_source_overstates_the_divergence_of_a_linear_flow():
    """HS's -(1/n0) Dn/Dt is the velocity divergence of the continuum; on a full lattice, for u = r
    (div u = 2), it gives sum (re/r) / n0 = 1 + count/n0: 2.84 at re = 2.1 d0, where the MPS divergence
    (d/n0) sum u_ij . r_ij w / r^2 gives 2 exactly.  The PPE then asks for 42 % more correction than the
    flow's divergence (docs/hard_cases.md: why HS alone runs away here)."""
    pos = _lattice(15)
    vel = pos - pos[112]
    pairs = _pairs(pos, 2.6)
    n, rate = np.empty(225), np.empty(225)
    K.number_density_rate(pos, vel, pairs, 225, 2.1, n, rate)
    n0, _, count = K.lattice_constants(2.1)
    assert -rate[112] / n0 == pytest.approx(1.0 + count / n0, rel=1e-12)
    assert -rate[112] / n0 == pytest.approx(2.835, abs=1e-3)
