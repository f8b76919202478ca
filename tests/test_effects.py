"""Only the effects a scene declares are built and called."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fishway import STRAIN_GRADIENTS, Effects, SceneError
from mps import EFFECTS, Simulation
from mps import kernels as K
from mps.closures import TURBULENCE_CLOSURES

from .conftest import ROOT, scene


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


@pytest.mark.parametrize("closure", sorted(TURBULENCE_CLOSURES))
def test_viscosity_folds_into_the_closures_stress_sweep(closure):
    """With a closure declared, the molecular viscosity is summed in the closure's stress sweep:
    no viscosity call of its own, the plan says so, and the acceleration is the one the two
    kernels give separately (the same sum in another order: round-off only)."""
    s = scene("still_tank", "geometry.d0=0.02", "run.frames=false", f'effects.turbulence={{model="{closure}"}}',
              "fluid.kinematic_viscosity=1e-3")
    sim = Simulation(s)
    turb = next(e for e in sim.effects if e.name == "turbulence")
    assert all(e.name != "viscosity" for e in sim.accelerations) and turb.molecular_nu == 1e-3
    assert any("viscosity nu = 0.001 m^2/s in the same stress sweep" in line for line in sim.plan())
    rng = np.random.default_rng(0)
    sim.vel[: sim.n_fluid] = rng.normal(0.0, 0.1, size=(sim.n_fluid, 2))
    sim.step_dt = 1e-3
    folded = np.zeros((sim.n_fluid, 2))
    k_epsilon = closure == "k_epsilon"
    if k_epsilon:  # its stress takes the nu_t of the step's start: have one (the first call sets k, eps up)
        turb.accelerate(sim, np.zeros((sim.n_fluid, 2)))
        nu_t, k = turb.nu_t.copy(), turb.k.copy()
    turb.accelerate(sim, folded)
    if k_epsilon:  # the wall pairs take the wall function's nu_t of that k
        nu_t_wall = np.empty(sim.n_fluid)
        K.wall_function_eddy_viscosity(k, turb._wall_dist, turb.nu, turb.C_MU, turb.KAPPA, turb.E_LOG,
                                       turb.Y_PLUS_LAM, nu_t_wall)
    else:  # Smagorinsky: the nu_t of this velocity, on every pair
        nu_t = nu_t_wall = turb.nu_t.copy()
    apart = np.zeros((sim.n_fluid, 2))
    visc = next(e for e in sim.effects if e.name == "viscosity")
    visc.accelerate(sim, apart)
    K.eddy_viscous_acceleration(sim.pos, sim.vel, sim.neighbours.arrays, sim.n_fluid, sim.n_solve, turb.re_lap,
                                2 * 2 / (sim.consts.n0_lap * sim.consts.lambda_lap), 0.0, nu_t, nu_t_wall, apart)
    assert np.allclose(folded, apart, rtol=1e-12, atol=1e-12 * np.abs(apart).max())
    for _ in range(3):
        sim.step(sim.nominal_dt())
    assert "effect.viscosity" not in sim.timers and sim.timers["effect.turbulence"][1] == 3


def test_no_effects_no_motion():
    s = scene("still_tank", "geometry.d0=0.02", "run.frames=false")
    s = dataclasses.replace(s, effects=Effects())
    sim = Simulation(s)
    p0 = sim.pos.copy()
    for _ in range(5):
        sim.step(sim.nominal_dt())
    assert sim.effects == [] and np.array_equal(sim.pos, p0)
    assert not any(k.startswith("effect.") for k in sim.timers)


@pytest.mark.parametrize("closure", sorted(TURBULENCE_CLOSURES))
@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_every_registered_effect_describes_itself(name, closure):
    s = scene("still_tank", "geometry.d0=0.02", "geometry.tank.side_walls=false",
              "effects.periodic={x0=0.0,length=0.4,drop=0.0}", f'effects.turbulence={{model="{closure}"}}')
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
                                           ("effects.turbulence={filter_width = -1.0}", "filter_width"),
                                           ('effects.turbulence={model="k_epsilon", strain_filter = 0.5}',
                                            "strain_filter"),
                                           ('effects.turbulence={model="k_epsilon", strain_filter = 9.0}',
                                            "strain_filter"),
                                           ("effects.turbulence={strain_filter = 3.0}", "strain_filter"),
                                           ('effects.turbulence={model="k_epsilon", wall_stress = "slip"}',
                                            "wall_stress"),
                                           ('effects.turbulence={wall_stress = "particle"}', "wall_stress"),
                                           ('effects.turbulence={model="k_epsilon", strain_gradient = "exact"}',
                                            "strain_gradient"),
                                           ('effects.turbulence={strain_gradient = "corrected"}', "strain_gradient"),
                                           ('effects.turbulence={model="k_epsilon", wall_production = "log"}',
                                            "wall_production"),
                                           ('effects.turbulence={wall_production = "strain"}', "wall_production")])
def test_bad_turbulence_values_name_the_key(override, key):
    from mps import SceneError

    with pytest.raises(SceneError, match=f"effects.turbulence.{key}"):
        scene("still_tank", override)


# ---------------------------------------------------------------------------------------------
# The k-epsilon closure (both solvers; MPS: mps._effects.KEpsilon).

def _k_epsilon_sim(*over):
    s = scene("still_tank", "geometry.d0=0.01", "run.frames=false", 'effects.turbulence={model="k_epsilon"}', *over)
    sim = Simulation(s)
    return sim, next(e for e in sim.effects if e.name == "turbulence")


def test_k_epsilon_decays_as_homogeneous_turbulence():
    """No strain, uniform k and eps: dk/dt = -eps, deps/dt = -C2 eps^2/k, whose solution is
    k = k0 (1 + t/tau)^-n with n = 1/(C2 - 1), tau = n k0/eps0 (the classical decay law the C2
    constant is fitted to).  Advanced by the kernel alone, with no wall function."""
    sim, eff = _k_epsilon_sim()
    n = sim.n_fluid
    k0, e0, dt, steps = 1.0e-2, 1.0e-2, 1.0e-3, 1000
    k, eps = np.full(n, k0), np.full(n, e0)
    strain2, wall_dist = np.empty(n), np.empty(n)
    for _ in range(steps):
        kn, en = np.empty(n), np.empty(n)
        # Water at rest (no strain) and a wall layer of 0: the wall function never applies.
        K.k_epsilon_advance(
            sim.pos, sim.vel, sim.neighbours.arrays, n, sim.n_solve,
            (eff.re_nd, eff.grad_coeff, eff.re_lap, eff.lap_coeff, eff.n0_nd), eff._model,
            (K.STRAIN_MPS, False, False, 0.0, 0.5 * eff.d0, dt),
            (k, eps, eff.C_MU * k**2 / eps), (kn, en, strain2, wall_dist),
            (sim.vel, 0.0, np.zeros((0, 2))),  # no stress: an empty acc
        )
        k, eps = kn, en
    m = 1.0 / (eff.C2 - 1.0)
    tau = m * k0 / e0
    t = steps * dt
    # The sinks are taken implicitly (first order in dt): at dt/tau = 1e-3 over 1000 steps the
    # lag is ~0.1 %; 1 % leaves room and still tells a wrong exponent (C2 1.92 vs 1.8: 6 %).
    assert np.allclose(k, k0 * (1 + t / tau) ** -m, rtol=1e-2)
    assert np.allclose(eps, e0 * (1 + t / tau) ** (-m - 1), rtol=1e-2)


@pytest.mark.parametrize("strain_gradient", STRAIN_GRADIENTS)
@pytest.mark.parametrize("strain_filter", [0.0, 3.1])
def test_k_epsilon_strain_and_wall_function(strain_filter, strain_gradient):
    """u = (gamma y, 0): 2 S:S = gamma^2 on fully surrounded particles (exact lattice gradient of a
    linear field, and the Shepard smoothing reproduces a linear field on a full support); next to
    a wall eps is the log-law value C_mu^0.75 k^1.5 / (kappa y).  At the free surface (the top
    rows, a truncated support) the corrected gradient is exact too, the plain MPS one falls short."""
    sim, eff = _k_epsilon_sim(f"effects.turbulence.strain_filter={strain_filter}",
                              f'effects.turbulence.strain_gradient="{strain_gradient}"')
    gamma = 3.0
    sim.vel[: sim.n_fluid, 0] = gamma * sim.pos[: sim.n_fluid, 1]
    sim.vel[sim.n_fluid:] = 0.0
    sim.step_dt = 1.0e-3
    eff.accelerate(sim, np.zeros((sim.n_fluid, 2)))
    x, y = sim.pos[: sim.n_fluid].T
    inner = (x > 0.06) & (x < 0.34) & (y > 0.06) & (y < 0.14)
    assert np.allclose(eff._strain2[inner], gamma**2, rtol=1e-9)  # round-off only, as the Smagorinsky test
    near = eff._wall_dist < eff.WALL_LAYER * eff.d0
    assert near.any() and not near[inner].any()
    expected = eff.C_MU**0.75 * eff.k[near] ** 1.5 / (eff.KAPPA * eff._wall_dist[near])
    assert np.allclose(eff.eps[near], expected, rtol=1e-12)
    # Production P = nu_t gamma^2 raised k inside over one step (from the seed value 1e-4).
    assert (eff.k[inner] > eff.K_INITIAL).all()
    top = (x > 0.06) & (x < 0.34) & (y > 0.2 - eff.d0)  # the surface row: half a support
    if strain_filter == 0.0:  # (the Shepard smoothing is not linear-exact on a truncated support)
        if strain_gradient != "mps":
            assert np.allclose(eff._strain2[top], gamma**2, rtol=1e-9)
        else:  # the sums over half a support: (n_i / n0)^2 of it at most
            assert (eff._strain2[top] < 0.9 * gamma**2).all()


def test_k_epsilon_wall_production_is_the_wall_functions():
    """effects.turbulence.wall_production = "wall_function": in the first row k is produced at
    OpenFOAM's epsilonWallFunction rate (nu + nu_t,w) (|u| / y) C_mu^0.25 k^0.5 / (kappa y), not at
    nu_t 2 S:S.  From uniform k and eps (no diffusion in the first step) the step's k gives P back."""
    sim, eff = _k_epsilon_sim('effects.turbulence.wall_production="wall_function"')
    gamma, dt = 3.0, 1.0e-3
    sim.vel[: sim.n_fluid, 0] = gamma * sim.pos[: sim.n_fluid, 1]
    sim.vel[sim.n_fluid:] = 0.0
    sim.step_dt = dt
    eff.accelerate(sim, np.zeros((sim.n_fluid, 2)))
    k0, e0 = eff.K_INITIAL, eff.EPS_INITIAL
    x, y = sim.pos[: sim.n_fluid].T
    floor = np.isclose(eff._wall_dist, 0.5 * sim.d0) & (x > 0.05) & (x < 0.35)  # the floor's first row
    assert floor.any()
    production = (eff.k[floor] * (1.0 + dt * e0 / k0) - k0) / dt
    yw = eff._wall_dist[floor]
    ck = eff.C_MU**0.25 * np.sqrt(k0)
    yp = ck * yw / eff.nu
    assert (yp > eff.Y_PLUS_LAM).all()  # the log region: nu_t,w > 0
    nut_w = eff.nu * (eff.KAPPA * yp / np.log(eff.E_LOG * yp) - 1.0)
    expected = (eff.nu + nut_w) * (gamma * y[floor] / yw) * ck / (eff.KAPPA * yw)
    assert np.allclose(production, expected, rtol=1e-9)  # round-off of the implicit sink only
    # Above the wall layer production stays nu_t 2 S:S (2 S:S = gamma^2 there).
    inner = (x > 0.06) & (x < 0.34) & (y > 0.06) & (y < 0.14)
    nut0 = eff.C_MU * k0**2 / e0
    assert np.allclose((eff.k[inner] * (1.0 + dt * e0 / k0) - k0) / dt, nut0 * gamma**2, rtol=1e-9)


