"""What accuracy costs in time: the sweep's plan, its error measures, and the report.

Errors (every one measured from a run, none extrapolated):

- dam break: RMS of Z(T) = front / a against Martin & Moyce for T <= 3, raw and with the fixed
  release shift (``fishway.RELEASE_SHIFT_T``, stated in advance), per solver and
  resolution; and the RMS of Z(T) against the same solver's finest run (self-convergence);
- fishway: against the finest run of the same solver, the relative error of the mean crest
  discharge, the RMS of the mean surface profile over the mean depth, and the RMS of the time-mean
  velocity over the crest velocity (both fields on one grid of spacing 2 x the coarser resolution,
  ``compare._grid``); and between the solvers at matched cost (each MPS run against the interFoam run
  nearest to it in wall time);
- options: the dam break error and cost of each option value beside the default's; for each fishway,
  the MPS options at the scene's d0 against the default run of that d0 (the fishway errors above).

The observed order between two resolutions h1 > h2 (errors against the finest run, e1 and e2) is
p = log(e1 / e2) / log(h1 / h2); it is given only where the errors fall with h.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from fishway import atomic_write

from ._sweep import Case

A = 0.146
"""m, the dam break's column width (scenes/dam_break.toml)."""
DAM_BREAK_END = 0.28
"""s: T = 3.24, just past the last compared point T = 3 (the front reaches the far wall at T ~ 3.3)."""
THRESHOLDS = (0.05, 0.02)
"""Relative front errors (RMS of (Z_sim - Z_measured) / Z_measured, T <= 3) for the headline: the
least wall time at which each solver reached them."""


def plan(quick: bool = False, scenes: tuple[str, ...] = ("plunging",)) -> list[Case]:
    """The cases of ``make accuracy`` (or of its ``--quick`` variant, a few minutes in all)."""
    cases: list[Case] = []
    db = "scenes/dam_break.toml"
    if quick:
        mps_n, vof_n, t_db = (6, 8), (5, 10), 0.1
    else:
        mps_n, vof_n, t_db = (10, 14, 20, 28, 40), (10, 20, 40, 80), DAM_BREAK_END
    cases += [Case("dam_break", "mps", db, A / n, t_db, label=f"a/{n}") for n in mps_n]
    cases += [Case("dam_break", "interFoam", db, A / n, t_db, label=f"a/{n}") for n in vof_n]

    # Options that trade accuracy for time: the MPS dam break at a/20 (a/8 quick), one change each.
    n_opt = 8 if quick else 20
    options = ["numerics.pressure.rtol=1e-3", "numerics.courant=0.2"] if quick else [
        "numerics.pressure.rtol=1e-3", "numerics.pressure.rtol=1e-4", "numerics.pressure.rtol=1e-8",
        "numerics.courant=0.05", "numerics.courant=0.2",
        "numerics.re_laplacian=3.1", "numerics.re_laplacian=2.1",
        "numerics.gradient='seed'", "numerics.pressure.solver='pcg_two_level_smoothed'",
    ]
    cases.append(Case("options", "mps", db, A / n_opt, t_db, label=f"a/{n_opt} default"))
    for o in options:
        cases.append(Case("options", "mps", db, A / n_opt, t_db, sets=(o,), option=o, label=f"a/{n_opt} {o}"))

    for name in scenes:
        path = f"scenes/{name}.toml"
        if quick:  # 2 s from rest, 'developed' from 1 s: the pipeline, not the physics
            sets = ("fishway.developed_from=1.0", "run.output_interval=0.1")
            mps_d0, vof_dx, t_end = FISHWAY_MPS_D0[name][:2], FISHWAY_VOF_DX[name][:1], 2.0
        else:
            sets = ()
            mps_d0, vof_dx, t_end = FISHWAY_MPS_D0[name], FISHWAY_VOF_DX[name], 24.0
        # The levels finer than the scene's own d0 solve the PPE tighter (``FINE_LEVEL_RTOL``).
        d_scene = _scene_d0(path)
        for d in mps_d0:
            fine = d < d_scene * (1 - 1e-9)
            extra = (f"numerics.pressure.rtol={FINE_LEVEL_RTOL!r}",) if fine else ()
            label = f"d0 {1e3 * d:.3g} mm" + (f" (rtol {FINE_LEVEL_RTOL:g})" if fine else "")
            cases.append(Case(name, "mps", path, d, t_end, sets=sets + extra, label=label))
        cases += [Case(name, "interFoam", path, d, t_end, sets=sets, label=f"dx {1e3 * d:.3g} mm") for d in vof_dx]
        # Options of the fishway MPS run, one change each, at the scene's own d0 (the first quick
        # level), against the resolution case of that d0.
        d_opt = mps_d0[0] if quick else d_scene
        for o in FISHWAY_OPTIONS[:1] if quick else FISHWAY_OPTIONS:
            cases.append(Case(name, "mps", path, d_opt, t_end, sets=sets + (o,), option=o,
                              label=f"d0 {1e3 * d_opt:.3g} mm {o}"))
    return cases


