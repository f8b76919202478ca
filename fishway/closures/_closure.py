"""What a turbulence closure is, for both solvers: its name in a scene, its source, and what the
interFoam reference is told (turbulenceProperties, its fields, the transported ones)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class InterFoamModel:
    """What interFoam is told: ``properties(turbulence, d0, dx)`` gives constant/turbulenceProperties
    (``turbulence``: the scene's effects.turbulence; d0 the particle spacing and dx the cell size,
    m); ``fields`` names the set of initial field files (openfoam_cases/closures/<fields>/0);
    ``transported``: the fields it solves for (their schemes and solvers are written)."""

    properties: Callable[[object, float, float], dict]
    fields: str
    transported: tuple[str, ...] = ()


@dataclass(frozen=True)
class Closure:
    """One turbulence closure: ``name`` as a scene names it (effects.turbulence.model), ``title``
    with its source, and what interFoam is told.  The MPS discretisation of a closure that the MPS
    solver has is registered under the same name in ``mps`` (the solvers never import each other)."""

    name: str
    title: str
    interfoam: InterFoamModel


def ras(model: str) -> Callable[[object, float, float], dict]:
    """turbulenceProperties of OpenFOAM's RAS model ``model`` with its default coefficients."""

    def properties(turbulence, d0: float, dx: float) -> dict:
        return {"simulationType": "RAS", "RAS": {"RASModel": model, "turbulence": True, "printCoeffs": True}}

    return properties


def registry(*closures: Closure) -> dict[str, Closure]:
    """The closures by name; a name given twice is an error."""
    out: dict[str, Closure] = {}
    for c in closures:
        if c.name in out:
            raise ValueError(f"turbulence closure {c.name!r} registered twice")
        out[c.name] = c
    return out