def _still_pool_k(*over) -> float:
    """Mean k (m^2/s^2) after 2 s in the plunging pool filled below its crest (no flow at all), with
    the scene's k-epsilon closure given to MPS too."""
    s = scene("plunging", "fishway.fill_depth=0.10", "run.end_time=2.0", "run.output_interval=1.0",
              "run.frames=false", 'effects.turbulence.solvers=["mps", "interFoam"]', *over)
    sim = Simulation(s)
    sim.run()
    return float(next(e for e in sim.effects if e.name == "turbulence").k.mean())


def test_strain_filter_keeps_particle_noise_from_producing_k():
    """In still water every k the closure makes comes from the particle-scale velocity noise, so
    the pool runs the min-pressure gradient, the noisier one (the plunging scene's
    'corrected_shell' with the pair pre-stress keeps that pool so still that its raw k, 1.4e-4
    m^2/s^2 at 2 s, hardly leaves the seed value 1e-4 and the test would say nothing).  Measured
    at 2 s (2026-12-15): 7.1e-4 m^2/s^2 from the raw velocities, 1.1e-4 with the strain of the
    velocity smoothed over 3.1 d0 (0.15 of it); the bound 0.3 leaves 2x room and fails a filter
    that does nothing.  The raw k must exceed its seed value 1e-4 several times over."""
    noisy = ('numerics.gradient="min_pressure"', "numerics.regularisation=[]")  # DS quiets it: raw k 1.9e-4
    raw = _still_pool_k(*noisy)
    filtered = _still_pool_k(*noisy, "effects.turbulence.strain_filter=3.1")
    assert raw > 5 * 1.0e-4
    assert filtered < 0.3 * raw


