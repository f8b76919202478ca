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

from typing import TYPE_CHECKING

import numpy as np

from . import kernels as K
from ._effect import BaseEffect, Effect
from .closures import TURBULENCE_CLOSURES

if TYPE_CHECKING:  # pragma: no cover
    from ._simulation import Simulation

__all__ = ["EFFECTS", "TURBULENCE_CLOSURES", "BaseEffect", "Effect", "build_effects", "runs_in_mps"]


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
        K.viscous_acceleration(sim.pos, sim.vel, sim.neighbours.arrays, sim.n_fluid, sim.n_solve, self.re, self.coeff,
                               acc)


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
