"""The k-epsilon closure in MPS (``fishway.closures.k_epsilon``): k and epsilon carried by the
particles, advanced in one neighbour sweep with the stress of the step's nu_t."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fishway.closures import k_epsilon as model

from .. import kernels as K
from ._eddy_stress import EddyStress

if TYPE_CHECKING:  # pragma: no cover
    from .._simulation import Simulation


class KEpsilon(EddyStress):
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
    C_MU, C1, C2, SIGMA_K, SIGMA_EPS = model.C_MU, model.C1, model.C2, model.SIGMA_K, model.SIGMA_EPS
    KAPPA, E_LOG, Y_PLUS_LAM = model.KAPPA, model.E_LOG, model.Y_PLUS_LAM
    K_INITIAL, EPS_INITIAL = model.K_INITIAL, model.EPS_INITIAL
    """The model's constants, wall-function values and seed k, epsilon (``fishway.closures.k_epsilon``)."""
    K_MIN, EPS_MIN = 1.0e-10, 1.0e-12
    """Floors (OpenFOAM bounds k and epsilon likewise); nu_t stays finite."""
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
        self._model = (self.nu, self.C_MU, self.C1, self.C2, self.SIGMA_K, self.SIGMA_EPS, self.KAPPA, self.K_MIN,
                       self.EPS_MIN, self.E_LOG, self.Y_PLUS_LAM)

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
            K.shepard_velocity(sim.pos, sim.vel, sim.neighbours.arrays, n, sim.n_solve, self.strain_filter,
                               self._smoothed)
            vel = self._smoothed
        k_new, eps_new = self._next
        # One sweep: k and eps advanced, and the stress of the step's nu_t (OpenFOAM's order: the
        # momentum takes the nut of the last turbulence correct) added to acc.
        K.k_epsilon_advance(
            sim.pos, vel, sim.neighbours.arrays, n, sim.n_solve,
            (self.re_nd, self.grad_coeff, self.re_lap, self.lap_coeff, self.n0_nd),
            self._model,
            (_STRAIN_MODES[self.strain_gradient], self.wall_production == "wall_function",
             self.wall_stress == "wall_function", self.WALL_LAYER * self.d0, 0.5 * self.d0, sim.step_dt),
            (self.k, self.eps, self.nu_t),
            (k_new, eps_new, self._strain2, self._wall_dist),
            (sim.vel, self.molecular_nu, acc),
        )
        self._next = (self.k, self.eps)
        self.k, self.eps = k_new, eps_new
        np.multiply(self.k, self.k, out=self.nu_t)
        self.nu_t *= self.C_MU
        self.nu_t /= self.eps


_STRAIN_MODES = {"mps": K.STRAIN_MPS, "corrected": K.STRAIN_CORRECTED, "corrected_fluid": K.STRAIN_CORRECTED_FLUID}
"""The scene's effects.turbulence.strain_gradient by the kernel's gradient_mode."""
