"""Scene files: what is simulated (geometry, fluid, effects) and how (numerics), from one TOML.

A scene is a tree of frozen dataclasses.  Every key of the TOML maps onto a field; unknown keys,
wrong types and impossible values raise :class:`SceneError` with one line naming the key.
Command-line overrides (``--set section.key=value``) are applied to the raw TOML tree before it is
checked, so they obey exactly the same rules.  What only one solver reads (the MPS numerics' named
options) that solver checks against its own registries (``mps.check_mps_scene``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from ._files import RunFileError, read_text
from .closures import CLOSURES


class SceneError(ValueError):
    """A scene file or override is wrong; the message names the key and why."""


# ---------------------------------------------------------------------------------------------
# Dataclasses.  Lengths in m, times in s, densities in kg/m^3, viscosities in m^2/s.


@dataclass(frozen=True)
class Rectangle:
    """An axis-aligned box [x0, x1] x [y0, y1] in m."""

    x: tuple[float, float]
    """[x0, x1] (m)."""
    y: tuple[float, float]
    """[y0, y1] (m)."""

    def check(self, key: str) -> None:
        if not (self.x[1] > self.x[0]):
            raise SceneError(f"{key}.x: must be [x0, x1] with x1 > x0, got {list(self.x)}")
        if not (self.y[1] > self.y[0]):
            raise SceneError(f"{key}.y: must be [y0, y1] with y1 > y0, got {list(self.y)}")

    def contains(self, other: "Rectangle", tol: float = 0.0) -> bool:
        return (
            other.x[0] >= self.x[0] - tol
            and other.x[1] <= self.x[1] + tol
            and other.y[0] >= self.y[0] - tol
            and other.y[1] <= self.y[1] + tol
        )


@dataclass(frozen=True)
class Tank:
    """An open-topped rectangular tank: floor at y = 0, walls at x = 0 and x = length."""

    length: float
    """Floor length between the side walls (m)."""
    height: float
    """Wall height (m); with periodic ends, fluid above it counts as escaped through the open top."""
    side_walls: bool = True
    """False for a tank whose ends are a periodic boundary (the floor runs on through the cut)."""


@dataclass(frozen=True)
class Geometry:
    d0: float
    """Initial particle spacing (m); particles sit on the lattice ((i + 1/2) d0, (j + 1/2) d0)."""
    tank: Tank
    fluid: tuple[Rectangle, ...]
    """Regions filled with water at rest."""
    solid: tuple[Rectangle, ...] = ()
    """Extra solid blocks inside the tank (weirs, obstacles)."""
    wall_layers: int = 2
    """Layers of wall particles (take part in the pressure Poisson equation); dummy layers behind
    them are added automatically to fill the number-density radius."""


@dataclass(frozen=True)
class Fluid:
    density: float = 1000.0
    """rho (kg/m^3)."""
    kinematic_viscosity: float = 1.0e-6
    """nu (m^2/s), of [effects.viscosity] and of the closures' molecular part."""


@dataclass(frozen=True)
class GravityEffect:
    acceleration: tuple[float, float] = (0.0, -9.81)
    """g (m/s^2), [g_x, g_y]."""


@dataclass(frozen=True)
class ViscosityEffect:
    """Laminar viscosity nu <lap u> (seed eq. (6)) with nu = fluid.kinematic_viscosity."""


TURBULENCE_MODELS = tuple(CLOSURES)
"""The closures a scene can name (``fishway.closures``, one module each)."""
SOLVERS = ("mps", "interFoam")
"""The two solvers a scene's closure can be given to (``effects.turbulence.solvers``)."""


WALL_STRESSES = ("particle", "wall_function")
"""How the MPS k-epsilon closure gives a fluid particle's wall pairs an eddy viscosity."""
STRAIN_GRADIENTS = ("mps", "corrected", "corrected_fluid")
"""The velocity gradient whose strain rate produces k in the MPS k-epsilon closure."""
WALL_PRODUCTIONS = ("strain", "wall_function")
"""How the MPS k-epsilon closure produces k in the wall layer."""


