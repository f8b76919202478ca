"""Physical effects a scene can declare, each an object the step calls.

A scene names its effects under ``[effects]``; only those are built, so an undeclared effect has no
object, no array and no kernel call (DEVELOPERS.md: simulate only the effects a scene calls for).
Acceleration effects act in the predict stage (seed eq. (8)); boundary effects change the
neighbour search and move particles across a periodic cut.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _kernels as K

if TYPE_CHECKING:  # pragma: no cover
    from ._simulation import Simulation


class Gravity:
    """F = g on every fluid particle (seed eq. (8))."""

    name = "gravity"
    stage = "predict"

    def __init__(self, scene, consts):
        self.g = np.array(scene.effects.gravity.acceleration, float)

    def describe(self) -> str:
        return f"gravity g = ({self.g[0]:g}, {self.g[1]:g}) m/s^2"

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        acc += self.g


class Viscosity:
    """nu <lap u> (seed eqs. (6)-(7)), re of the Laplacian, neighbours fluid and wall (u_wall = 0)."""

    name = "viscosity"
    stage = "predict"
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


class Turbulence:
    """Smagorinsky sub-particle-scale stress (Gotoh, Shibahara & Sakai 2001): nu_t = (Cs Delta)^2 |S|
    per fluid particle from the MPS velocity gradient (re of the number density), then
    div(nu_t grad u) with the Laplacian model (re of the Laplacian)."""

    name = "turbulence"
    stage = "predict"
    needs_neighbours = True

    def __init__(self, scene, consts):
        from ._scene import SceneError

        if scene.effects.turbulence.model != "smagorinsky":
            raise SceneError(
                f"effects.turbulence.model: {scene.effects.turbulence.model!r} is a RANS closure that the MPS "
                "solver does not have (the interFoam reference runs it); MPS takes 'smagorinsky'"
            )
        self.cs = scene.effects.turbulence.smagorinsky
        self.width = scene.effects.turbulence.filter_width
        self.cs_delta2 = (self.cs * self.width * consts.d0) ** 2
        self.grad_coeff = consts.dim / consts.n0_nd
        self.coeff = 2 * consts.dim / (consts.n0_lap * consts.lambda_lap)
        self.re_nd, self.re_lap = consts.re_nd, consts.re_lap
        self.nu_t = None

    def describe(self) -> str:
        return f"turbulence: Smagorinsky nu_t = (Cs Delta)^2 |S|, Cs = {self.cs:g}, Delta = {self.width:g} d0"

    def accelerate(self, sim: "Simulation", acc: np.ndarray) -> None:
        if self.nu_t is None or len(self.nu_t) != sim.n_fluid:
            self.nu_t = np.zeros(sim.n_fluid)
        K.eddy_viscosity(sim.pos, sim.vel, *sim.neighbours.near_arrays, sim.n_fluid, sim.n_solve, self.re_nd,
                         self.grad_coeff, self.cs_delta2, self.nu_t)
        K.eddy_viscous_acceleration(sim.pos, sim.vel, *sim.neighbours.arrays, sim.n_fluid, sim.n_solve,
                                    self.re_lap, self.coeff, self.nu_t, acc)


class Periodic:
    """Periodic boundary in x with translation xi = (L, -Delta) (seed eqs. (16)-(17), Fig. 1)."""

    name = "periodic"
    stage = "boundary"

    def __init__(self, scene, consts):
        pe = scene.effects.periodic
        self.x0 = pe.x0
        self.length = pe.length
        self.drop = pe.drop
        self.translation = (pe.length, -pe.drop)

    def describe(self) -> str:
        span = f"[{self.x0:g}, {self.x0 + self.length:g}] m"
        return f"periodic in x over {span}, xi = ({self.length:g}, {-self.drop:g}) m"

    def wrap(self, pos: np.ndarray, n_fluid: int, passes: np.ndarray) -> int:
        """Move fluid particles that left the span to their image inside it, keeping its velocity;
        ``passes`` counts each particle's net downstream crossings (x + passes L is its unwrapped
        abscissa, which the discharge is measured from).  Returns how many moved."""
        x = pos[:n_fluid, 0]
        out_hi = x >= self.x0 + self.length
        out_lo = x < self.x0
        if not (out_hi.any() or out_lo.any()):
            return 0
        pos[:n_fluid][out_hi] -= self.translation
        pos[:n_fluid][out_lo] += self.translation
        passes[out_hi] += 1
        passes[out_lo] -= 1
        return int(out_hi.sum() + out_lo.sum())


EFFECTS = {"gravity": Gravity, "viscosity": Viscosity, "turbulence": Turbulence, "periodic": Periodic}


def build_effects(scene, consts) -> list:
    """The effect objects of the effects a scene declares, in a fixed order."""
    return [EFFECTS[name](scene, consts) for name in scene.effects.declared()]
