"""The MPS solver's turbulence closures, one module each, registered under the name of their
definition in ``fishway.closures`` (constants, source, what interFoam is told)."""

from .k_epsilon import KEpsilon
from .smagorinsky import Smagorinsky

TURBULENCE_CLOSURES = {
    "smagorinsky": Smagorinsky,
    "k_epsilon": KEpsilon,
}
"""The MPS closures by the scene's effects.turbulence.model."""

__all__ = ["TURBULENCE_CLOSURES", "KEpsilon", "Smagorinsky"]
