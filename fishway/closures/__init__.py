"""Turbulence closures, one module each: its name, source and constants, and what the interFoam
reference is told.  A new closure is one module here plus one line below; the MPS solver's
discretisation of one is registered under the same name in ``mps.closures``."""

from . import k_epsilon, k_omega_sst, realizable_k_epsilon, rng_k_epsilon, smagorinsky
from ._closure import Closure, InterFoamModel, ras, registry

CLOSURES = registry(
    smagorinsky.CLOSURE,
    k_omega_sst.CLOSURE,
    k_epsilon.CLOSURE,
    realizable_k_epsilon.CLOSURE,
    rng_k_epsilon.CLOSURE,
)
"""The closures by the scene's effects.turbulence.model."""

__all__ = ["CLOSURES", "Closure", "InterFoamModel", "k_epsilon", "k_omega_sst", "ras", "realizable_k_epsilon",
           "registry", "rng_k_epsilon", "smagorinsky"]