@pytest.mark.parametrize("solvers", [["interFoam"], ["mps", "interFoam"], ["mps"]])
def test_a_closure_runs_only_in_the_solvers_the_scene_gives_it(solvers, tmp_path):
    """effects.turbulence.solvers: MPS builds the closure (and calls its kernel) only when named;
    the interFoam case gets its RAS model only when named, and is laminar otherwise."""
    from foamlib import FoamFile

    from openfoam_cases import build_case

    sets = ("geometry.d0=0.02", "run.frames=false", f"effects.turbulence.solvers={solvers!r}".replace("'", '"'))
    s = scene("plunging", *sets)
    sim = Simulation(s)
    has = any(e.name == "turbulence" for e in sim.effects)
    assert has == ("mps" in solvers)
    sim.step(sim.nominal_dt())
    assert ("effect.turbulence" in sim.timers) == ("mps" in solvers)
    assert any(line.startswith("turbulence: no closure in MPS") for line in sim.plan()) == ("mps" not in solvers)
    summary = sim.summary("completed")
    assert ("turbulence" in summary["effects"]) == ("mps" in solvers)
    assert "turbulence" in summary["effects_declared"]
    case = tmp_path / "case"
    build_case(ROOT / "scenes" / "plunging.toml", 0.01, case, overrides=sets)
    tp = FoamFile(case / "constant" / "turbulenceProperties")
    assert tp["simulationType"] == ("RAS" if "interFoam" in solvers else "laminar")