@dataclass(frozen=True)
class TurbulenceEffect:
    """Turbulence: by default the sub-particle-scale Smagorinsky eddy viscosity (the seed's named
    future work) nu_t = (Cs Delta)^2 |S| (Gotoh, Shibahara & Sakai 2001), added to the momentum
    equation; or a RANS closure (k-epsilon in both solvers; k-omega SST and the k-epsilon
    variants in interFoam only)."""

    model: str = "smagorinsky"
    """'smagorinsky' (both solvers), 'k_epsilon' (RANS standard k-epsilon with the log-law wall
    function, both solvers with the same constants) or 'k_omega_sst' (RANS k-omega SST with wall
    functions, the engineering-standard closure of interFoam fishway studies), 'realizable_k_epsilon'
    or 'rng_k_epsilon' (the standard model's realizable and RNG variants, OpenFOAM's realizableKE
    and RNGkEpsilon); the MPS solver refuses the last three.  smagorinsky and filter_width belong
    to the Smagorinsky model only."""
    smagorinsky: float = 0.12
    """Cs; about 0.1-0.2 in the literature."""
    filter_width: float = 1.0
    """The filter width Delta in units of d0 (1: the particle size, Gotoh et al.; the kernel's
    support re is the other common choice)."""
    wall_stress: str | None = None
    """MPS k-epsilon only (unset: 'wall_function'): the eddy viscosity of a fluid particle's pairs
    with wall particles (at rest).  'wall_function': the standard wall function's nu (kappa y+ / ln(E y+) - 1), y the
    distance to the wall surface (OpenFOAM's nutkWallFunction, the interFoam reference's wall
    condition: the log-law wall stress); 'particle': the particle's own nu_t (in the log layer
    ln(E y+) ~ 5-8 times the wall function's, so that much more wall drag)."""
    strain_filter: float = 0.0
    """MPS k-epsilon only: radius (in d0) of a Shepard smoothing of the particle velocities before
    the strain rate that produces k (0: none, the raw particle velocities).  Why an option: the
    particle-scale velocity noise of MPS is seen as shear and produces k in still water (measured:
    nu_t 4.9e-4 m^2/s after 6 s in a still pool, docs/notes/2026-12-fishway-measurements.md)."""
    strain_gradient: str | None = None
    """MPS k-epsilon only (unset: 'mps'): the velocity gradient of the strain rate that produces k
    and epsilon.  'mps': (d/n0) sum (u_j - u_i) (x) r_ij w / r^2, which falls short on a truncated
    support (the free surface: about n_i / n0 of the gradient); 'corrected': the same sums with
    the correction matrix C_i = [(1/n0) sum w r (x) r / r^2]^-1 of GC (Khayyer & Gotoh 2011) in
    place of d/n0, exact for linear fields on any support; 'corrected_fluid': that over the fluid
    neighbours only, leaving the wall's zero velocity out (a cell-centred gradient leaves it out of
    every cell but the wall-adjacent one, whose production the wall function replaces)."""
    solvers: tuple[str, ...] = ("mps", "interFoam")
    """Which solvers run the closure.  ("interFoam",): the interFoam reference only, and MPS runs
    without one, as the seed's MPS did: its particle-scale dissipation (the pressure correction's
    shear stress, docs/notes/2026-12-fishway-measurements.md) then stands for the sub-particle-scale
    stress.  A solver left out computes nothing of it (no object, no array, no kernel call)."""
    wall_production: str | None = None
    """MPS k-epsilon only (unset: 'strain'): the production of k in the wall layer (the first row).
    'strain': nu_t 2 S:S as everywhere; 'wall_function': the log law's,
    (nu + nu_t,w) (|u| / y) C_mu^0.25 k^0.5 / (kappa y), as OpenFOAM's epsilonWallFunction sets G
    in wall-adjacent cells (the interFoam reference)."""


@dataclass(frozen=True)
class PeriodicEffect:
    """Periodic boundary in x whose translation carries a vertical shift: xi = (L, -Delta)
    (seed eqs. (16)-(17)).  A particle leaving at x = x0 + L re-enters at x0, raised by Delta."""

    x0: float
    """Upstream end of the periodic span (m)."""
    length: float
    """Periodic length L (m)."""
    drop: float = 0.0
    """Vertical shift Delta of the translation (m): a particle leaving downstream re-enters raised by it."""


@dataclass(frozen=True)
class Effects:
    """Physics the scene declares.  An absent effect is ``None`` and is never computed."""

    gravity: GravityEffect | None = None
    viscosity: ViscosityEffect | None = None
    periodic: PeriodicEffect | None = None
    turbulence: TurbulenceEffect | None = None

    def declared(self) -> list[str]:
        return [f.name for f in dataclasses.fields(self) if getattr(self, f.name) is not None]

    def turbulence_for(self, solver: str) -> "TurbulenceEffect | None":
        """The closure ``solver`` ('mps' or 'interFoam') runs: the declared one if its ``solvers``
        name it, else None (that solver runs without one)."""
        t = self.turbulence
        return t if t is not None and solver in t.solvers else None


