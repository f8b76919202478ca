"""What every physical effect is to the step: the :class:`Effect` protocol (the hooks the step
calls and the capabilities an effect declares) and :class:`BaseEffect`, the answers of an effect
that takes no part in a hook."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

import numpy as np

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