def test_turbulence_solvers_must_be_known():
    for bad in ('[]', '["mps", "mps"]', '["fluent"]'):
        with pytest.raises(SceneError, match="effects.turbulence.solvers"):
            scene("plunging", f"effects.turbulence.solvers={bad}")


def test_k_epsilon_eddy_viscosity_limits_the_time_step():
    """The explicit stress needs dt <= 0.25 lambda / (d nu_t): a large nu_t shortens the step."""
    sim, eff = _k_epsilon_sim()
    assert sim.nominal_dt() == sim.scene.numerics.dt_max
    eff._allocate(sim.n_fluid)
    eff.nu_t[:] = 0.1  # m^2/s, far above the pool's ~1e-3
    limit = 0.25 * sim.consts.lambda_lap / (2 * (0.1 + sim.scene.fluid.kinematic_viscosity))
    assert sim.nominal_dt() == pytest.approx(limit) and limit < sim.scene.numerics.dt_max


def test_k_epsilon_run_resumes_bit_for_bit(tmp_path):
    """k and eps are part of the checkpoint: a resumed run is the uninterrupted one."""
    over = ("geometry.d0=0.0146", "run.end_time=0.04", "run.output_interval=0.01", "run.frames=false",
            'effects.turbulence={model="k_epsilon"}')
    full = Simulation(scene("dam_break", *over))
    full.run()
    part = Simulation(scene("dam_break", *over, "run.checkpoint_wall_seconds=1e-9"), out=tmp_path)
    part.run(until=0.02)
    resumed = Simulation.resume(tmp_path)
    resumed.run()
    eff_full = next(e for e in full.effects if e.name == "turbulence")
    eff_res = next(e for e in resumed.effects if e.name == "turbulence")
    assert np.array_equal(resumed.vel, full.vel) and np.array_equal(eff_res.k, eff_full.k)
    assert np.isfinite(eff_full.k).all() and (eff_full.k > 0).all() and (eff_full.eps > 0).all()


