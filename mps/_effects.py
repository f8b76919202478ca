"""Physical effects a scene can declare, each an object the step calls.

A scene names its effects under ``[effects]``; only those are built, so an undeclared effect has no
object, no array and no kernel call (DEVELOPERS.md: simulate only the effects a scene calls for).
Acceleration effects act in the predict stage (seed eq. (8)); boundary effects change the
neighbour search and move particles across a periodic cut.  Every effect meets :class:`Effect`:
the step calls its named hooks, and what an effect takes part in beyond its stage it declares
(``needs_neighbours``, ``limits_dt``, ``has_state``, ``absorbs_viscosity``), read once when the
step is assembled; nothing is probed for.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

import numpy as np

from . import kernels as K

if TYPE_CHECKING:  # pragma: no cover
    from ._simulation import Simulation


@runtime_checkable
class Effect(Protocol):
    """The hooks the step calls on an effect."""

    name: ClassVar[str]
    stage: ClassVar[str]
    """'predict' (an acceleration, seed eq. (8)) or 'boundary' (moves particles and images)."""
    needs_neighbours: ClassVar[bool]
    """Its acceleration reads the neighbour list (refreshed before the predict stage)."""
    limits_dt: ClassVar[bool]
    """Its ``dt_limit`` bounds the time step."""
    has_state: ClassVar[bool]
    """It carries per-particle arrays: ``state`` / ``load_state`` (checkpoints), ``frame_fields`` (frames)."""
    absorbs_viscosity: ClassVar[bool]
    """``fold_viscosity`` sums the molecular viscosity into its own stress sweep."""

    def describe(self) -> str: ...

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None: ...

    def wrap(self, pos: np.ndarray, n_fluid: int, passes: np.ndarray) -> np.ndarray | None: ...

    def dt_limit(self) -> float: ...

    def state(self) -> dict: ...

    def load_state(self, arrays: dict) -> None: ...

    def frame_fields(self) -> dict: ...

    def fold_viscosity(self, nu: float) -> None: ...


class BaseEffect:
    """Every hook of :class:`Effect` with the answer of an effect that takes no part in it."""

    stage: ClassVar[str] = "predict"
    needs_neighbours: ClassVar[bool] = False
    limits_dt: ClassVar[bool] = False
    has_state: ClassVar[bool] = False
    absorbs_viscosity: ClassVar[bool] = False

    def describe(self) -> str:
        return self.name

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        raise NotImplementedError(f"{self.name} is not an acceleration")

    def wrap(self, pos: np.ndarray, n_fluid: int, passes: np.ndarray) -> np.ndarray | None:
        return None

    def dt_limit(self) -> float:
        return math.inf

    def state(self) -> dict:
        return {}

    def load_state(self, arrays: dict) -> None:
        pass

    def frame_fields(self) -> dict:
        return {}

    def fold_viscosity(self, nu: float) -> None:
        raise NotImplementedError(f"{self.name} has no stress sweep to take the viscosity into")


class Gravity(BaseEffect):
    """F = g on every fluid particle (seed eq. (8))."""

    name = "gravity"

    def __init__(self, scene, consts):
        self.g = np.array(scene.effects.gravity.acceleration, float)

    def describe(self) -> str:
        return f"gravity g = ({self.g[0]:g}, {self.g[1]:g}) m/s^2"

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        acc += self.g


class Viscosity(BaseEffect):
    """nu <lap u> (seed eqs. (6)-(7)), re of the Laplacian, neighbours fluid and wall (u_wall = 0)."""

    name = "viscosity"
    needs_neighbours = True

    def __init__(self, scene, consts):
        self.nu = scene.fluid.kinematic_viscosity
        self.coeff = 2 * 2 * self.nu / (consts.n0_lap * consts.lambda_lap)
        self.re = consts.re_lap

    def describe(self) -> str:
        return f"viscosity nu = {self.nu:g} m^2/s (Laplacian model, re = {self.re:.4g} m)"

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        images, start, nbr, img = sim.neighbours.arrays
        K.viscous_acceleration(
            sim.pos, sim.vel, images, start, nbr, img, sim.n_fluid, sim.n_solve, self.re, self.coeff, acc
        )


class _EddyStress(BaseEffect):
    """What both MPS closures share: div((nu + nu_t) grad u) in one sweep
    (``K.eddy_viscous_acceleration``).  Where the scene declares viscosity too, the Simulation
    folds its molecular nu into that sweep (``fold_viscosity``) instead of running the viscosity
    kernel as well: the same sum, one neighbour loop fewer per step."""

    molecular_nu = 0.0
    absorbs_viscosity = True
    needs_neighbours = True

    def fold_viscosity(self, nu: float) -> None:
        self.molecular_nu = float(nu)

    def _folded(self) -> str:
        return f"; viscosity nu = {self.molecular_nu:g} m^2/s in the same stress sweep" if self.molecular_nu else ""


class Turbulence(_EddyStress):
    """Smagorinsky sub-particle-scale stress (Gotoh, Shibahara & Sakai 2001): nu_t = (Cs Delta)^2 |S|
    per fluid particle from the MPS velocity gradient (re of the number density), then
    div(nu_t grad u) with the Laplacian model (re of the Laplacian)."""

    name = "turbulence"

    def __init__(self, scene, consts):
        self.cs = scene.effects.turbulence.smagorinsky
        self.width = scene.effects.turbulence.filter_width
        self.cs_delta2 = (self.cs * self.width * consts.d0) ** 2
        self.grad_coeff = consts.dim / consts.n0_nd
        self.coeff = 2 * consts.dim / (consts.n0_lap * consts.lambda_lap)
        self.re_nd, self.re_lap = consts.re_nd, consts.re_lap
        self.nu_t = None

    def describe(self) -> str:
        return (f"turbulence: Smagorinsky nu_t = (Cs Delta)^2 |S|, Cs = {self.cs:g}, Delta = {self.width:g} d0"
                + self._folded())

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        if self.nu_t is None or len(self.nu_t) != sim.n_fluid:
            self.nu_t = np.zeros(sim.n_fluid)
        K.eddy_viscosity(sim.pos, sim.vel, *sim.neighbours.near_arrays, sim.n_fluid, sim.n_solve, self.re_nd,
                         self.grad_coeff, self.cs_delta2, self.nu_t)
        K.eddy_viscous_acceleration(sim.pos, sim.vel, *sim.neighbours.arrays, sim.n_fluid, sim.n_solve,
                                    self.re_lap, self.coeff, self.molecular_nu, self.nu_t, self.nu_t, acc)


class KEpsilon(_EddyStress):
    """RANS standard k-epsilon closure (Launder & Spalding 1974) carried by the particles, with the
    log-law wall function for epsilon next to walls; nu_t = C_mu k^2 / eps enters the momentum
    equation as div(nu_t grad u) (the Laplacian model, as the Smagorinsky stress).  The same model,
    constants and initial k, epsilon as interFoam's kEpsilon in the reference case
    (``openfoam_cases/closures/k_epsilon``), so the two solvers run one closure.  The isotropic
    part -(2/3) grad k is left in the pressure, as interFoam does.

    State: k and epsilon per fluid particle (checkpointed).  Each predict stage applies the stress
    of the step's nu_t and advances k and epsilon with the velocity of the step's start, in one
    neighbour sweep (``K.k_epsilon_advance``)."""

    name = "turbulence"
    limits_dt = True
    has_state = True
    C_MU, C1, C2, SIGMA_K, SIGMA_EPS, KAPPA = 0.09, 1.44, 1.92, 1.0, 1.3, 0.41
    """The standard constants (OpenFOAM's kEpsilon defaults; kappa of its wall functions)."""
    K_INITIAL, EPS_INITIAL = 1.0e-4, 1.6e-5
    """m^2/s^2, m^2/s^3: the seed values of the interFoam case (eps = C_mu^0.75 k^1.5 / 0.01 m)."""
    K_MIN, EPS_MIN = 1.0e-10, 1.0e-12
    """Floors (OpenFOAM bounds k and epsilon likewise); nu_t stays finite."""
    E_LOG, Y_PLUS_LAM = 9.8, 11.53
    """The log law's E and the laminar/log switch y+ of OpenFOAM's wall functions (v1912)."""
    WALL_LAYER = 1.0
    """Fluid particles within this many d0 of the wall surface (the first row, at d0/2) take the
    wall function's epsilon."""
    DIFFUSION_SAFETY = 0.25
    """dt <= 0.25 lambda / (d nu_max): half the explicit stability limit lambda / (2 d nu) of the
    Laplacian model (its largest eigenvalue is at most twice the diagonal 2 d nu / lambda)."""

    def __init__(self, scene, consts):
        self.d0 = consts.d0
        self.dim = consts.dim
        self.nu = scene.fluid.kinematic_viscosity
        self.grad_coeff = consts.dim / consts.n0_nd
        self.lap_coeff = 2 * consts.dim / (consts.n0_lap * consts.lambda_lap)
        self.lambda_lap = consts.lambda_lap
        self.re_nd, self.re_lap = consts.re_nd, consts.re_lap
        self.strain_filter = scene.effects.turbulence.strain_filter * consts.d0  # m; 0: raw velocities
        self.k = self.eps = self.nu_t = None
        self.wall_stress = scene.effects.turbulence.wall_stress or "wall_function"
        self.strain_gradient = scene.effects.turbulence.strain_gradient or "mps"
        self.wall_production = scene.effects.turbulence.wall_production or "strain"
        self.n0_nd = consts.n0_nd

    def describe(self) -> str:
        return (f"turbulence: k-epsilon (Launder & Spalding), C_mu = {self.C_MU:g}, C1 = {self.C1:g}, "
                f"C2 = {self.C2:g}, log-law epsilon within {self.WALL_LAYER:g} d0 of walls, wall pairs' nu_t: "
                + ("the wall function's" if self.wall_stress == "wall_function" else "the particle's own")
                + (f", strain of the velocity smoothed over {self.strain_filter / self.d0:g} d0"
                   if self.strain_filter else "")
                + {"mps": "", "corrected": ", strain from the corrected (GC) velocity gradient",
                   "corrected_fluid": ", strain from the corrected (GC) velocity gradient over fluid neighbours"
                   }[self.strain_gradient]
                + (", the wall function's production in the wall layer" if self.wall_production == "wall_function"
                   else "")
                + self._folded())

    def _allocate(self, n: int) -> None:
        self.k = np.full(n, self.K_INITIAL)
        self.eps = np.full(n, self.EPS_INITIAL)
        self.nu_t = self.C_MU * self.k**2 / self.eps
        self._strain2 = np.zeros(n)
        self._wall_dist = np.zeros(n)
        self._next = (np.empty(n), np.empty(n))  # the advanced k and eps, swapped in each step
        self._smoothed = None

    def state(self) -> dict:
        """Arrays a checkpoint must keep (the particles' k and epsilon)."""
        return {} if self.k is None else {"k": self.k, "epsilon": self.eps}

    def frame_fields(self) -> dict:
        """Per fluid particle, for the .vtu frames (SI units)."""
        if self.k is None:
            return {}
        return {"turbulent_kinetic_energy": self.k, "dissipation_rate": self.eps, "eddy_viscosity": self.nu_t}

    def load_state(self, arrays: dict) -> None:
        if "k" in arrays:
            self._allocate(len(arrays["k"]))
            self.k[:] = arrays["k"]
            self.eps[:] = arrays["epsilon"]
            self.nu_t[:] = self.C_MU * self.k**2 / self.eps

    def dt_limit(self) -> float:
        nu_max = self.nu + (float(self.nu_t.max()) if self.nu_t is not None and len(self.nu_t) else 0.0)
        return self.DIFFUSION_SAFETY * self.lambda_lap / (self.dim * nu_max)

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        n = sim.n_fluid
        if self.k is None or len(self.k) != n:
            self._allocate(n)
        vel = sim.vel
        if self.strain_filter:
            if self._smoothed is None or len(self._smoothed) != len(sim.vel):
                self._smoothed = np.empty_like(sim.vel)
            K.shepard_velocity(sim.pos, sim.vel, *sim.neighbours.arrays, n, sim.n_solve, self.strain_filter,
                               self._smoothed)
            vel = self._smoothed
        k_new, eps_new = self._next
        # One sweep: k and eps advanced, and the stress of the step's nu_t (OpenFOAM's order: the
        # momentum takes the nut of the last turbulence correct) added to acc.
        K.k_epsilon_advance(sim.pos, vel, *sim.neighbours.arrays, n, sim.n_solve, self.re_nd, self.grad_coeff,
                            self.re_lap, self.lap_coeff, self.nu, self.k, self.eps, self.nu_t,
                            self.WALL_LAYER * self.d0, 0.5 * self.d0, sim.step_dt, self.C_MU, self.C1, self.C2,
                            self.SIGMA_K, self.SIGMA_EPS, self.KAPPA, self.K_MIN, self.EPS_MIN, self._strain2,
                            self._wall_dist, k_new, eps_new, _STRAIN_MODES[self.strain_gradient], self.n0_nd,
                            self.wall_production == "wall_function", self.E_LOG, self.Y_PLUS_LAM,
                            sim.vel, self.molecular_nu, self.wall_stress == "wall_function", acc)
        self._next = (self.k, self.eps)
        self.k, self.eps = k_new, eps_new
        np.multiply(self.k, self.k, out=self.nu_t)
        self.nu_t *= self.C_MU
        self.nu_t /= self.eps


_STRAIN_MODES = {"mps": K.STRAIN_MPS, "corrected": K.STRAIN_CORRECTED, "corrected_fluid": K.STRAIN_CORRECTED_FLUID}
"""The scene's effects.turbulence.strain_gradient by the kernel's gradient_mode."""

TURBULENCE_CLOSURES = {"smagorinsky": Turbulence, "k_epsilon": KEpsilon}
"""The MPS turbulence closures by the scene's effects.turbulence.model."""


def make_turbulence(scene, consts):
    """The declared closure's object; a model only the interFoam reference has is refused."""
    from fishway import SceneError

    model = scene.effects.turbulence.model
    if model not in TURBULENCE_CLOSURES:
        raise SceneError(
            f"effects.turbulence.model: {model!r} is a closure that the MPS solver does not have (the interFoam "
            f"reference runs it); MPS takes {', '.join(repr(m) for m in TURBULENCE_CLOSURES)}"
        )
    return TURBULENCE_CLOSURES[model](scene, consts)


class Periodic(BaseEffect):
    """Periodic boundary in x with translation xi = (L, -Delta) (seed eqs. (16)-(17), Fig. 1)."""

    name = "periodic"
    stage = "boundary"

    def __init__(self, scene, consts):
        pe = scene.effects.periodic
        self.x0 = pe.x0
        self.length = pe.length
        self.drop = pe.drop
        self.translation = (pe.length, -pe.drop)
        self._moved = None

    def describe(self) -> str:
        span = f"[{self.x0:g}, {self.x0 + self.length:g}] m"
        return f"periodic in x over {span}, xi = ({self.length:g}, {-self.drop:g}) m"

    def wrap(self, pos: np.ndarray, n_fluid: int, passes: np.ndarray) -> np.ndarray | None:
        """Move fluid particles that left the span to their image inside it, keeping its velocity;
        ``passes`` counts each particle's net downstream crossings (x + passes L is its unwrapped
        abscissa, which the discharge is measured from).  Returns, per fluid particle, the multiple
        of the translation it moved by (-1 left downstream, +1 upstream, 0 stayed; int8), or None
        if none moved."""
        if self._moved is None or len(self._moved) != n_fluid:
            self._moved = np.zeros(n_fluid, np.int8)
        tx, ty = self.translation
        if not K.periodic_wrap(pos, n_fluid, self.x0, self.length, tx, ty, passes, self._moved):
            return None
        return self._moved.copy()


EFFECTS = {"gravity": Gravity, "viscosity": Viscosity, "turbulence": make_turbulence, "periodic": Periodic}


def build_effects(scene, consts) -> list:
    """The effect objects of the effects a scene declares, in a fixed order."""
    return [EFFECTS[name](scene, consts) for name in scene.effects.declared() if runs_in_mps(scene, name)]


def runs_in_mps(scene, name: str) -> bool:
    """Whether a declared effect is the MPS solver's: a closure given to interFoam alone
    (``effects.turbulence.solvers``) is not."""
    return name != "turbulence" or scene.effects.turbulence_for("mps") is not None
