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
from mps._scene import SceneError  # noqa: E402
from mps._validation import CHANNEL_DEPTH as H  # noqa: E402
from mps._validation import CHANNEL_LENGTH as L  # noqa: E402
from mps._validation import CHANNEL_SLOPE_G as GX  # noqa: E402
from mps._validation import open_channel_scene  # noqa: E402

NU = 1.0e-6  # m^2/s, the water's
KAPPA, E_LOG, C_MU = 0.41, 9.8, 0.09


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=70.0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--numerics", action="append", default=[], metavar="KEY=VALUE",
                    help="a [numerics] key over the fishway scenes' (a TOML value: gradient='\"seed\"')")
    ap.add_argument("--stress-steps", type=int, default=0, metavar="N",
                    help="then N more steps: the shear stress across the rows, by stage")
    a = ap.parse_args()
    bad = [kv for kv in a.set if "=" not in kv]
    if bad:
        ap.error(f"--set {bad[0]!r}: expected KEY=VALUE (an effects.turbulence key)")
    extra = dict(kv.split("=", 1) for kv in a.set)
    with open(ROOT / "scenes" / "plunging.toml", "rb") as fh:
        numerics = tomllib.load(fh)["numerics"]
    for kv in a.numerics:
        key, _, value = kv.partition("=")
        try:
            numerics[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            ap.error(f"--numerics {kv!r}: expected KEY=VALUE with a TOML value")
    try:
        s = open_channel_scene(numerics, extra, a.end_time)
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
    """The shear stress across each row face y_f, time-averaged over ``steps`` steps, by the part
    of the step that carries it: the x-momentum per unit time and length that the water above y_f
    gains from each stage, sum over its particles of du d0^2 / (dt L), taken with the opposite sign
    (the stress the water below exerts on it; the momentum balance needs g_x (H - y_f) in all).
    Stages: the closure (the predict stage's stress, gravity taken out), the collision step, the
    pressure correction.  Also the resolved -<u'v'> of the particles about their row means."""
    import mps._kernels as K

    d0, n = sim.d0, sim.n_fluid
    nrow = int(round(H / d0))
    gain = {name: np.zeros(nrow) for name in ("closure", "collision", "pressure")}
    uv = np.zeros(nrow)
    held = {}
    collide = K.collide

    def collide_recorded(pos, vel, *args):
        held["before"] = vel[:n].copy()
        out = collide(pos, vel, *args)
        held["after"] = vel[:n].copy()
        return out

    K.collide = collide_recorded
    samples = 0
    try:
        for _ in range(steps):
            dt = sim.nominal_dt()
            row = np.clip((sim.pos[:n, 1] / d0).astype(int), 0, nrow - 1)
            u0 = sim.vel[:n, 0].copy()
            held.clear()
            sim.predict(dt)
            before = held.get("before", sim.vel[:n])[:, 0]
            after = held.get("after", sim.vel[:n])[:, 0]
            sim.detect_surface()
            sim.solve_pressure(dt)
            sim.correct(dt)
            sim.t += dt
            sim.steps += 1
            for name, du in (("closure", before - u0 - GX * dt), ("collision", after - before),
                             ("pressure", sim.vel[:n, 0] - after)):
                gain[name] += np.bincount(row, weights=du, minlength=nrow)[:nrow] * d0 * d0 / (dt * L)
            if samples < steps // 10:  # every step: the resolved stress on a tenth of them is plenty
                y, u, v = sim.pos[:n, 1], sim.vel[:n, 0], sim.vel[:n, 1]
                r2 = np.clip((y / d0).astype(int), 0, nrow - 1)
                for r in range(nrow):
                    sel = r2 == r
                    if sel.sum() > 1:
                        uv[r] += ((u[sel] - u[sel].mean()) * (v[sel] - v[sel].mean())).mean()
                samples += 1
    finally:
        K.collide = collide
    for name in gain:
        gain[name] /= steps
    uv /= max(samples, 1)
    print(f"stress across row faces (m^2/s^2), {steps} steps:")
    print(" y_f (m)  needed g_x(H-y)  closure    collision  pressure   sum        resolved -<u'v'>")
    for f in range(1, nrow):
        carried = {name: -g[f:].sum() for name, g in gain.items()}
        total = sum(carried.values())
        print(f"{f * d0:.3f}    {GX * (H - f * d0):.2e}        {carried['closure']:+.2e}  "
              f"{carried['collision']:+.2e}  {carried['pressure']:+.2e}  {total:+.2e}  "
              f"{-0.5 * (uv[f - 1] + uv[f]):+.2e}")
    wall = {name: -g.sum() for name, g in gain.items()}
    print(f"0.000    {GX * H:.2e}        {wall['closure']:+.2e}  {wall['collision']:+.2e}  "
          f"{wall['pressure']:+.2e}  {sum(wall.values()):+.2e}   (the floor: all the water above it)")


if __name__ == "__main__":
    sys.exit(main())