def _scene_d0(path: str) -> float:
    """The d0 a scene file runs at (m): where its fishway options are measured."""
    from fishway import load_scene

    from ._sweep import ROOT

    return load_scene(ROOT / path).geometry.d0


FISHWAY_OPTIONS = ("numerics.pressure.rtol=1e-6", "numerics.pressure.rtol=1e-4", "numerics.courant=0.2")
"""MPS options of the fishway scenes beside their defaults: two tighter PPE tolerances and twice
the seed's time step."""


FINE_LEVEL_RTOL = 1e-6
"""PPE tolerance of the fishway MPS levels finer than the scene's d0.  The scenes' 1e-3 is free at
their own d0 (the options: q within 2.3 % / 2.4 %, inside the run-to-run spread), and each solve's
pressure error stays near rtol at every level (7e-4 to 1e-3 of its norm at 5 mm as at 10 mm, on
solves captured from the plunging runs), but under refinement it biases the discharge: the
plunging ladder at 1e-3 carried 2-4 % more than at 1e-6 at each of 7.5, 6 and 5 mm (0.0364 /
0.0370 / 0.0394 against 0.0348 / 0.0358 / 0.0377 m^2/s; docs/accuracy.md).  A
convergence ladder must not mix the solve's error into the discretisation's, so its finer levels
solve to the tolerance the dam break is measured at (1.15-1.2x the cost there)."""


FISHWAY_MPS_D0 = {
    "plunging": (0.015, 0.01, 0.0075, 0.006, 0.005),
    "streaming": (0.02, 0.01, 0.02 / 3),
}
"""MPS levels (m) of each fishway: the drop (0.06 / 0.04 m) must be a whole number of d0 (the scene
refuses others) and the pool, weir, fill and crest lengths should be (they snap to the lattice;
``tests/test_accuracy.py`` checks it), so the two scenes have their own ladders.  The streaming
weir of 0.54 m allows no 13.3 or 8 mm level."""
FISHWAY_VOF_DX = {
    "plunging": (0.01, 0.005, 0.01 / 3),
    "streaming": (0.02, 0.01, 0.005),
}
"""interFoam levels (m), likewise whole fractions of every length (the mesh refuses others): below
5 mm the next size the plunging pool (weir 0.03 m, drop 0.06 m) allows is 1/300 m (about 3.4x the
cost of 5 mm, ~30 minutes here)."""


# ---------------------------------------------------------------------------------------------
# Error measures.


def observed_orders(h: list[float], e: list[float]) -> list[float | None]:
    """p between consecutive resolutions (h descending), None where the error does not fall."""
    out: list[float | None] = []
    pairs = list(zip(h, e, strict=True))
    for (h1, e1), (h2, e2) in zip(pairs, pairs[1:], strict=False):
        ok = all(v is not None and math.isfinite(v) for v in (e1, e2)) and e1 > e2 > 0 and h1 > h2
        out.append(math.log(e1 / e2) / math.log(h1 / h2) if ok else None)
    return out


def relative_front_errors(r: dict) -> dict:
    """RMS of (Z_sim - Z_measured) / Z_measured over T <= 3, raw and shifted: the error as a share
    of the distance the front has run (the headline's "5 %" and "2 %")."""
    from fishway import RELEASE_SHIFT_T, front_error

    t, x = np.asarray(r["front_t"]), np.asarray(r["front_Z"]) * A
    out = {}
    for kind, shift in (("raw", 0.0), ("shifted", RELEASE_SHIFT_T)):
        e = front_error(t, x, A, shift=shift)
        zs, zm = np.asarray(e["Z_sim"]), np.asarray(e["Z_measured"])
        out[kind] = float(np.sqrt(np.mean(((zs - zm) / zm) ** 2))) if len(zm) else math.nan
    return out


