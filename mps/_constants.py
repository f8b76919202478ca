"""The model constants of a scene: the kernel radii, n0 and lambda of the initial lattice."""

from __future__ import annotations

from dataclasses import dataclass

from fishway import Scene

from . import kernels as K


@dataclass(frozen=True)
class Constants:
    """Model constants of a scene (lengths in m): radii, n0 and lambda of the initial lattice."""

    d0: float
    re_nd: float
    re_lap: float
    n0_nd: float
    n0_lap: float
    lambda_lap: float
    count0: int
    """Neighbours within re_nd of a fully surrounded lattice particle."""
    dim: int = 2

    @classmethod
    def of(cls, scene: Scene) -> "Constants":
        d0 = scene.geometry.d0
        rn, rl = scene.numerics.re_number_density, scene.numerics.re_laplacian
        n0_nd, _, count0 = K.lattice_constants(rn)
        n0_lap, lam, _ = K.lattice_constants(rl)
        return cls(d0, rn * d0, rl * d0, n0_nd, n0_lap, lam * d0 * d0, count0)
