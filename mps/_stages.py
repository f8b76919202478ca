"""Registries of the numerical options each named stage of a step takes.

Stages of one step (Koshizuka & Oka; seed 2.(2)): predict (explicit effects, seed eqs. (8)-(9)),
detect surface (seed eq. (15)), solve pressure (PPE, seed eq. (13)), correct (seed eq. (10)).
An option is one function or class plus its ``@register`` line; the scene checker lists each
registry's names (``mps.check_mps_scene``) and the tests run over every entry
(``tests/test_registries.py``).  The pressure solvers' registry is ``mps._pressure``'s, the
effects' ``mps._effects``'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from . import kernels as K

if TYPE_CHECKING:  # pragma: no cover
    from ._simulation import Simulation


@dataclass(frozen=True)
class Option:
    """A registered option: its name, what it is (the plan's words) and ``build(sim)``, which
    returns the stage's part for that simulation."""

    name: str
    description: str
    build: Callable
    corrected: bool = False
    """A gradient that always takes the correction matrix (GC), whatever numerics.gradient_correction says."""
    repulsion: bool = False
    """A gradient with a repulsion term of its own that its ``grad(out, repulsion=False)`` leaves out
    (the stability probe's energy budget takes the two apart)."""


GRADIENTS: dict[str, Option] = {}
"""numerics.gradient: <grad p>_i = (d/n0) sum (p_j - p_hat_i) r_ij w / r^2 in its forms; build(sim) ->
grad(out, repulsion=True), which writes (n_fluid, 2) into out."""
SOURCES: dict[str, Option] = {}
"""numerics.source: the dimensionless PPE source s_i in <lap p>_i = -(rho/dt^2) s_i; build(sim) -> an
object with sweep() (the detect stage's number density, and what else the source needs, in one
neighbour sweep) and source(dt)."""
SURFACES: dict[str, Option] = {}
"""numerics.surface: which particles are free surface (p = 0); build(sim) -> the least neighbour
count within re of an interior particle (0: none asked)."""


def register(registry: dict[str, Option], name: str, description: str, **flags):
    def deco(build):
        registry[name] = Option(name, description, build, **flags)
        return build

    return deco


# ---------------------------------------------------------------------------------------------
# Pressure gradients (the correct stage).

SHELL_RADIUS = 1.5
"""r_s of the 'corrected_shell' gradient, in d0: the first neighbour shell (r = d0 and sqrt(2) d0)."""


def _standard(min_form: bool):
    def build(sim: "Simulation"):
        c, corrected = sim.consts, sim.scene.numerics.gradient_correction

        def grad(out: np.ndarray, repulsion: bool = True) -> None:
            K.pressure_gradient(sim.pos, sim.neighbours.near_arrays, sim.n_fluid, sim.n_solve, sim.p, c.re_nd,
                                c.n0_nd, min_form, corrected, out)

        return grad

    return build


register(GRADIENTS, "min_pressure",
         "p_hat_i = min(p_i, p_j within re) (Koshizuka & Oka; always repulsive)")(_standard(True))
register(GRADIENTS, "seed", "p_hat_i = p_i (seed eq. (3))")(_standard(False))


@register(GRADIENTS, "corrected_shell",
          "GC-corrected (p_j - p_i) within re, plus the min-pressure repulsion within the first shell (1.5 d0) "
          "only, where it holds a square lattice instead of shearing it; a particle at zero pressure takes its "
          "shell's interpolated pressure as the pre-stress", corrected=True, repulsion=True)
def _corrected_shell(sim: "Simulation"):
    c = sim.consts
    r_shell, n0_shell = SHELL_RADIUS * c.d0, K.lattice_constants(SHELL_RADIUS)[0]

    def grad(out: np.ndarray, repulsion: bool = True) -> None:
        K.pressure_gradient_shell(sim.pos, sim.neighbours.near_arrays, sim.n_fluid, sim.n_solve, sim.p, c.re_nd,
                                  c.n0_nd, r_shell if repulsion else 1e-12 * c.d0, n0_shell, out)

    return grad


# ---------------------------------------------------------------------------------------------
# PPE sources (the detect-surface and solve-pressure stages).


@register(SOURCES, "density", "s = gamma (n* - n0)/n0 (seed eq. (13); gamma = source_relaxation)")
class DensitySource:
    def __init__(self, sim: "Simulation"):
        self.sim = sim
        self.gamma = sim.scene.numerics.source_relaxation

    def parameters(self) -> str:
        return f"gamma = {self.gamma:g}"

    def sweep(self) -> None:
        sim = self.sim
        K.number_density(sim.pos, sim.neighbours.near_arrays, sim.n_solve, sim.consts.re_nd, sim.n)

    def source(self, dt: float) -> np.ndarray:
        n0 = self.sim.consts.n0_nd
        return self.gamma * (self.sim.n[: self.sim.n_solve] - n0) / n0


@register(SOURCES, "mixed", "s = gamma (n* - n0)/n0 - w dt <div u*> (Tanaka & Masunaga 2010; Lee et al. 2011; "
          "w = divergence_relaxation)")
class MixedSource(DensitySource):
    def __init__(self, sim: "Simulation"):
        super().__init__(sim)
        self.weight = sim.scene.numerics.divergence_relaxation
        self.divergence = np.empty(sim.n_solve)

    def parameters(self) -> str:
        return f"gamma = {self.gamma:g}, w = {self.weight:g}"

    def sweep(self) -> None:
        """The number density and the velocity divergence at r* in one sweep of the neighbours."""
        sim = self.sim
        K.number_density_divergence(sim.pos, sim.vel, sim.neighbours.near_arrays, sim.n_solve, sim.n_solve,
                                    sim.consts.re_nd, sim.grad_coeff, sim.n, self.divergence)

    def source(self, dt: float) -> np.ndarray:
        s = super().source(dt)
        s -= self.weight * dt * self.divergence  # positions and velocities unchanged since the sweep
        return s


# ---------------------------------------------------------------------------------------------
# Free-surface detection (the detect-surface stage).


@register(SURFACES, "density", "n* < beta n0 (seed eq. (15))")
def _density_surface(sim: "Simulation") -> int:
    return 0


@register(SURFACES, "density_and_count", "n* < beta n0, or fewer neighbours within re than surface_count_ratio of "
          "a full lattice's")
def _density_and_count_surface(sim: "Simulation") -> int:
    return int(math.ceil(sim.scene.numerics.surface_count_ratio * sim.consts.count0))