def front_difference(a: dict, b: dict) -> float:
    """RMS of Z_a(T) - Z_b(T) (in a) on a's output times, b interpolated, over T <= 3."""
    g, aa = 9.81, A
    ta, za = np.asarray(a["front_t"]), np.asarray(a["front_Z"])
    tb, zb = np.asarray(b["front_t"]), np.asarray(b["front_Z"])
    T = ta * math.sqrt(2 * g / aa)
    sel = (T <= 3.0) & (ta <= tb.max())
    return float(np.sqrt(np.mean((za[sel] - np.interp(ta[sel], tb, zb)) ** 2))) if sel.any() else math.nan


def fishway_difference(a: dict, b: dict) -> dict:
    """Errors of run a against run b (same scene): q, the mean surface and the time-mean velocity."""
    from fishway import load_scene

    from ._grid import Grid, TimeMeanOnGrid
    from ._metrics import relative_difference, surface_difference, velocity_difference
    from ._report import _on_stations
    from ._snapshot import read_snapshots

    fw = load_scene(Path(b["run"]) / "scene.toml").fishway  # as run: with the case's overrides
    xa, xb = np.asarray(a["surface_x"], float), np.asarray(b["surface_x"], float)
    x = xa if len(xa) <= len(xb) else xb
    ea = _on_stations(xa, np.asarray(a["surface_mean"], float), x)
    eb = _on_stations(xb, np.asarray(b["surface_mean"], float), x)
    pool = x < fw.pool_length - fw.weir_thickness
    depth = float(np.nanmean(eb[pool]))
    surf = surface_difference(ea[pool], eb[pool], depth)
    h = max(a["case"]["resolution"], b["case"]["resolution"])
    grid = Grid.of_fishway(fw, h)
    means = []
    for r in (a, b):
        f = TimeMeanOnGrid(grid, 1.5 * grid.h)
        for s in read_snapshots(r["run"], fw.developed_from):
            f.add(s)
        means.append(f.mean())
    vel = velocity_difference(means[0], means[1], b["u_crest"])
    return {"q": relative_difference(a["q_crest"], b["q_crest"]), "surface": surf["rms_over_depth"],
            "velocity": vel["rms_difference"], "velocity_correlation": vel["correlation"]}