def test_k_epsilon_fields_are_in_the_frames(tmp_path):
    import meshio

    s = scene("dam_break", "geometry.d0=0.0146", "run.end_time=0.02", "run.output_interval=0.01",
              'effects.turbulence={model="k_epsilon"}')
    sim = Simulation(s, out=tmp_path)
    sim.run()
    frame = sorted((tmp_path / "frames").glob("*.vtu"))[-1]
    data = meshio.read(frame).point_data
    nf = sim.n_fluid
    for name in ("turbulent_kinetic_energy", "dissipation_rate", "eddy_viscosity"):
        assert name in data and (data[name][:nf] > 0).all() and (data[name][nf:] == 0).all()


def test_wall_function_eddy_viscosity_is_openfoams_nutkwallfunction():
    """nu_t,w = nu (kappa y+ / ln(E y+) - 1), y+ = C_mu^0.25 k^0.5 y / nu, above y+_lam = 11.53 and 0
    below (OpenFOAM v1912 nutkWallFunction); worked by hand for k = 1e-3 m^2/s^2, y = 5 mm:
    y+ = 0.5477 * 0.03162 * 0.005 / 1e-6 = 86.6, nu_t,w = 1e-6 (0.41 * 86.6 / ln(848.6) - 1) = 4.27e-6."""
    sim, eff = _k_epsilon_sim()
    k = np.array([1.0e-3, 1.0e-3, 1.0e-6])
    y = np.array([0.005, 1.0e-5, 0.005])  # the second and third sit in the viscous sublayer (y+ < 11.53)
    out = np.empty(3)
    K.wall_function_eddy_viscosity(k, y, eff.nu, eff.C_MU, eff.KAPPA, eff.E_LOG, eff.Y_PLUS_LAM, out)
    yp = 0.09**0.25 * np.sqrt(1e-3) * 0.005 / 1e-6
    assert out[0] == pytest.approx(1e-6 * (0.41 * yp / np.log(9.8 * yp) - 1.0), rel=1e-12)
    assert out[0] == pytest.approx(4.27e-6, rel=2e-3)  # the hand value, to its 3 digits
    assert out[1] == 0.0 and out[2] == 0.0


@pytest.mark.parametrize("wall_stress, expect_wall_function", [(None, True), ("wall_function", True),
                                                               ("particle", False)])
