"""The k-epsilon closure's check against the smooth-wall log law: the open channel and the law."""

from __future__ import annotations

import math

from fishway import scene_from_tree
from fishway.closures import k_epsilon

CHANNEL_DEPTH, CHANNEL_LENGTH, CHANNEL_SLOPE_G = 0.1, 0.3, 0.025
"""The k-epsilon open channel (m, m, m/s^2): u* = sqrt(g_x H) = 0.05 m/s."""

def _log_law_constants() -> tuple[float, float]:
    """kappa and E of the smooth-wall log law: the k-epsilon wall function's."""
    return k_epsilon.KAPPA, k_epsilon.E_LOG


def log_law_mean_speed(u_star: float, depth: float, nu: float) -> float:
    """Depth mean of the smooth-wall log law u = u*/kappa ln(E u* y / nu) over 0 < y < H:
    U = u*/kappa (ln(E u* H / nu) - 1) (m/s)."""
    kappa, e_log = _log_law_constants()
    return u_star / kappa * (math.log(e_log * u_star * depth / nu) - 1.0)


def log_law_friction_velocity(mean_speed: float, depth: float, nu: float) -> float:
    """The u* (m/s) whose log-law depth mean (``log_law_mean_speed``) is ``mean_speed``: Newton's
    method on U(u*), which rises monotonically wherever E u* H / nu > 1."""
    if not mean_speed > 0.0:
        raise ValueError(f"mean_speed must be positive, got {mean_speed!r}")
    kappa = _log_law_constants()[0]
    u = mean_speed / 25.0  # U/u* ~ 20-30 in smooth channels
    for _ in range(50):
        f = log_law_mean_speed(u, depth, nu) - mean_speed
        step = f / ((f + mean_speed) / u + 1.0 / kappa)  # dU/du* = U/u* + 1/kappa
        u = max(u - step, 0.5 * u)
        if abs(step) < 1e-14 * u:
            return u
    raise ArithmeticError(f"log law: no friction velocity found for a mean speed of {mean_speed!r} m/s")


def open_channel_scene(numerics: dict, turbulence: dict | None = None, end_time: float = 70.0,
                       output_interval: float | None = None):
    """A periodic open channel on a flat floor, 10 particles deep (d0 = 0.01 m), driven by g_x along
    it, with the k-epsilon closure (``turbulence``: its further keys) and the given ``[numerics]``:
    the check of the closure's wall law against the smooth-wall log law (docs/method.md)."""
    H, L = CHANNEL_DEPTH, CHANNEL_LENGTH
    return scene_from_tree({
        "scene": {"name": "channel"},
        "geometry": {"d0": 0.01, "tank": {"length": L, "height": 0.4, "side_walls": False},
                     "fluid": [{"x": [0.0, L], "y": [0.0, H]}]},
        "effects": {"gravity": {"acceleration": [CHANNEL_SLOPE_G, -9.81]}, "viscosity": {},
                    "turbulence": {"model": "k_epsilon", **(turbulence or {})},
                    "periodic": {"x0": 0.0, "length": L}},
        "numerics": numerics,
        "run": {"end_time": end_time, "output_interval": output_interval or min(10.0, end_time), "frames": False},
    })
