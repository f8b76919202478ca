"""The Smagorinsky closure in MPS (``fishway.closures.smagorinsky``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import kernels as K
from ._eddy_stress import EddyStress

if TYPE_CHECKING:  # pragma: no cover
    from .._simulation import Simulation


class Smagorinsky(EddyStress):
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
        K.eddy_viscosity(sim.pos, sim.vel, sim.neighbours.near_arrays, sim.n_fluid, sim.n_solve, self.re_nd,
                         self.grad_coeff, self.cs_delta2, self.nu_t)
        K.eddy_viscous_acceleration(sim.pos, sim.vel, sim.neighbours.arrays, sim.n_fluid, sim.n_solve,
                                    self.re_lap, self.coeff, self.molecular_nu, self.nu_t, self.nu_t, acc)
