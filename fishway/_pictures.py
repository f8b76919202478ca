"""Pictures of a fishway run (matplotlib, PNG): velocity vectors like the seed's Figs. 4 and 5, the
free-surface profile and the discharge q(t)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ._files import atomic_write


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path: Path) -> None:
    """The figure as a PNG at ``path``, written atomically."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    atomic_write(path, buf.getvalue())


def draw_weirs(ax, fw) -> None:
    """The weirs and floors of a fishway pool (and its neighbours' across the cut) on ``ax``."""
    from matplotlib.patches import Rectangle

    L, tw, P, D = fw.pool_length, fw.weir_thickness, fw.weir_height, fw.drop
    kw = dict(color="0.45", zorder=3)
    ax.add_patch(Rectangle((L - tw, -D), tw, P + D, **kw))  # downstream weir, face down to the next pool
    ax.add_patch(Rectangle((-tw, 0.0), tw, P + D, **kw))  # upstream weir (image across the cut)
    ax.add_patch(Rectangle((-tw, -0.05 * P), L + tw, 0.05 * P, **kw))  # floor
    ax.add_patch(Rectangle((L, -D - 0.05 * P), 0.04 * L, 0.05 * P, **kw))  # next pool's floor


def velocity_panels(snapshots, fw, path: Path, title: str, arrow: float = 0.05, vmax: float = 2.0) -> None:
    """Instantaneous velocity vectors of every fluid particle, one panel per snapshot (seed Figs. 4-5)."""
    plt = pyplot()
    n = len(snapshots)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    L, P = fw.pool_length, fw.weir_height
    h = max(fw.fill_depth + fw.drop, max((s.pos[:, 1].max() for s in snapshots), default=P)) + 0.02
    w = L + fw.weir_thickness + 0.06
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols * w / max(w, h) + 0.5, 4.2 * rows * h / max(w, h) + 0.6),
                             squeeze=False)
    for ax, s in zip(axes.flat, snapshots, strict=False):
        draw_weirs(ax, fw)
        speed = np.hypot(s.vel[:, 0], s.vel[:, 1])
        ax.quiver(s.pos[:, 0], s.pos[:, 1], s.vel[:, 0], s.vel[:, 1], speed, cmap="viridis", angles="xy",
                  scale_units="xy", scale=1.0 / arrow, width=0.002, clim=(0, vmax))
        ax.set_title(f"t = {s.t:.1f} s", fontsize=9)
        ax.set_xlim(-fw.weir_thickness - 0.01, L + 0.05)
        ax.set_ylim(-fw.drop - 0.02, h)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"{title}: velocity vectors (an arrow {arrow:g} m long is 1 m/s; colour: speed 0-{vmax:g} m/s)",
                 fontsize=9)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def surface_profile(result: dict, fw, path: Path, title: str) -> None:
    plt = pyplot()
    x = np.array(result["surface_x"])
    m = np.array(result["surface_mean"], float)
    s = np.array(result["surface_std"], float)
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    draw_weirs(ax, fw)
    ax.fill_between(x, m - s, m + s, color="C0", alpha=0.3, label="+- 1 std")
    ax.plot(x, m, "C0", label="time-mean eta(x)")
    ax.axhline(fw.weir_height, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    a, b = result["developed_period_s"]
    ax.set_title(f"{title}: free surface, {a:.1f}-{b:.1f} s", fontsize=9)
    ax.set_xlim(-fw.weir_thickness - 0.01, fw.pool_length + 0.05)
    ax.set_ylim(-fw.drop - 0.02, np.nanmax(m + s) + 0.03)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def mark_steady(ax, window: dict | None, color: str = "k", who: str = "") -> None:
    """The averaging window's detected start (``fishway._steady``) as a dashed line on a q(t) plot."""
    if not window:
        return
    per = ", ".join(f"{k} {v:.1f} s" for k, v in window["detected_s"].items())
    state = "settled" if window["settled"] else "NOT settled"
    ax.axvline(window["start_s"], color=color, ls="--", lw=0.8,
               label=f"{who}averages from {window['start_s']:.1f} s ({state}; MSER-5: {per})")


def discharge(rows: list[dict], result: dict, path: Path, title: str) -> None:
    plt = pyplot()
    t = np.array([r["t"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.plot(t[1:], [r["q_crest"] for r in rows[1:]], lw=0.6, label="q, crest section (water crossing, per output)")
    ax.plot(t[1:], [r["q_mid"] for r in rows[1:]], lw=0.6, alpha=0.7, label="q, mid-pool section")
    if "q_crest_velocity" in rows[0]:  # MPS: the seed's section-mean velocity x depth estimate
        ax.plot(t, [r["q_crest_velocity"] for r in rows], lw=0.6, alpha=0.7, label="q, crest velocity x depth")
    a, b = result["developed_period_s"]
    ax.hlines(result["q_crest"], a, b, colors="k", label=f"developed mean {result['q_crest']:.4f} m^2/s")
    mark_steady(ax, result.get("steady_state"))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("q (m^2/s)")
    ax.set_title(f"{title}: discharge per unit width, Qt = {result['Qt']:.3f}", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def mean_field(field, result: dict, fw, path: Path, title: str) -> None:
    """The time-mean velocity field (a ``TimeMeanField``) with its vorticity (the eddies the
    regime checks name)."""
    plt = pyplot()
    U, V = field.mean()
    om = field.vorticity()
    xc, yc = field.centres
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    lim = np.nanpercentile(np.abs(om), 95) if np.isfinite(om).any() else 1.0
    pc = ax.pcolormesh(X, Y, om, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
    sp = np.hypot(U, V)
    vref = float(np.nanpercentile(sp, 98)) if np.isfinite(sp).any() else 1.0
    h = xc[1] - xc[0] if len(xc) > 1 else 1.0
    # An arrow 1.5 cells long is the 98th-percentile speed, whatever the regime's speeds.
    ax.quiver(X, Y, U, V, angles="xy", scale_units="xy", scale=(vref or 1.0) / (1.5 * h), width=0.002)
    draw_weirs(ax, fw)
    ax.axvline(result["x_impact"], color="k", ls="--", lw=0.8)
    fig.colorbar(pc, ax=ax, label="vorticity (1/s), < 0 clockwise")
    ax.set_aspect("equal")
    ax.set_xlim(-fw.weir_thickness - 0.01, fw.pool_length + 0.05)
    ax.set_title(f"{title}: time-mean velocity ({result['regime']}, R = {result['R']:.2f}; "
                 f"arrow {1.5 * h:g} m = {vref:.2g} m/s)", fontsize=9)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def fishway_pictures(pdir: Path, fw, title: str, result: dict, rows: list[dict], field, panels) -> None:
    """A fishway run's pictures (either solver): velocity vectors at the seed's times (if any were
    written), the surface profile, q(t) and the time-mean field, into ``pdir``."""
    if panels:
        velocity_panels(panels, fw, pdir / "velocity.png", title)
    surface_profile(result, fw, pdir / "surface.png", title)
    discharge(rows, result, pdir / "discharge.png", title)
    mean_field(field, result, fw, pdir / "mean_velocity.png", title)