def analyse(results: list[dict]) -> dict:
    """Every error of the sweep, grouped; failed cases are listed with their error."""
    ok = [r for r in results if r.get("status") == "completed"]
    out: dict = {"failed": [{"id": r.get("id"), "error": r.get("error")} for r in results
                            if r.get("status") != "completed"]}

    def group(g, solver=None):
        rs = [r for r in ok if r["case"]["group"] == g and (solver is None or r["case"]["solver"] == solver)]
        return sorted(rs, key=lambda r: -r["case"]["resolution"])

    db = {}
    for solver in ("mps", "interFoam"):
        rs = group("dam_break", solver)
        if not rs:
            continue
        finest = rs[-1]
        rows = []
        for r in rs:
            rel = relative_front_errors(r)
            rows.append({"id": r["id"], "label": r["case"]["label"], "resolution": r["case"]["resolution"],
                         "wall_time_s": r["wall_time_s"], "size": r.get("particles") or r.get("cells"),
                         "front_rms_raw": r["front_error_rms_a"], "front_rms_shifted": r["front_error_rms_a_shifted"],
                         "front_rel_raw": rel["raw"], "front_rel_shifted": rel["shifted"],
                         "front_vs_finest": front_difference(r, finest) if r is not finest else None})
        h = [x["resolution"] for x in rows[:-1]]
        rows_order = observed_orders(h, [x["front_vs_finest"] for x in rows[:-1]])
        headline = {}
        for thr in THRESHOLDS:
            for kind in ("raw", "shifted"):
                hit = [x for x in rows if x[f"front_rel_{kind}"] <= thr]
                best = min(hit, key=lambda x: x["wall_time_s"]) if hit else None
                headline[f"{kind}_{thr:g}"] = ({"wall_time_s": best["wall_time_s"], "label": best["label"]}
                                               if best else None)
        db[solver] = {"rows": rows, "order_vs_finest": rows_order, "headline": headline}
    out["dam_break"] = db

    opts = group("options")
    if opts:
        default = next((r for r in opts if not r["case"]["option"]), None)
        out["options"] = [{"option": r["case"]["option"] or "default", "wall_time_s": r["wall_time_s"],
                           "front_rms_raw": r["front_error_rms_a"], "front_rms_shifted": r["front_error_rms_a_shifted"],
                           "vs_default": front_difference(r, default) if default and r is not default else None,
                           "cost_vs_default": r["wall_time_s"] / default["wall_time_s"] if default else None}
                          for r in opts]
        failed_opts = [r for r in results
                       if r.get("status") != "completed" and r.get("case", {}).get("group") == "options"]
        out["options"] += [{"option": r["case"]["option"], "failed": r.get("error")} for r in failed_opts]

    fish = {}
    for name in sorted({r["case"]["group"] for r in ok} - {"dam_break", "options"}):
        fish[name] = {}
        # The resolution levels of each solver; the MPS option cases are measured against them below.
        levels = {s: [r for r in group(name, s) if not r["case"]["option"]] for s in ("mps", "interFoam")}
        for solver in ("mps", "interFoam"):
            rs = levels[solver]
            if not rs:
                continue
            finest = rs[-1]
            rows = []
            for r in rs:
                d = fishway_difference(r, finest) if r is not finest else {}
                rows.append({"id": r["id"], "label": r["case"]["label"], "resolution": r["case"]["resolution"],
                             "wall_time_s": r["wall_time_s"], "size": r.get("particles") or r.get("cells"),
                             "q_crest": r["q_crest"], "Qt": r["Qt"], "regime": r["regime"],
                             **{f"{k}_vs_finest": v for k, v in d.items()}})
            h = [x["resolution"] for x in rows[:-1]]
            orders = {k: observed_orders(h, [x.get(f"{k}_vs_finest") for x in rows[:-1]])
                      for k in ("q", "surface", "velocity")}
            fish[name][solver] = {"rows": rows, "order_vs_finest": orders}
        m, v = levels["mps"], levels["interFoam"]
        opts = []
        for r in (x for x in group(name, "mps") if x["case"]["option"]):
            base = next((x for x in m if x["case"]["resolution"] == r["case"]["resolution"]), None)
            row = {"option": r["case"]["option"], "label": r["case"]["label"], "wall_time_s": r["wall_time_s"],
                   "q_crest": r["q_crest"], "Qt": r["Qt"], "regime": r["regime"], "R": r.get("R"),
                   "x_impact": r.get("x_impact"), "ppe_mean_iterations": r.get("ppe_mean_iterations")}
            if base is not None:
                row["cost_vs_default"] = r["wall_time_s"] / base["wall_time_s"]
                row.update({f"{k}_vs_default": x for k, x in fishway_difference(r, base).items()})
            opts.append(row)
        failed = [r for r in results if r.get("status") != "completed"
                  and r.get("case", {}).get("group") == name and r.get("case", {}).get("option")]
        opts += [{"option": r["case"]["option"], "failed": r.get("error")} for r in failed]
        if opts:
            fish[name]["options"] = opts
        if m and v:
            matched = []
            for r in m:
                near = min(v, key=lambda x: abs(math.log(x["wall_time_s"] / r["wall_time_s"])))
                d = fishway_difference(r, near)
                matched.append({"mps": r["case"]["label"], "mps_wall_s": r["wall_time_s"],
                                "interFoam": near["case"]["label"], "interFoam_wall_s": near["wall_time_s"], **d})
            fish[name]["matched_cost"] = matched
    out["fishway"] = fish
    return out


# ---------------------------------------------------------------------------------------------
# Report.


def _f(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}"