@dataclass(frozen=True)
class Pressure:
    solver: str = "pcg_two_level"
    """The registered pressure solver (``mps.PRESSURE_SOLVERS``): 'pcg_two_level', 'pcg_two_level_smoothed',
    'pcg_jacobi', 'scipy_cg', 'direct', 'amg_cg' (where pyamg is installed)."""
    rtol: float = 1.0e-6
    """Relative residual ||b - A p|| / ||b|| at which the pressure solve stops."""
    max_iterations: int = 2000
    """Iterations of one pressure solve at most."""
    on_failure: str = "stop"
    """'stop': a solve that does not converge ends the run with an error; 'warn': it is counted
    and reported in the summary."""


@dataclass(frozen=True)
class Collision:
    """Pairwise collision step after predict (Koshizuka's practice): pairs closer than
    ``distance`` d0 that approach exchange momentum along their line with restitution e."""

    distance: float = 0.5
    """Pairs closer than this (in d0) collide."""
    restitution: float = 0.2
    """Restitution coefficient e of a collision (0: fully inelastic along the line, 1: elastic)."""
    wall_distance: float | None = None
    """Fluid-wall pairs closer than this (in d0) collide; unset: ``distance``.  Above 0.5 a fluid
    particle cannot slip between two wall particles d0 apart (at the gap it is d0/2 from both)."""


@dataclass(frozen=True)
class Numerics:
    re_number_density: float = 2.1
    """Radius for number density and gradient, in units of d0 (seed: 2.1)."""
    re_laplacian: float = 4.1
    """Radius for the Laplacian (viscosity and PPE), in units of d0 (seed: 4.1)."""
    beta: float = 0.97
    """Free surface where n* < beta n0 (seed eq. (15))."""
    surface: str = "density"
    """'density' (seed eq. (15) alone) or 'density_and_count' (also fewer neighbours than
    surface_count_ratio of a full lattice's count within re)."""
    surface_count_ratio: float = 0.85
    """With 'density_and_count': free surface also where fewer than this share of a full lattice's
    neighbours lie within re."""
    courant: float = 0.1
    """alpha_dt of seed eq. (14): dt = min(alpha_dt d0 / v_max, dt_max)."""
    dt_max: float = 1.0e-3
    """The longest time step (s)."""
    gradient: str = "min_pressure"
    """'min_pressure' (Koshizuka: p_j - min p, always repulsive), 'seed' (p_j - p_i, eq. (3)) or
    'corrected_shell' (GC-corrected p_j - p_i plus the min-pressure repulsion within 1.5 d0 only, a
    free-surface particle's pre-stress interpolated from its shell)."""
    gradient_correction: bool = False
    """GC (Khayyer & Gotoh 2011): the gradient made exact for linear fields on truncated supports
    (always on in the 'corrected_shell' gradient)."""
    clip_negative_pressure: bool = True
    """Negative pressures set to zero after each solve (the usual MPS practice)."""
    source: str = "density"
    """PPE source: 'density' (seed eq. (13)) or 'mixed' (velocity divergence + gamma x density)."""
    source_relaxation: float = 1.0
    """gamma, the weight of the density deviation (n* - n0)/n0 in the PPE source; 1 with 'density' is
    seed eq. (13); Koshizuka's sample code uses 0.2; mixed sources use about 0.01-0.1."""
    divergence_relaxation: float = 1.0
    """Weight of the velocity-divergence term of the 'mixed' source: the wide Laplacian (re 4.1 d0)
    and the narrow gradient/divergence (re 2.1 d0) make the projection overshoot fine-scale modes,
    so a full weight can amplify them (measured: docs/notes/2026-12-mps-numerics-measurements.md)."""
    compressibility: float = 0.0
    """Artificial compressibility kappa (1/Pa): lap p - (rho kappa / dt^2) p = source (Ikeda et al.);
    0 is the incompressible seed form; water's true value is 4.5e-10."""
    collision: Collision | None = None
    """Collision stabilisation, off unless the scene declares [numerics.collision]."""
    neighbour_skin: float = 0.5
    """Verlet skin in units of d0: the neighbour list is rebuilt once a particle moved skin/2."""
    laplacian: str = "standard"
    """The PPE's Laplacian: 'standard' (Koshizuka & Oka, 2d/(lambda n0) sum w p_ij) or 'higher_order'
    (HL, Khayyer & Gotoh 2010: pair weight 3 re/r^3); the viscous term keeps the standard one."""
    regularisation: tuple[str, ...] = ()
    """Particle regularisation after the correction, in this order: 'dynamic_stabilisation' (DS,
    Tsuruta, Khayyer & Gotoh 2013) and/or 'shifting' (Fickian shifting, Lind et al. 2012; Skillen et al. 2013)."""
    stabilisation_distance: float = 0.8
    """DS: pairs closer than this (in d0) are pushed back to it."""
    shifting_coefficient: float = 2.0
    """Shifting: A of the shift dr = -A d0 |u| dt grad C (Skillen et al. 2013 take 1-6)."""
    shifting_limit: float = 0.1
    """Shifting: the largest shift of one step, in d0."""
    pressure: Pressure = field(default_factory=Pressure)


