"""The fishway measured by the MPS solver: each output time's diagnostics (series.csv) and a
finished run's analysis (fishway.json and pictures), by the measures of the core (``fishway``).

Discharge per unit width q (m^2/s) is counted, not estimated: every fluid particle carries its
net number of downstream crossings of the periodic cut (``Simulation.passes``), so its unwrapped
abscissa is X = x + passes Lp and the particles that crossed a section x_s between two output
times are sum_i [floor((X_i - x_s)/Lp)] at the end minus the same at the start; each is d0^2 of
water per unit width.  The crest section is the cut itself; a mid-pool section checks it.  The
seed's own estimate, the section-mean velocity over the weir times the depth there, is written too
(``q_crest_velocity``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fishway import (
    RunDirectory,
    analyse,
    crest_velocity,
    fishway_pictures,
    level_gauge_x,
    load_scene,
    picture_times,
    plot_text,
    section_crossings,
    steady_state_line,
    velocity_gauge_points,
    write_json,
)

from ._constants import Constants

if TYPE_CHECKING:  # pragma: no cover
    from ._simulation import Simulation


def fishway_diagnostics(sim: "Simulation") -> dict[str, float]:
    fw = sim.scene.fishway
    d0 = sim.d0
    nf = sim.n_fluid
    pos, vel = sim.pos[:nf], sim.vel[:nf]
    L = fw.pool_length
    crest = int(sim.passes.sum())
    mid = section_crossings(pos[:, 0], sim.passes, fw.mid_pool_x, L)
    prev = sim.rows[-1] if sim.rows else None
    q_crest = q_mid = 0.0
    if prev is not None and sim.t > prev["t"]:
        dt = sim.t - prev["t"]
        q_crest = (crest - prev["crest_crossings"]) * d0 * d0 / dt
        q_mid = (mid - prev["mid_crossings"]) * d0 * d0 / dt
    u_crest, q_vel = crest_velocity(pos, vel, fw, d0)
    g = abs(sim.scene.effects.gravity.acceleration[1]) if sim.scene.effects.gravity else 9.81
    in_span = int(((pos[:, 0] >= 0.0) & (pos[:, 0] < L)).sum())
    levels = {}
    for name, x in level_gauge_x(fw).items():  # the top particle within d0 of x, plus half a spacing
        col = np.abs(pos[:, 0] - x) < d0
        levels[name] = float(pos[col, 1].max() + 0.5 * d0) if col.any() else math.nan
    probes = {}
    re = sim.consts.re_nd
    for name, (x, y) in velocity_gauge_points(fw).items():  # kernel-weighted mean of the particles within re
        r = np.hypot(pos[:, 0] - x, pos[:, 1] - y)
        near = r < re
        w = re / np.maximum(r[near], 1e-3 * d0) - 1.0
        u = (w[:, None] * vel[near]).sum(axis=0) / w.sum() if near.any() else np.full(2, math.nan)
        probes[f"u_{name}"], probes[f"v_{name}"] = float(u[0]), float(u[1])
    return {
        "crest_crossings": crest,
        "mid_crossings": mid,
        "q_crest": q_crest,
        "q_mid": q_mid,
        "q_crest_velocity": q_vel,
        "u_crest": u_crest,
        "Qt": q_crest / (fw.slope * L**1.5 * math.sqrt(g)),
        "water_area": in_span * d0 * d0,
        **levels,
        **probes,
        "in_span": in_span,
    }


def analyse_run(run_dir: str | Path, log=print) -> dict:
    """Analyse a finished (or partial) fishway run: writes ``fishway.json`` and ``pictures/*.png``
    into the run directory and returns the measurements."""
    run_dir = Path(run_dir)
    scene = load_scene(run_dir / "scene.toml")
    if scene.fishway is None:
        raise ValueError(f"{run_dir / 'scene.toml'}: not a fishway scene (no [fishway] table)")
    rd = RunDirectory(run_dir)
    rows = rd.read_series()
    n0 = Constants.of(scene).n0_nd
    fw = scene.fishway
    wanted = picture_times(fw, rows[-1]["t"])
    panels = []

    def snapshots():
        for s in rd.read_frames(fw.developed_from):
            if any(abs(s.t - w) < 1e-6 for w in wanted):
                panels.append(s)
            yield s

    result = analyse(scene, rows, snapshots(), n0)
    field = result.pop("_field")
    out = {"scene": scene.name, **result}
    write_json(run_dir / "fishway.json", out)
    pdir = run_dir / "pictures"
    fishway_pictures(pdir, fw, plot_text(scene.name), out, rows, field, panels)
    log(
        f"{scene.name}: q = {out['q_crest']:.4g} m^2/s (mid-pool {out['q_mid_pool']:.4g}), Qt = {out['Qt']:.3f} "
        f"({out['Qt_says']} by Qt), regime from the field: {out['regime']} (R = {out['R']:.2f}); "
        f"x_impact = {out['x_impact']:.3f} m, circulation upstream {out['circulation_upstream']:.3g}, "
        f"main {out['circulation_main']:.3g} m^2/s"
        + (f", quiet ratio {out['quiet_speed_ratio']:.3f}" if out["quiet_speed_ratio"] is not None else "")
        + (f", still below y = {out['still_layer_top']:.2f} m" if out["still_layer_top"] is not None else "")
    )
    log(steady_state_line(out["steady_state"]))
    log(f"pictures in {pdir}/ (velocity.png, surface.png, discharge.png, mean_velocity.png); fishway.json")
    return out