def test_wall_pairs_take_the_chosen_eddy_viscosity(wall_stress, expect_wall_function):
    """Sheared water next to the floor: with the wall function the wall pairs' eddy viscosity is
    nu_t,w of the particle's k and y (first row y = d0/2), far below its own nu_t; with 'particle'
    it is nu_t itself (the closure before the wall function)."""
    over = () if wall_stress is None else (f'effects.turbulence.wall_stress="{wall_stress}"',)
    sim, eff = _k_epsilon_sim(*over)
    sim.vel[: sim.n_fluid, 0] = 3.0 * sim.pos[: sim.n_fluid, 1]
    sim.vel[sim.n_fluid:] = 0.0
    sim.step_dt = 1.0e-3
    eff.accelerate(sim, np.zeros((sim.n_fluid, 2)))  # k and eps of this shear: the next step's start
    nu_t, k = eff.nu_t.copy(), eff.k.copy()
    acc = np.zeros((sim.n_fluid, 2))
    eff.accelerate(sim, acc)
    first_row = np.isclose(eff._wall_dist, 0.5 * sim.d0)
    assert first_row.any()
    near = np.isfinite(eff._wall_dist)  # the others have no wall pair: 0
    yp = eff.C_MU**0.25 * np.sqrt(k[near]) * eff._wall_dist[near] / eff.nu
    nu_t_w = np.zeros(sim.n_fluid)
    nu_t_w[near] = np.where(yp > eff.Y_PLUS_LAM, eff.nu * (eff.KAPPA * yp / np.log(eff.E_LOG * yp) - 1.0), 0.0)
    assert (nu_t_w[first_row] < nu_t[first_row]).all()  # so the two choices give different stresses
    coeff = 2 * 2 / (sim.consts.n0_lap * sim.consts.lambda_lap)
    by_choice = {}
    for wall_function, wall_nu_t in ((True, nu_t_w), (False, nu_t)):
        ref = np.zeros((sim.n_fluid, 2))
        K.eddy_viscous_acceleration(sim.pos, sim.vel, sim.neighbours.arrays, sim.n_fluid, sim.n_solve, eff.re_lap,
                                    coeff, eff.molecular_nu, nu_t, wall_nu_t, ref)
        by_choice[wall_function] = ref
    scale = np.abs(by_choice[True]).max()
    assert not np.allclose(by_choice[True], by_choice[False], rtol=1e-6, atol=1e-6 * scale)
    # The same sums in another order: round-off only.
    assert np.allclose(acc, by_choice[expect_wall_function], rtol=1e-10, atol=1e-10 * scale)


@pytest.mark.parametrize("u_star", [0.005, 0.05, 0.3])
def test_log_law_friction_velocity_inverts_the_depth_mean(u_star):
    """The channel check's u*(U) against its U(u*) (smooth walls, H = 0.1 m, water): to round-off,
    and a mean speed of zero is an error, not a NaN."""
    from mps._validation import log_law_friction_velocity, log_law_mean_speed

    mean_speed = log_law_mean_speed(u_star, 0.1, 1e-6)
    assert log_law_friction_velocity(mean_speed, 0.1, 1e-6) == pytest.approx(u_star, rel=1e-12)
    with pytest.raises(ValueError, match="mean_speed"):
        log_law_friction_velocity(0.0, 0.1, 1e-6)


def _channel_friction_ratio(numerics: dict, window: tuple[float, float], seed: int | None) -> float:
    """The k-epsilon channel's u* over the log law's at its mean speed U, from the depth-mean
    momentum balance of a periodic channel, dU/dt = g_x - u*^2 / H (no mean pressure gradient
    along x), over ``window`` (s).  The water starts as a plug at the log law's mean (1.195 m/s,
    u* = 0.05 m/s), with ``seed``: perturbed by 1 % of it in velocity and 1e-3 d0 in position."""
    from mps._validation import CHANNEL_DEPTH as H
    from mps._validation import CHANNEL_SLOPE_G as gx
    from mps._validation import log_law_friction_velocity, log_law_mean_speed, open_channel_scene

    nu = 1e-6
    t_a, t_b = window
    # Output times every second, so that both ends of the window are output times ``run`` stops at
    # (until 2026-12-23 the interval was t_b - t_a, and u_a was read at the output time before t_a).
    sim = Simulation(open_channel_scene(numerics, end_time=t_b, output_interval=1.0))
    u0 = log_law_mean_speed(np.sqrt(gx * H), H, nu)
    sim.vel[: sim.n_fluid, 0] = u0
    if seed is not None:
        rng = np.random.default_rng(seed)
        sim.vel[: sim.n_fluid] += 1e-2 * u0 * rng.standard_normal((sim.n_fluid, 2))
        sim.pos[: sim.n_fluid] += 1e-3 * sim.d0 * rng.standard_normal((sim.n_fluid, 2))
    sim.run(until=t_a)
    assert sim.t == pytest.approx(t_a)
    u_a = sim.vel[: sim.n_fluid, 0].mean()
    sim.run()
    u_b = sim.vel[: sim.n_fluid, 0].mean()
    resistance = gx - (u_b - u_a) / (t_b - t_a)  # u*^2 / H
    assert resistance > 0.0, (u_a, u_b)  # a channel without resistance accelerates at g_x
    return float(np.sqrt(resistance * H) / log_law_friction_velocity(0.5 * (u_a + u_b), H, nu))