@dataclass(frozen=True)
class Run:
    end_time: float
    """Simulated time (s)."""
    output_interval: float
    """Time between output rows and frames (s); the steps of each interval are made equal."""
    frames: bool = True
    """Write a .vtu frame at each output time."""
    frame_every: int = 1
    """Write a frame at every this many output times (with frames on): rows can be dense and frames sparse."""
    checkpoint_wall_seconds: float = 60.0
    """Wall time (s) between checkpoints: one at t = 0, then at the first output time after this much
    wall time since the last (and at a step boundary when the run is stopped by a signal)."""


@dataclass(frozen=True)
class Fishway:
    """One pool of a pool-and-weir fishway with periodic ends (seed section 3, Fig. 3).

    The pool floor is y = 0 over 0 <= x <= pool_length; the downstream weir occupies
    [pool_length - weir_thickness, pool_length] x [0, weir_height] and its image across the
    periodic cut, raised by the drop Delta = slope * pool_length, is the upstream weir.  Water fills
    the pool at rest to ``fill_depth`` (above the crest, so that it starts to flow); the discharge is
    an outcome of that volume, as in the seed.  A scene with ``[fishway]`` gets its tank, weir, water
    and periodic boundary from it and must not declare them itself.
    """

    slope: float
    """Mean slope S of the fishway (seed: 1/10 plunging, 1/15 streaming)."""
    pool_length: float
    """Crest-to-crest spacing L_p (m), also the periodic length."""
    weir_height: float
    """Crest height above the pool floor (m)."""
    weir_thickness: float
    """Streamwise thickness of a weir (m)."""
    fill_depth: float
    """Initial still-water depth above the pool floor (m).  Above the crest the water starts to flow;
    at or below it the pool stays still (a test of the periodic boundary)."""
    top: float
    """Height of the open top above the pool floor (m): fluid above it counts as escaped."""
    developed_from: float = 18.0
    """Earliest start (s) of the averaging window over which means, spreads and the regime are
    taken; the window starts later where the series settle later (MSER-5, docs/comparison.md),
    and the interFoam case writes its fields from here on (seed: developed from about 18 s)."""
    quiet_below: float = 0.0
    """Height (m) below which the streaming pool should be nearly still (seed: y < 0.4 m); 0: no check."""
    picture_times: tuple[float, ...] = ()
    """Times (s) of the velocity-vector panels (seed Figs. 4-5); empty: every 0.5 s of the developed period."""
    seed_regime: str = ""
    """The regime the seed reports for this pool ('plunging' or 'streaming'; '' for none): what the
    comparison report and the validation tests check each solver against."""
    head_section: tuple[float, ...] = ()
    """The stretch of the pool, [x_a, x_b] (m, 0 < x_a < x_b < pool_length - weir_thickness), whose
    time-mean surface gives the head over the crest h = eta - weir_height of the weir coefficient
    q / (sqrt(g) h^1.5); empty: 0.65-0.75 pool_length (``mps._fishway.HEAD_SECTION``)."""

    @property
    def drop(self) -> float:
        return self.slope * self.pool_length

    @property
    def crest_x(self) -> float:
        return self.pool_length

    @property
    def mid_pool_x(self) -> float:
        return 0.5 * (self.pool_length - self.weir_thickness)


@dataclass(frozen=True)
class PressureSensor:
    """A wall pressure transducer: its reading is the mean pressure over its circular face (a
    chord-weighted average along the face in 2D) of the particles' pressure interpolated there."""

    name: str
    """Column name of the reading (Pa) in series.csv, e.g. 'p1'."""
    position: tuple[float, float]
    """Centre of the face, on the wall surface (m)."""
    normal: tuple[float, float]
    """Unit normal of the face, into the water."""
    diameter: float
    """Diameter of the sensing face (m)."""


