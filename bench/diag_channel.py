"""Diagnostic: the k-epsilon open channel of ``test_k_epsilon_open_channel_follows_the_log_law``,
row by row against the log layer (u = u*/kappa ln(E y+), k = u*^2 / C_mu^0.5, eps = u*^3 / (kappa y)).

Not a test and not a benchmark: it prints what README "The method" quotes.  Run:
``python bench/diag_channel.py [--end-time 70] [--set KEY=VALUE ...] [--stress-steps N]``, KEY an
``effects.turbulence`` key (``--set wall_production=wall_function``); ``--stress-steps`` adds the
shear-stress budget across the rows.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from mps import Simulation  # noqa: E402
from mps._scene import SceneError, scene_from_tree  # noqa: E402

H, L, GX, NU = 0.1, 0.3, 0.025, 1.0e-6  # m, m, m/s^2, m^2/s: the test's channel
KAPPA, E_LOG, C_MU = 0.41, 9.8, 0.09


def channel_scene(numerics: dict, turbulence: dict, end_time: float):
    """The test's channel with the fishway scenes' numerics and the given k-epsilon options."""
    return scene_from_tree({
        "scene": {"name": "channel"},
        "geometry": {"d0": 0.01, "tank": {"length": L, "height": 0.4, "side_walls": False},
                     "fluid": [{"x": [0.0, L], "y": [0.0, H]}]},
        "effects": {"gravity": {"acceleration": [GX, -9.81]}, "viscosity": {},
                    "turbulence": {"model": "k_epsilon", **turbulence}, "periodic": {"x0": 0.0, "length": L}},
        "numerics": numerics,
        "run": {"end_time": end_time, "output_interval": min(10.0, end_time), "frames": False},
    })


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=70.0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--stress-steps", type=int, default=0, metavar="N",
                    help="then N more steps, sampling the rows' resolved stress -<u'v'> every 10th")
    a = ap.parse_args()
    bad = [kv for kv in a.set if "=" not in kv]
    if bad:
        ap.error(f"--set {bad[0]!r}: expected KEY=VALUE (an effects.turbulence key)")
    extra = dict(kv.split("=", 1) for kv in a.set)
    with open(ROOT / "scenes" / "plunging.toml", "rb") as fh:
        numerics = tomllib.load(fh)["numerics"]
    try:
        s = channel_scene(numerics, extra, a.end_time)
    except SceneError as e:
        print(f"diag_channel: {e}", file=sys.stderr)
        return 2
    sim = Simulation(s, log=lambda m: None)
    sim.run()
    eff = next(e for e in sim.effects if e.name == "turbulence")
    n = sim.n_fluid
    y, u = sim.pos[:n, 1], sim.vel[:n, 0]
    us = np.sqrt(GX * H)
    print(f"depth-mean u {u.mean():.3f} m/s, log law {us / KAPPA * (np.log(E_LOG * us * H / NU) - 1):.3f}")
    print(" y (m)   u     u_log   k        k_log    eps      eps_log  nu_t      2S:S")
    rows = np.round(y / sim.d0 - 0.5)
    for r in np.unique(rows):
        sel = rows == r
        yy = (r + 0.5) * sim.d0
        if yy > H:
            continue
        print(f"{yy:.3f}  {u[sel].mean():.3f} {us / KAPPA * np.log(E_LOG * us * yy / NU):.3f}  "
              f"{eff.k[sel].mean():.5f}  {us**2 / np.sqrt(C_MU):.5f}  {eff.eps[sel].mean():.5f}  "
              f"{us**3 / (KAPPA * yy):.5f}  {eff.nu_t[sel].mean():.2e}  {eff._strain2[sel].mean():.3g}")
    if a.stress_steps:
        stress_budget(sim, eff, a.stress_steps)
    return 0


def stress_budget(sim, eff, steps: int) -> None:
    """The shear stress across each row face, time-averaged over ``steps`` steps: the total the
    momentum balance needs, g_x (H - y); the closure's (nu + nu_t) du/dy from the row means; and the
    resolved -<u'v'> of the particles about their row mean (their own velocity fluctuations)."""
    d0, n = sim.d0, sim.n_fluid
    nrow = int(round(H / d0))
    uv = np.zeros(nrow)
    um = np.zeros(nrow)
    nut = np.zeros(nrow)
    samples = 0
    for s in range(steps):
        sim.step(sim.nominal_dt())
        if s % 10:
            continue
        y, u, v = sim.pos[:n, 1], sim.vel[:n, 0], sim.vel[:n, 1]
        row = np.clip((y / d0).astype(int), 0, nrow - 1)
        for r in range(nrow):
            sel = row == r
            if sel.sum() > 1:
                du, dv = u[sel] - u[sel].mean(), v[sel] - v[sel].mean()
                uv[r] += (du * dv).mean()
                um[r] += u[sel].mean()
                nut[r] += eff.nu_t[sel].mean()
        samples += 1
    uv, um, nut = uv / samples, um / samples, nut / samples
    print(f"stress across row faces (m^2/s^2), {samples} samples over {steps} steps:")
    print(" y (m)   total g_x(H-y)  closure (nu+nu_t)du/dy  resolved -<u'v'>")
    for r in range(nrow - 1):
        yf = (r + 1) * d0
        closure = (NU + 0.5 * (nut[r] + nut[r + 1])) * (um[r + 1] - um[r]) / d0
        resolved = -0.5 * (uv[r] + uv[r + 1])
        print(f"{yf:.3f}  {GX * (H - yf):.2e}        {closure:.2e}                {resolved:.2e}")


if __name__ == "__main__":
    sys.exit(main())