CHANNEL_WINDOW = (8.0, 14.0)
"""s: after the wall profile has formed (from a plug, about 5 s), the window of the least spread."""
CHANNEL_SEEDS = (1, 2, 3)
"""Three perturbed starts: the channel's u* ratio is a statistic of a chaotic flow, and each start
settles into its own particle arrangement, whose wall drag a longer window does not average out
(docs/notes/2026-12-23-log-law-channel-spread.md: 67 starts, 1 and 2 threads, two sizes of
perturbation: 0.897 +- 0.017 over 8-14 s, 0.865-0.964).  The mean of three spreads by 0.010, so
the bound 0.85 lies 4.9 of its standard deviations below; of 20 000 triples drawn from the 67, the
lowest mean was 0.869."""


def test_k_epsilon_open_channel_follows_the_log_law():
    """A periodic open channel on a flat floor, depth H = 0.1 m, driven by g_x = 0.025 m/s^2, with
    the fishway scenes' numerics (scenes/plunging.toml): the channel's resistance at its mean speed
    against the smooth-wall log law's (kappa 0.41, E 9.8, the wall function's), within 15 % in u*
    (U ~ u* ln u*, so about 15 % in U at one u*), for the wall function's y and the coarse depth
    (10 particles).  The mean over CHANNEL_SEEDS: one start's ratio varies by 0.017 from start to
    start (measured with 1 and 2 threads; another CPU's round-off is one more perturbation)."""
    import tomllib

    with open(ROOT / "scenes" / "plunging.toml", "rb") as fh:
        numerics = tomllib.load(fh)["numerics"]
    ratios = [_channel_friction_ratio(numerics, CHANNEL_WINDOW, seed) for seed in CHANNEL_SEEDS]
    assert float(np.mean(ratios)) == pytest.approx(1.0, abs=0.15), ratios


@pytest.mark.xfail(strict=True, reason=(
    "known defect, measured 2026-12-14 (README 'The method'): without the "
    "gradient correction the channel settles at a depth-mean 0.38-0.45 m/s against the log law's 1.20 m/s; "
    "85 % of the drag is a bulk drag of the pressure correction, 14 % the wall-function stress"))
def test_k_epsilon_open_channel_without_the_gradient_correction_follows_the_log_law():
    """The same channel with the min-pressure gradient without GC (the plunging scene's
    'corrected_shell' always takes GC), one unperturbed start over 5-10 s: its ratio, 1.62, is
    far outside the bound whatever the start (the drag shows at once)."""
    import tomllib

    with open(ROOT / "scenes" / "plunging.toml", "rb") as fh:
        numerics = tomllib.load(fh)["numerics"]
    numerics.update(gradient="min_pressure", gradient_correction=False)
    assert _channel_friction_ratio(numerics, (5.0, 10.0), None) == pytest.approx(1.0, abs=0.15)


def _effect_classes():
    from mps._effects import EFFECTS
    from mps.closures import TURBULENCE_CLOSURES

    classes = [c for c in EFFECTS.values() if isinstance(c, type)] + list(TURBULENCE_CLOSURES.values())
    return sorted(set(classes), key=lambda c: c.__name__)


@pytest.mark.parametrize("cls", _effect_classes(), ids=lambda c: c.__name__)
def test_every_effect_meets_the_protocol_and_declares_what_it_does(cls):
    """Each registered effect has every hook of ``Effect``, and a capability flag is set exactly
    where the effect implements that hook itself (the step reads the flags, never probes)."""
    from mps._effects import BaseEffect, Effect

    assert issubclass(cls, BaseEffect) and isinstance(cls.__new__(cls), Effect)

    def own(hook: str) -> bool:
        return getattr(cls, hook) is not getattr(BaseEffect, hook)

    assert cls.stage in ("predict", "boundary")
    assert own("accelerate") == (cls.stage == "predict")
    assert own("wrap") == (cls.stage == "boundary")
    assert own("dt_limit") == cls.limits_dt
    assert own("state") == own("load_state") == cls.has_state
    assert own("fold_viscosity") == cls.absorbs_viscosity
    assert own("describe")