@dataclass(frozen=True)
class SceneInfo:
    name: str
    """The scene's name, shown in the reports and pictures."""
    description: str = ""
    """One line on what the scene is."""
    diagnostics: str = "none"
    """Scene-specific diagnostics written to series.csv ('none', 'dam_break', 'still_tank')."""


@dataclass(frozen=True)
class Scene:
    scene: SceneInfo
    geometry: Geometry
    run: Run
    fluid: Fluid = field(default_factory=Fluid)
    effects: Effects = field(default_factory=Effects)
    numerics: Numerics = field(default_factory=Numerics)
    fishway: Fishway | None = None
    """A pool-and-weir fishway pool; its geometry and periodic boundary are derived from it."""
    pressure_sensors: tuple[PressureSensor, ...] = ()
    """Wall pressure sensors read at every output time (``[[pressure_sensors]]``)."""

    @property
    def name(self) -> str:
        return self.scene.name


# ---------------------------------------------------------------------------------------------
# Generic TOML tree -> dataclass conversion with key-naming errors.


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(value: Any, tp: Any, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union or origin is types.UnionType:
        non_none = [a for a in args if a is not type(None)]
        return _convert(value, non_none[0], key)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise SceneError(f"{key}: expected a table, got {value!r}")
        return _build(tp, value, key)
    if origin is tuple:
        if not isinstance(value, list):
            raise SceneError(f"{key}: expected an array, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise SceneError(f"{key}: expected {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise SceneError(f"{key}: must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{key}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise SceneError(f"{key}: expected a string, got {value!r}")
        return value
    raise SceneError(f"{key}: unsupported type {_type_name(tp)}")  # pragma: no cover


def _build(cls: type, table: dict, prefix: str) -> Any:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for k in table:
        if k not in fields:
            where = f"{prefix}.{k}" if prefix else k
            raise SceneError(f"{where}: unknown key (allowed: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        if name in table:
            kwargs[name] = _convert(table[name], hints[name], key)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            tp = hints[name]
            # An effect table with no keys (e.g. [effects.viscosity]) is declared by presence.
            raise SceneError(f"{key}: missing (required, {_type_name(tp)})")
    return cls(**kwargs)


# ---------------------------------------------------------------------------------------------
# Overrides: --set section.key=value


def _parse_value(text: str) -> Any:
    """Parse a command-line value as a TOML value; bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(tree: dict, assignment: str) -> None:
    """Apply ``section.key=value`` (array elements by index: ``geometry.fluid.0.x=[0, 1]``);
    ``effects.NAME=false`` removes a declared effect (``effects.turbulence=false``: laminar)."""
    if "=" not in assignment:
        raise SceneError(f"--set {assignment}: expected section.key=value")
    path, text = assignment.split("=", 1)
    parts = [p for p in path.strip().split(".") if p]
    if not parts:
        raise SceneError(f"--set {assignment}: empty key")
    node: Any = tree
    for i, part in enumerate(parts[:-1]):
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SceneError(f"--set {path}: {where} is not an index of a {len(node)}-element array")
            node = node[int(part)]
        elif isinstance(node, dict):
            node = node.setdefault(part, {})
        else:
            raise SceneError(f"--set {path}: {where} is a value, not a table")
    last = parts[-1]
    value = _parse_value(text.strip())
    if len(parts) == 2 and parts[0] == "effects" and value is False:  # effects.NAME=false: not declared
        node.pop(last, None)
        return
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise SceneError(f"--set {path}: {last} is not an index of a {len(node)}-element array")
        node[int(last)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise SceneError(f"--set {path}: {'.'.join(parts[:-1])} is a value, not a table")


# ---------------------------------------------------------------------------------------------
# Physical checks.


def _positive(value: float, key: str) -> None:
    if not value > 0:
        raise SceneError(f"{key}: must be > 0, got {value!r}")


def check_scene(s: Scene) -> None:
    g = s.geometry
    _positive(g.d0, "geometry.d0")
    _positive(g.tank.length, "geometry.tank.length")
    _positive(g.tank.height, "geometry.tank.height")
    if g.wall_layers < 1:
        raise SceneError(f"geometry.wall_layers: must be >= 1, got {g.wall_layers}")
    if not g.fluid:
        raise SceneError("geometry.fluid: at least one fluid region is required")
    tank_box = Rectangle((0.0, g.tank.length), (0.0, g.tank.height))
    for i, r in enumerate(g.fluid):
        r.check(f"geometry.fluid[{i}]")
        if not tank_box.contains(r, tol=1e-9 * g.tank.length):
            raise SceneError(
                f"geometry.fluid[{i}]: water outside the tank (x {list(r.x)}, y {list(r.y)} "
                f"not within x [0, {g.tank.length}], y [0, {g.tank.height}])"
            )
    for i, r in enumerate(g.solid):
        r.check(f"geometry.solid[{i}]")
        if not (r.x[0] < g.tank.length and r.x[1] > 0.0 and r.y[0] < g.tank.height and r.y[1] > 0.0):
            raise SceneError(
                f"geometry.solid[{i}]: outside the tank (x {list(r.x)}, y {list(r.y)} do not overlap "
                f"x [0, {g.tank.length}], y [0, {g.tank.height}])"
            )
    if 4 * g.d0 > min(g.tank.length, g.tank.height):
        raise SceneError(f"geometry.d0: {g.d0} m is too coarse for a tank {g.tank.length} x {g.tank.height} m")
    _positive(s.fluid.density, "fluid.density")
    if s.fluid.kinematic_viscosity < 0:
        raise SceneError(f"fluid.kinematic_viscosity: must be >= 0, got {s.fluid.kinematic_viscosity}")
    n = s.numerics
    if not n.re_number_density > 1.0:
        raise SceneError(f"numerics.re_number_density: must be > 1 (re > d0), got {n.re_number_density}")
    if not n.re_laplacian > 1.0:
        raise SceneError(f"numerics.re_laplacian: must be > 1 (re > d0), got {n.re_laplacian}")
    if not 0.0 < n.beta < 1.0:
        raise SceneError(f"numerics.beta: must be in (0, 1), got {n.beta}")
    if not 0.0 < n.surface_count_ratio < 1.0:
        raise SceneError(f"numerics.surface_count_ratio: must be in (0, 1), got {n.surface_count_ratio}")
    if not 0.0 < n.courant <= 1.0:
        raise SceneError(f"numerics.courant: must be in (0, 1], got {n.courant}")
    _positive(n.dt_max, "numerics.dt_max")
    if not 0.0 < n.source_relaxation <= 1.0:
        raise SceneError(f"numerics.source_relaxation: must be in (0, 1], got {n.source_relaxation}")
    if not 0.0 < n.divergence_relaxation <= 1.0:
        raise SceneError(f"numerics.divergence_relaxation: must be in (0, 1], got {n.divergence_relaxation}")
    if n.compressibility < 0:
        raise SceneError(f"numerics.compressibility: must be >= 0, got {n.compressibility}")
    if n.collision is not None:
        if not 0.0 < n.collision.distance < 1.0:
            raise SceneError(f"numerics.collision.distance: must be in (0, 1) d0, got {n.collision.distance}")
        wall = n.collision.wall_distance
        if wall is not None and not 0.0 < wall < 1.0:
            raise SceneError(f"numerics.collision.wall_distance: must be in (0, 1) d0, got {wall}")
        if not 0.0 <= n.collision.restitution <= 1.0:
            raise SceneError(f"numerics.collision.restitution: must be in [0, 1], got {n.collision.restitution}")
    if not 0.0 < n.neighbour_skin <= 2.0:
        raise SceneError(f"numerics.neighbour_skin: must be in (0, 2], got {n.neighbour_skin}")
    if not 0.0 < n.stabilisation_distance < 1.0:
        raise SceneError(f"numerics.stabilisation_distance: must be in (0, 1) d0, got {n.stabilisation_distance}")
    _positive(n.shifting_coefficient, "numerics.shifting_coefficient")
    if not 0.0 < n.shifting_limit <= 0.5:
        raise SceneError(f"numerics.shifting_limit: must be in (0, 0.5] d0, got {n.shifting_limit}")
    if len(set(n.regularisation)) != len(n.regularisation):
        raise SceneError(f"numerics.regularisation: an option named twice in {list(n.regularisation)}")
    p = n.pressure
    if not 0.0 < p.rtol < 1.0:
        raise SceneError(f"numerics.pressure.rtol: must be in (0, 1), got {p.rtol}")
    if p.max_iterations < 1:
        raise SceneError(f"numerics.pressure.max_iterations: must be >= 1, got {p.max_iterations}")
    if p.on_failure not in ("stop", "warn"):
        raise SceneError(f"numerics.pressure.on_failure: must be 'stop' or 'warn', got {p.on_failure!r}")
    r = s.run
    _positive(r.end_time, "run.end_time")
    _positive(r.output_interval, "run.output_interval")
    if r.output_interval > r.end_time:
        raise SceneError(f"run.output_interval: {r.output_interval} s is longer than run.end_time {r.end_time} s")
    _positive(r.checkpoint_wall_seconds, "run.checkpoint_wall_seconds")
    if r.frame_every < 1:
        raise SceneError(f"run.frame_every: must be >= 1, got {r.frame_every}")
    names = [ps.name for ps in s.pressure_sensors]
    for i, ps in enumerate(s.pressure_sensors):
        key = f"pressure_sensors[{i}]"
        if not ps.name.isidentifier() or names.count(ps.name) > 1:
            raise SceneError(f"{key}.name: {ps.name!r} must be a unique identifier (a series.csv column)")
        _positive(ps.diameter, f"{key}.diameter")
        if abs(math.hypot(*ps.normal) - 1.0) > 1e-6:
            raise SceneError(f"{key}.normal: must be a unit vector, got {list(ps.normal)}")
    if s.scene.diagnostics == "fishway" and s.fishway is None:
        raise SceneError("scene.diagnostics: 'fishway' needs a [fishway] table")
    if s.effects.gravity is not None and not all(map(math.isfinite, s.effects.gravity.acceleration)):
        raise SceneError("effects.gravity.acceleration: must be finite")
    tu = s.effects.turbulence
    if tu is not None and tu.model not in TURBULENCE_MODELS:
        raise SceneError(f"effects.turbulence.model: {tu.model!r} is not one of {', '.join(TURBULENCE_MODELS)}")
    if tu is not None and (not tu.solvers or any(v not in SOLVERS for v in tu.solvers)
                           or len(set(tu.solvers)) != len(tu.solvers)):
        raise SceneError(f"effects.turbulence.solvers: must name one or both of {', '.join(SOLVERS)}, got "
                         f"{list(tu.solvers)}")
    if tu is not None and not 0.0 < tu.smagorinsky <= 1.0:
        raise SceneError(f"effects.turbulence.smagorinsky: must be in (0, 1], got {tu.smagorinsky}")
    if tu is not None and not tu.filter_width > 0:
        raise SceneError(f"effects.turbulence.filter_width: must be > 0 (units of d0), got {tu.filter_width}")
    reach = max(s.numerics.re_number_density, s.numerics.re_laplacian)  # the neighbour list's radius
    if tu is not None and not (tu.strain_filter == 0.0 or 1.0 < tu.strain_filter <= reach):
        raise SceneError(f"effects.turbulence.strain_filter: must be 0 (off) or in (1, {reach:g}] (units of d0: "
                         f"within the largest kernel radius), got {tu.strain_filter}")
    if tu is not None and tu.strain_filter and tu.model != "k_epsilon":
        raise SceneError(f"effects.turbulence.strain_filter: belongs to the k_epsilon model, not {tu.model!r}")
    # The k-epsilon closure's choices: one of its registered names, or unset.
    for key, allowed in (("wall_stress", WALL_STRESSES), ("strain_gradient", STRAIN_GRADIENTS),
                         ("wall_production", WALL_PRODUCTIONS)):
        value = getattr(tu, key) if tu is not None else None
        if value is not None and value not in allowed:
            raise SceneError(f"effects.turbulence.{key}: must be one of {', '.join(allowed)}, got {value!r}")
        if value is not None and tu.model != "k_epsilon":
            raise SceneError(f"effects.turbulence.{key}: belongs to the k_epsilon model, not {tu.model!r}")
    pe = s.effects.periodic
    if pe is None and not g.tank.side_walls:
        raise SceneError("geometry.tank.side_walls: false needs a periodic boundary ([effects.periodic])")
    if pe is not None:
        _positive(pe.length, "effects.periodic.length")
        if pe.length < 2 * n.re_laplacian * g.d0:
            raise SceneError("effects.periodic.length: shorter than two Laplacian radii")


_FISHWAY_DERIVED = (("geometry", "tank"), ("geometry", "fluid"), ("geometry", "solid"), ("effects", "periodic"))


def expand_fishway(tree: dict) -> dict:
    """A tree with ``[fishway]`` gets the tank, weir, water and periodic boundary derived from it.

    Fishway keys are checked first (one line naming the key); a scene that also declares one of the
    derived tables is refused, since the two could disagree.
    """
    if "fishway" not in tree:
        return tree
    fw = _build(Fishway, tree["fishway"], "fishway") if isinstance(tree["fishway"], dict) else None
    if fw is None:
        raise SceneError(f"fishway: expected a table, got {tree['fishway']!r}")
    for sec, key in _FISHWAY_DERIVED:
        if key in tree.get(sec, {}):
            raise SceneError(f"{sec}.{key}: derived from [fishway]; remove it from the scene")
    for name in ("slope", "pool_length", "weir_height", "weir_thickness", "fill_depth", "top"):
        _positive(getattr(fw, name), f"fishway.{name}")
    if fw.weir_thickness >= 0.5 * fw.pool_length:
        raise SceneError(f"fishway.weir_thickness: {fw.weir_thickness} m leaves no pool in {fw.pool_length} m")
    if fw.top <= fw.fill_depth + fw.drop:
        raise SceneError(f"fishway.top: {fw.top} m must be above fill_depth + drop ({fw.fill_depth + fw.drop:g} m)")
    if fw.seed_regime not in ("", "plunging", "streaming"):
        raise SceneError(f"fishway.seed_regime: {fw.seed_regime!r} is not 'plunging', 'streaming' or ''")
    if fw.developed_from < 0 or fw.quiet_below < 0:
        raise SceneError("fishway.developed_from and fishway.quiet_below: must be >= 0")
    if fw.head_section:
        hs = fw.head_section
        if len(hs) != 2 or not 0.0 < hs[0] < hs[1] < fw.pool_length - fw.weir_thickness:
            raise SceneError(f"fishway.head_section: {list(hs)} must be [x_a, x_b] with 0 < x_a < x_b < "
                             f"pool_length - weir_thickness = {fw.pool_length - fw.weir_thickness:g} m")
    geometry = tree.get("geometry", {})
    d0 = geometry.get("d0")
    if isinstance(d0, (int, float)) and d0 > 0:
        steps = fw.drop / d0
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise SceneError(
                f"fishway.slope: the drop slope * pool_length = {fw.drop:g} m must be a whole number (>= 1) of "
                f"d0 = {d0} m, so that the periodic images of wall particles sit on the lattice"
            )
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in tree.items()}
    L, tw = fw.pool_length, fw.weir_thickness
    out["geometry"] = dict(geometry) | {
        "tank": {"length": L, "height": fw.top, "side_walls": False},
        "solid": [{"x": [L - tw, L], "y": [0.0, fw.weir_height]}],
        "fluid": [{"x": [0.0, L], "y": [0.0, fw.fill_depth]}],
    }
    out["effects"] = dict(tree.get("effects", {})) | {"periodic": {"x0": 0.0, "length": L, "drop": fw.drop}}
    return out


def scene_file_tree(s: Scene) -> dict:
    """The tree a run writes as scene.toml: what the scene file says (derived tables left out)."""
    tree = scene_to_tree(s)
    if s.fishway is not None:
        for sec, key in _FISHWAY_DERIVED:
            tree.get(sec, {}).pop(key, None)
    return tree


def scene_from_tree(tree: dict, source: str = "<scene>") -> Scene:
    """Build and check a :class:`Scene` from a parsed TOML tree."""
    try:
        tree = expand_fishway(tree)
        s = _build(Scene, tree, "")
    except SceneError as e:
        raise SceneError(f"{source}: {e}") from None
    try:
        check_scene(s)
    except SceneError as e:
        raise SceneError(f"{source}: {e}") from None
    return s


def read_scene_tree(path: str | Path) -> dict:
    path = Path(path)
    try:
        text = read_text(path, "a scene file")
    except RunFileError as e:
        raise SceneError(str(e)) from None
    if "\x00" in text:
        raise SceneError(f"{path}: not a scene file (binary data)")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML ({e})") from None


def load_scene(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Scene:
    """Load a scene TOML file and apply ``section.key=value`` overrides."""
    tree = read_scene_tree(path)
    for o in overrides:
        try:
            apply_override(tree, o)
        except SceneError as e:
            raise SceneError(f"{path}: {e}") from None
    return scene_from_tree(tree, str(path))


def scene_to_tree(s: Any) -> Any:
    """The TOML tree of a scene (dataclasses -> dicts, tuples -> lists, None omitted)."""
    if dataclasses.is_dataclass(s):
        out = {}
        for f in dataclasses.fields(s):
            v = getattr(s, f.name)
            if v is None:
                continue
            out[f.name] = scene_to_tree(v)
        return out
    if isinstance(s, tuple):
        return [scene_to_tree(v) for v in s]
    return s


def dump_toml(tree: dict) -> str:
    """A scene tree as TOML text (tomli-w), which ``tomllib`` reads back as the same tree."""
    return tomli_w.dumps(tree)