def report_markdown(an: dict, meta: dict) -> str:
    L = ["# What accuracy costs in time", "",
         f"Machine: {meta['machine']}.  Each case ran alone on one core: MPS with {meta['threads']} numba "
         f"thread, interFoam serial (one rank); {meta['workers']} cases at a time.  Wall time: MPS the run's own "
         "(after an untimed first step that keeps the numba compile out), interFoam the solver's (meshing "
         "excluded).  Every point below was run; none is extrapolated."
         + (f"  The cases ran within {meta['sweep_span_s'] / 60:.0f} minutes, {meta['cases_elapsed_sum_s'] / 60:.0f} "
            "core-minutes in all (meshing and analysis included)." if meta.get("sweep_span_s") else ""), ""]
    if an["failed"]:
        L += ["## Cases that failed", "", "| case | error |", "|---|---|"]
        L += [f"| {f['id']} | {f['error']} |" for f in an["failed"]]
        L.append("")
    L += ["## Dam break against Martin & Moyce (1952)", "",
          "Error: RMS of Z(T) = front / a against the measured surge front for T <= 3 (in units of the "
          f"column width a = {A} m), raw and with the fixed release shift T -> T + {meta['release_shift']} "
          "(stated in advance, validation/README.md); 'vs finest': RMS of Z(T) against the same solver's "
          "finest run; 'relative': RMS of (Z_sim - Z_measured) / Z_measured.", "",
          "![dam break](dam_break_error_vs_time.png)", ""]
    for solver, d in an["dam_break"].items():
        L += [f"### {solver}", "",
              "| resolution | size | wall (s) | RMS raw (a) | RMS shifted (a) | relative raw | relative shifted "
              "| vs finest (a) |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
        L += [f"| {r['label']} | {r['size']} | {_f(r['wall_time_s'])} | {_f(r['front_rms_raw'])} | "
              f"{_f(r['front_rms_shifted'])} | {_f(r['front_rel_raw'])} | {_f(r['front_rel_shifted'])} | "
              f"{_f(r['front_vs_finest'])} |" for r in d["rows"]]
        L += ["", "Observed order against the finest run: "
              + ", ".join(_f(p, 2) for p in d["order_vs_finest"]) if d["order_vs_finest"] else "", ""]
        hl = d["headline"]
        L += ["Relative front error reached (least wall time of the points that reach it): "
              + "; ".join(f"{k.split('_')[0]} {100 * float(k.split('_')[1]):g} %: "
                          + (f"{_f(v['wall_time_s'])} s ({v['label']})" if v else "not reached")
                          for k, v in hl.items()), ""]
    if an.get("options"):
        L += ["## Options that trade accuracy for time (MPS dam break)", "",
              "| option | wall (s) | cost / default | RMS raw (a) | RMS shifted (a) | vs default (a) |",
              "|---|---:|---:|---:|---:|---:|"]
        for o in an["options"]:
            if "failed" in o:
                L.append(f"| {o['option']} | failed: {o['failed']} | | | | |")
            else:
                L.append(f"| {o['option']} | {_f(o['wall_time_s'])} | {_f(o['cost_vs_default'])} | "
                         f"{_f(o['front_rms_raw'])} | {_f(o['front_rms_shifted'])} | {_f(o['vs_default'])} |")
        L.append("")
    for name, d in an["fishway"].items():
        L += [f"## Fishway: {name}", "",
              "Errors against the finest run of the same solver: q = |q - q_finest| / q_finest (mean crest "
              "discharge over the developed period), surface = RMS of the mean surface profile / mean depth, "
              "velocity = RMS of the time-mean velocity / crest velocity (grid 2 x the coarser spacing).", "",
              f"![{name}]({name}_error_vs_time.png)", ""]
        for solver in ("mps", "interFoam"):
            if solver not in d:
                continue
            s = d[solver]
            L += [f"### {solver}", "",
                  "| resolution | size | wall (s) | q (m^2/s) | Qt | regime | q err | surface err | "
                  "velocity err | velocity corr |", "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|"]
            L += [f"| {r['label']} | {r['size']} | {_f(r['wall_time_s'])} | {_f(r['q_crest'])} | {_f(r['Qt'])} | "
                  f"{r['regime']} | {_f(r.get('q_vs_finest'))} | {_f(r.get('surface_vs_finest'))} | "
                  f"{_f(r.get('velocity_vs_finest'))} | {_f(r.get('velocity_correlation_vs_finest'))} |"
                  for r in s["rows"]]
            L += ["", "Observed order against the finest run: " + "; ".join(
                f"{k} " + ", ".join(_f(p, 2) for p in v) for k, v in s["order_vs_finest"].items() if v), ""]
        if d.get("options"):
            L += ["### MPS options (one change each, against the default run of the same d0)", "",
                  "| option | wall (s) | cost / default | PPE iterations | q (m^2/s) | Qt | R | impact x (m) | "
                  "q diff | surface diff | velocity diff | correlation |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
            for o in d["options"]:
                if "failed" in o:
                    L.append(f"| {o['option']} | failed: {o['failed']} | | | | | | | | | | |")
                    continue
                L.append(f"| {o['option']} | {_f(o['wall_time_s'])} | {_f(o.get('cost_vs_default'))} | "
                         f"{_f(o.get('ppe_mean_iterations'))} | {_f(o['q_crest'])} | {_f(o['Qt'])} | {_f(o['R'], 2)} | "
                         f"{_f(o['x_impact'], 2)} | {_f(o.get('q_vs_default'))} | {_f(o.get('surface_vs_default'))} | "
                         f"{_f(o.get('velocity_vs_default'))} | {_f(o.get('velocity_correlation_vs_default'))} |")
            L.append("")
        if d.get("matched_cost"):
            L += ["### Between the solvers at matched cost", "",
                  "| MPS | wall (s) | interFoam | wall (s) | q diff | surface diff | velocity diff | correlation |",
                  "|---|---:|---|---:|---:|---:|---:|---:|"]
            L += [f"| {m['mps']} | {_f(m['mps_wall_s'])} | {m['interFoam']} | {_f(m['interFoam_wall_s'])} | "
                  f"{_f(m['q'])} | {_f(m['surface'])} | {_f(m['velocity'])} | {_f(m['velocity_correlation'])} |"
                  for m in d["matched_cost"]]
            L.append("")
    return "\n".join(L) + "\n"


def pictures(an: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    marks = {"mps": "o", "interFoam": "s"}
    if an["dam_break"]:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for solver, d in an["dam_break"].items():
            for kind, ls in (("raw", "-"), ("shifted", "--")):
                t = [r["wall_time_s"] for r in d["rows"]]
                e = [r[f"front_rel_{kind}"] for r in d["rows"]]
                ax.loglog(t, e, ls, marker=marks[solver], label=f"{solver}, {kind}")
                if kind == "raw":
                    for r in d["rows"]:
                        ax.annotate(r["label"], (r["wall_time_s"], r["front_rel_raw"]), fontsize=7,
                                    textcoords="offset points", xytext=(3, 3))
        for thr in THRESHOLDS:  # the headline's 5 % and 2 %
            ax.axhline(thr, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("wall time (s, one core)")
        ax.set_ylabel("relative front error, RMS over T <= 3")
        ax.set_title("Dam break: error against Martin & Moyce vs cost")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "dam_break_error_vs_time.png", dpi=120)
        plt.close(fig)
    for name, d in an["fishway"].items():
        fig, axes = plt.subplots(1, 3, figsize=(13, 4))
        for ax, key, title in zip(axes, ("q", "surface", "velocity"),
                                  ("mean discharge", "mean surface / depth", "time-mean velocity / u_crest"),
                                  strict=True):
            for solver in ("mps", "interFoam"):
                if solver not in d:
                    continue
                rows = [r for r in d[solver]["rows"] if r.get(f"{key}_vs_finest") is not None]
                if rows:
                    ax.loglog([r["wall_time_s"] for r in rows], [max(r[f"{key}_vs_finest"], 1e-4) for r in rows],
                              marker=marks[solver], label=solver)
                    for r in rows:
                        ax.annotate(r["label"], (r["wall_time_s"], max(r[f"{key}_vs_finest"], 1e-4)), fontsize=7,
                                    textcoords="offset points", xytext=(3, 3))
            ax.set_title(f"{name}: {title}")
            # Labels at 1 and 3 per decade in plain seconds: matplotlib's minor labels collide here.
            ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 3.0)))
            ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlabel("wall time (s, one core)")
            ax.set_ylabel("error against the finest run")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f"{name}_error_vs_time.png", dpi=120)
        plt.close(fig)


def write_report(results: list[dict], out: str | Path, meta: dict) -> dict:
    from ._report import _html

    out = Path(out)
    an = analyse(results)
    atomic_write(out / "accuracy.json", json.dumps({"meta": meta, "analysis": an}, indent=2, default=float))
    pictures(an, out)
    md = report_markdown(an, meta)
    atomic_write(out / "report.md", md)
    atomic_write(out / "report.html", _html(md, "accuracy versus time"))
    return an
