"""The regime map from the level sweeps (issue 36): per branch the Qt at which the pool stops (or
starts) plunging, the transitional band, hysteresis against the run-to-run scatter, and the map.

The transition of a branch is where the plunging fraction (``fishway.RegimeWindows``: the share
of a level's windows whose floor flow plunges) crosses 1/2 in the branch's direction of travel,
linearly between the two levels that bracket it (the rising branch runs from the first level up,
the falling one from the top level down).  The transitional band is the Qt span from the last level
that plunges in every window to the first that streams in every window around that crossing; its
width is bounded below by the levels' spacing in Qt (said beside it).  Hysteresis: the rising and
falling transitions (means over repeats) apart by more than the largest spread of either over the
repeats (the run-to-run scatter); with one repeat the scatter is unmeasured and no verdict is given.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fishway import QT_PLUNGING_LIMIT, RunFileError, pyplot, read_json, regime_references, save_png

from ._regime_runs import qt_resolution
from ._text import value_text

HALF = 0.5
"""The plunging fraction at which a branch changes regime."""


def level_fraction(level: dict) -> float | None:
    """A level's plunging fraction; where it has no whole window, 1 or 0 from the run's regime."""
    f = level.get("plunging_fraction")
    if f is not None:
        return float(f)
    return {"plunging": 1.0, "streaming": 0.0}.get(level.get("regime"))


def surface_fraction(level: dict) -> float | None:
    """A level's nappe fraction (the surface indicator); where it has no whole window, 1 or 0 from
    the shape of its surface averaged over its whole averaging window."""
    f = level.get("nappe_fraction")
    if f is not None:
        return float(f)
    return {"nappe": 1.0, "surface_jet": 0.0}.get(level.get("surface_over_window"))


def ordered(branch_levels: list[dict], side: str) -> list[dict]:
    """The levels of one side in the order of travel; the falling side starts from the rising
    side's top level (the state it steps down from)."""
    rising = sorted((lv for lv in branch_levels if lv["branch"] == "rising" and lv["status"] == "completed"),
                    key=lambda lv: lv["level"])
    if side == "rising":
        return rising
    falling = sorted((lv for lv in branch_levels if lv["branch"] == "falling" and lv["status"] == "completed"),
                     key=lambda lv: -lv["level"])
    return ([rising[-1]] if rising and falling else []) + falling


def transition(levels: list[dict], fraction=level_fraction) -> dict:
    """Where the plunging fraction (or another ``fraction`` of a level: the surface's
    ``surface_fraction``) crosses 1/2 for the last time along ``levels`` (in travel order), so that
    the branch keeps the regime it ends in: its Qt, the bracketing levels' Qt, the direction, how
    many times the fraction crosses (more than once: the pool switches back and forth), and the
    band: from the last level whole in the branch's first regime before the first crossing to the
    first level whole in its last regime after the last crossing.  A branch that ends in the regime
    it began in has no transition (``why`` says which)."""
    full = [(lv["Qt"], fraction(lv), lv.get("water_area"), lv.get("Qt_resolution")) for lv in levels
            if lv.get("Qt") is not None]
    full = [x for x in full if x[1] is not None and math.isfinite(x[0])]
    pts = [(q, f) for q, f, _, _ in full]
    out = {"Qt": None, "bracket": None, "band": None, "band_width": None, "crossings": 0, "levels": len(pts),
           "water": None}
    if len(pts) < 2:
        out["why"] = "fewer than two measured levels"
        return out
    above = [f >= HALF for _, f in pts]
    crossings = [i for i in range(len(pts) - 1) if above[i] != above[i + 1]]
    out["crossings"] = len(crossings)
    if above[0] == above[-1]:
        kind = "plunges" if above[0] else "streams"
        out["why"] = f"{kind} at every level" if not crossings else \
            f"{kind} at its first and last levels ({len(crossings)} crossings between)"
        return out
    i = crossings[-1]
    (q1, f1), (q2, f2) = pts[i], pts[i + 1]
    w = (HALF - f1) / (f2 - f1) if f2 != f1 else 0.5
    out["Qt"] = q1 + w * (q2 - q1)
    out["bracket"] = sorted([q1, q2])
    res = [x[3] for x in full[i:i + 2] if x[3] is not None]
    out["resolution"] = max(res) if res else None  # what the two levels' own averaging cannot resolve
    a1, a2 = full[i][2], full[i + 1][2]
    if a1 is not None and a2 is not None:  # the same crossing in the water held (the sweep's control)
        out["water"] = a1 + w * (a2 - a1)
    out["direction"] = "plunging to streaming" if above[0] else "streaming to plunging"
    start, end = (1.0, 0.0) if above[0] else (0.0, 1.0)
    lo = max((k for k in range(crossings[0] + 1) if pts[k][1] == start), default=None)
    hi = min((k for k in range(i + 1, len(pts)) if pts[k][1] == end), default=None)
    if lo is not None and hi is not None:
        span = [q for q, _ in pts[lo:hi + 1]]
        out["band"] = [min(span), max(span)]
        out["band_width"] = out["band"][1] - out["band"][0]
        out["band_levels_between"] = hi - lo - 1
    return out


def hysteresis(rising: list[float | None], falling: list[float | None], floor: float = 0.0) -> dict:
    """The rising and falling transitions (one a repeat) against the scatter over repeats, and at
    least ``floor`` (what the levels' own averaging cannot resolve)."""
    r = [q for q in rising if q is not None]
    f = [q for q in falling if q is not None]
    out = {"rising_mean": float(np.mean(r)) if r else None, "falling_mean": float(np.mean(f)) if f else None,
           "rising_spread": float(np.ptp(r)) if len(r) > 1 else None,
           "falling_spread": float(np.ptp(f)) if len(f) > 1 else None, "gap": None, "scatter": None, "verdict": None}
    if r and f:
        out["gap"] = out["rising_mean"] - out["falling_mean"]
    spreads = [s for s in (out["rising_spread"], out["falling_spread"]) if s is not None]
    if spreads:
        out["scatter"] = max(spreads)
    if out["gap"] is None:
        out["verdict"] = "no transition on one branch"
    elif out["scatter"] is None:
        out["verdict"] = "scatter not measured (one repeat)"
    else:  # a gap of round-off (both branches crossing between the same two levels) is no gap
        gap = abs(out["gap"])
        out["bound"] = max(out["scatter"], floor)
        out["verdict"] = "hysteresis" if gap > out["bound"] and gap > 1e-9 * abs(out["rising_mean"]) else \
            "none beyond the scatter"
    return out


def discharge_loop(repeats: list[dict]) -> dict:
    """Qt at each level of water on the rising and on the falling branch (means over repeats): a
    pool that holds two flows for one water passes two discharges.  Each water's gap is held
    against its own bound: the larger spread of either branch's Qt there over the repeats, and at
    least twice what the two levels' own averaging cannot resolve (``Qt_resolution``: standard
    error or drift; two sigma of a difference).  The verdict: two discharges where some water's gap
    passes its bound (the largest such gap reported), else none beyond the scatter."""
    at: dict[float, dict[str, list]] = {}
    for rp in repeats:
        for side in ("rising", "falling"):
            lv = rp[side]["levels"][(1 if side == "falling" else 0):]  # the falling side's first is the top
            for x in lv:
                if x.get("Qt") is not None and x.get("water_area") is not None:
                    at.setdefault(round(x["water_area"], 3), {"rising": [], "falling": []})[side].append(
                        (x["Qt"], x.get("Qt_resolution")))
    rows, repeated = [], False
    for w, v in sorted(at.items()):
        if not (v["rising"] and v["falling"]):
            continue
        r, f = np.mean([q for q, _ in v["rising"]]), np.mean([q for q, _ in v["falling"]])
        spread = [float(np.ptp([q for q, _ in qs])) for qs in v.values() if len(qs) > 1]
        repeated |= bool(spread)
        res = [e for _, e in v["rising"] + v["falling"] if e is not None]
        floor = 2 * math.sqrt(2) * max(res) if res else 0.0
        rows.append({"water": w, "Qt_rising": float(r), "Qt_falling": float(f), "gap": float(f - r),
                     "scatter": max(spread) if spread else None, "averaging_floor": floor,
                     "bound": max(max(spread) if spread else 0.0, floor)})
    out = {"levels": rows, "largest": None, "verdict": None}
    if not rows:
        return out
    beyond = [r for r in rows if abs(r["gap"]) > r["bound"]]
    out["largest"] = max(beyond or rows, key=lambda r: abs(r["gap"]))
    if not repeated:
        out["verdict"] = "scatter not measured (one repeat)"
    else:
        out["verdict"] = "two discharges for one water" if beyond else "none beyond the scatter"
    return out


def _floor(repeats: list[dict], key: str) -> float:
    """Two sigma of a difference of two transitions whose levels resolve Qt to their ``resolution``."""
    res = [rp[side][key].get("resolution") for rp in repeats for side in ("rising", "falling")]
    res = [r for r in res if r is not None]
    return 2 * math.sqrt(2) * max(res) if res else 0.0


def gather_map(branches: list[dict]) -> dict:
    """Per solver and slope: each repeat's branches, transitions and the hysteresis verdict."""
    groups: dict[tuple, list[dict]] = {}
    for b in branches:
        spec = b["branch"]
        groups.setdefault((spec["solver"], spec["slope"]), []).append(b)
    rows = []
    for (solver, slope), bs in sorted(groups.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
        repeats = []
        for lv in (lv for b in bs for lv in b["levels"]):
            if lv.get("Qt_resolution") is None and lv.get("run"):  # a level measured before the key was kept
                lv["Qt_resolution"] = _resolution_of(Path(lv["run"]))
        for b in sorted(bs, key=lambda b: b["branch"]["repeat"]):
            sides = {side: ordered(b["levels"], side) for side in ("rising", "falling")}
            repeats.append({"repeat": b["branch"]["repeat"], "status": b["status"], "error": b.get("error"),
                            **{side: {"transition": transition(lv),
                                      "surface_transition": transition(lv, surface_fraction),
                                      "levels": [_level_row(x) for x in lv]}
                               for side, lv in sides.items()}})
        h = hysteresis([rp["rising"]["transition"]["Qt"] for rp in repeats],
                       [rp["falling"]["transition"]["Qt"] for rp in repeats], _floor(repeats, "transition"))
        hs = hysteresis([rp["rising"]["surface_transition"]["Qt"] for rp in repeats],
                        [rp["falling"]["surface_transition"]["Qt"] for rp in repeats],
                        _floor(repeats, "surface_transition"))
        hw = hysteresis([rp["rising"]["transition"]["water"] for rp in repeats],
                        [rp["falling"]["transition"]["water"] for rp in repeats])
        disagree = [(rp["repeat"], side, x["level"]) for rp in repeats for side in ("rising", "falling")
                    for x in rp[side]["levels"] if x["floor_says"] and x["surface"]
                    and x["floor_says"] != "between" and (x["floor_says"] == "plunging") != (x["surface"] == "nappe")]
        rows.append({"solver": solver, "slope": slope, "repeats": repeats, "hysteresis": h, "surface_hysteresis": hs,
                     "water_hysteresis": hw, "discharge_loop": discharge_loop(repeats),
                     "disagreeing_levels": disagree,
                     "disagreeing_windows": sum(len(lv.get("disagreeing_windows") or []) for b in bs
                                                for lv in b["levels"]),
                     "windows": sum(len(lv.get("windows") or []) for b in bs for lv in b["levels"])})
    return {"groups": rows, "Qt_plunging_limit": QT_PLUNGING_LIMIT, "references": _references()}


def _references() -> dict:
    """validation/rajaratnam_1988_regime.csv: the bound and the seed's pools, by case."""
    return regime_references()


def _resolution_of(run: Path) -> float | None:
    for name in ("fishway.json", "summary.json"):  # the MPS run's measures, the interFoam case's
        if (run / name).exists():
            try:
                return qt_resolution(read_json(run / name, "a level's measures"))
            except RunFileError:
                return None
    return None


def _level_row(lv: dict) -> dict:
    keys = ("branch", "level", "extension", "water_area", "q_crest", "Qt", "Qt_resolution", "R", "regime",
            "plunging_fraction",
            "regime_over_time", "nappe_fraction", "window_s", "steady_state", "disagreeing_windows", "wall_time_s",
            "folder")
    row = {k: lv.get(k) for k in keys}
    row["windows"] = [{k: w.get(k) for k in ("start_s", "end_s", "R", "regime", "surface", "agree")}
                      for w in lv.get("windows") or []]
    f, s = level_fraction(lv), surface_fraction(lv)
    row["floor_says"] = None if f is None else "plunging" if f > HALF else "streaming" if f < HALF else "between"
    row["surface"] = None if s is None else "nappe" if s >= HALF else "surface_jet"
    row["surface_over_window"] = lv.get("surface_over_window")
    return row


def _transition_cell(t: dict) -> str:
    if t["Qt"] is None:
        return t.get("why", "-")
    extra = f", {t['crossings']} crossings" if t["crossings"] > 1 else ""
    return f"{t['Qt']:.3f} (between {t['bracket'][0]:.3f} and {t['bracket'][1]:.3f}{extra})"


def _area(v) -> str:
    return "-" if v is None else f"{v:.4f}"


def _qt(v) -> str:
    """A Qt (or a difference of two) to three decimals, '-' where there is none."""
    return "-" if v is None else f"{v:.3f}"


def _slope_text(s: float) -> str:
    return f"1/{1 / s:.3g}" if s > 0 else "0"


def map_picture(gathered: dict, path) -> None:
    """Qt (log axis) against slope, one panel a solver: each level a marker coloured by its plunging
    fraction (rising up, falling down; repeats a little higher), each branch's transition a bar
    (solid: floor flow, dashed: surface), the 0.25 bound and the seed's plunging pool."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    plt = pyplot()
    solvers = sorted({g["solver"] for g in gathered["groups"]}) or ["-"]
    fig, axes = plt.subplots(1, len(solvers), figsize=(5.0 * len(solvers) + 1.2, 3.8), sharey=True, sharex=True,
                             squeeze=False)
    slopes = sorted({g["slope"] for g in gathered["groups"]})
    sc = None
    for ax, solver in zip(axes[0], solvers, strict=True):
        for g in (g for g in gathered["groups"] if g["solver"] == solver):
            y0 = slopes.index(g["slope"])
            for rp in g["repeats"]:
                for side, dy, marker in (("rising", 0.14, "^"), ("falling", -0.14, "v")):
                    lv = [x for x in rp[side]["levels"] if x["Qt"] is not None]
                    f = [level_fraction(x) for x in lv]
                    yy = y0 + dy + (0.08 if dy > 0 else -0.08) * rp["repeat"]
                    sc = ax.scatter([x["Qt"] for x in lv], [yy] * len(lv), c=[np.nan if v is None else v for v in f],
                                    cmap="coolwarm_r", vmin=0, vmax=1, marker=marker, s=30, edgecolors="k",
                                    linewidths=0.3)
                    for key, style in (("transition", "-"), ("surface_transition", "--")):
                        t = rp[side][key]["Qt"]
                        if t is not None:
                            ax.plot([t, t], [yy - 0.07, yy + 0.07], color="k", lw=1.4, ls=style)
        ax.axvline(gathered["Qt_plunging_limit"], color="0.4", ls=":", lw=1)
        ax.text(gathered["Qt_plunging_limit"], len(slopes) - 0.45, " Qt = 0.25 (Rajaratnam et al. 1988)", fontsize=7,
                color="0.3")
        seed = gathered["references"].get("seed_plunging")  # the seed's streaming pool is another pool (P 0.54 m)
        near = [k for k, s in enumerate(slopes) if seed and seed["slope"] and abs(s - seed["slope"]) < 1e-6]
        if near:
            ax.scatter([seed["Qt"]], [near[0]], marker="*", s=110, facecolors="none", edgecolors="k",
                       label=f"the seed's plunging pool (Qt {seed['Qt']:g})")
            ax.legend(fontsize=7, loc="lower right")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("Qt = q / (S Lp^1.5 sqrt(g))")
        ax.set_title(f"{solver}: rising (^) and falling (v) levels", fontsize=9)
        ax.set_yticks(range(len(slopes)), [_slope_text(s) for s in slopes])
        ax.set_ylim(-0.6, len(slopes) - 0.3)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("slope S")
    if sc is not None:
        fig.colorbar(sc, ax=axes[0].tolist(), label="plunging fraction; bars: transition (- floor, -- surface)")
    save_png(fig, path)


def report_markdown(gathered: dict, span: dict, settings: dict) -> str:
    """The regime map's report (``results/regime_map/report.md``)."""
    lines = ["# Regime map: plunging, transitional and streaming pools across discharge and slope", "",
             "Each branch raises the water held by the periodic pool level by level from a plunging state to a "
             "streaming one and lowers it back; every level starts from the developed state of the one before, "
             f"with {settings['area_step']:g} m^2 per unit width of water added or removed in the downstream half "
             f"of the pool (L/2 < x < L - t_w). First level: {settings['base_fill']:g} m of still water, "
             f"{settings['base_time']:g} s from rest; later levels {settings['level_time']:g} s each (a level whose "
             "flow drifts over its window continued once at the same water). The regime of a level: the share of its "
             "windows (two flow-through times each) whose floor flow plunges (R >= 0.05; streams at R <= 0.02); the "
             "surface's shape (nappe or surface jet) is the independent second indicator. Method and bounds: "
             "docs/regime_map.md.", "",
             f"Pool: L = {settings['pool_length']:g} m, P = {settings['weir_height']:g} m, t_w = "
             f"{settings['weir_thickness']:g} m; spacing {settings['resolution']:g} m in both solvers.", "",
             "## Transition per solver, slope and branch", "",
             "By the floor flow (the plunging fraction crossing 1/2; the band from the last level that plunges in "
             "every window to the first that streams in every window) and, independently, by the surface (the "
             "nappe fraction crossing 1/2).", "",
             "| solver | slope | repeat | rising: floor flow | band | surface | falling: floor flow | band | surface |",
             "|---|---|---:|---|---|---|---|---|---|"]
    for g in gathered["groups"]:
        for rp in g["repeats"]:
            cells = []
            for side in ("rising", "falling"):
                t, ts = rp[side]["transition"], rp[side]["surface_transition"]
                band = f"{t['band'][0]:.3f}-{t['band'][1]:.3f} (width {t['band_width']:.3f})" if t["band"] \
                    else "-"
                cells += [_transition_cell(t), band, _transition_cell(ts)]
            note = "" if rp["status"] == "completed" else \
                f" ({rp['status']}{': ' + rp['error'] if rp['error'] else ''})"
            lines.append(f"| {g['solver']} | {_slope_text(g['slope'])} | {rp['repeat']}{note} | " + " | ".join(cells)
                         + " |")
    lines += ["", "## Hysteresis", "",
              "The rising and the falling transitions (means over the repeats) against the scatter: the "
              "largest spread of either over the repeats.", "",
              "| solver | slope | indicator | rising mean | falling mean | gap (rising - falling) "
              "| scatter over repeats | verdict |",
              "|---|---|---|---:|---:|---:|---:|---|"]
    for g in gathered["groups"]:
        for name, h in (("floor flow", g["hysteresis"]), ("surface", g["surface_hysteresis"])):
            lines.append(f"| {g['solver']} | {_slope_text(g['slope'])} | {name} | {_qt(h['rising_mean'])} | "
                         f"{_qt(h['falling_mean'])} | {_qt(h['gap'])} | {_qt(h['scatter'])} | {h['verdict']} |")
    lines += ["", "The same in the water the pool holds at the floor flow's transition (m^2 per unit width; the "
              "sweep's control, the same levels on both branches; Qt jumps where a pool switches, the water does "
              "not):", "", "| solver | slope | rising | falling | gap | scatter over repeats | verdict |",
              "|---|---|---:|---:|---:|---:|---|"]
    for g in gathered["groups"]:
        h = g["water_hysteresis"]
        lines.append(f"| {g['solver']} | {_slope_text(g['slope'])} | {_area(h['rising_mean'])} | "
                     f"{_area(h['falling_mean'])} | {_area(h['gap'])} | {_area(h['scatter'])} | {h['verdict']} |")
    lines += ["", "### The discharge at the same water on the two branches", "",
              "A pool that keeps the flow it has (hysteresis) passes another discharge at the same water when the "
              "water falls than when it rose (Kamula 2001: near the transition the depth can take two values for "
              "one discharge).", "",
              "| solver | slope | water (m^2) of the largest gap (beyond its bound, if any) | Qt rising | Qt falling "
              "| falling / rising | its bound: repeats' scatter, levels' own resolution | verdict |",
              "|---|---|---:|---:|---:|---:|---:|---|"]
    for g in gathered["groups"]:
        d = g["discharge_loop"]
        big = d["largest"]
        if big is None:
            lines.append(f"| {g['solver']} | {_slope_text(g['slope'])} | - | - | - | - | - | no level on both "
                         "branches |")
            continue
        lines.append(f"| {g['solver']} | {_slope_text(g['slope'])} | {_area(big['water'])} | {_qt(big['Qt_rising'])} | "
                     f"{_qt(big['Qt_falling'])} | {big['Qt_falling'] / big['Qt_rising']:.2f} | {_qt(big['scatter'])}, "
                     f"{_qt(big['averaging_floor'])} | {d['verdict']} |")
    lines += ["", "## Against the published bound and the seed", ""]
    lines += comparison_lines(gathered)
    lines += ["", "## Where the two indicators disagree", ""]
    for g in gathered["groups"]:
        levels = ", ".join(f"repeat {r} {side} {k}" for r, side, k in g["disagreeing_levels"]) or "none"
        lines.append(f"- {g['solver']}, slope {_slope_text(g['slope'])}: {g['disagreeing_windows']} of "
                     f"{g['windows']} windows where the floor flow and the surface shape name different regimes; "
                     f"levels whose floor flow and surface disagree: {levels}.")
    lines += ["", "![regime map](regime_map.png)", "", "## Levels", "",
              "| solver | slope | repeat | branch | level | water (m^2) | q (m^2/s) | Qt | plunging fraction | regime "
              "| surface | window (s) | settled |", "|---|---|---:|---|---:|---:|---:|---:|---:|---|---|---:|---|"]
    for g in gathered["groups"]:
        for rp in g["repeats"]:
            for side in ("rising", "falling"):
                for lv in rp[side]["levels"][(1 if side == "falling" else 0):]:
                    st = lv["steady_state"] or {}
                    lines.append(
                        f"| {g['solver']} | {_slope_text(g['slope'])} | {rp['repeat']} | {side} | {lv['level']}"
                        f"{'+' if lv.get('extension') else ''} | {value_text(lv['water_area'], '-')} | "
                        f"{value_text(lv['q_crest'], '-')} | {_qt(lv['Qt'])} | "
                        f"{value_text(lv['plunging_fraction'], '-')} | "
                        f"{lv['regime_over_time'] or lv['regime'] or '-'} | "
                        f"{lv['surface'] or '-'} | {value_text(lv['window_s'], '-')} | {st.get('settled')} |")
    if span:
        lines += ["", f"Sweep: {span.get('sweep_span_s', 0) / 3600:.2f} h from the first level's start to the last's "
                      f"end, {span.get('cases_elapsed_sum_s', 0) / 3600:.2f} core-hours in the levels."]
    return "\n".join(lines) + "\n"


def comparison_lines(gathered: dict) -> list[str]:
    """Each solver's transitions beside the 0.25 bound and the seed's two pools."""
    refs = gathered["references"]
    seed_p, seed_s = refs["seed_plunging"]["Qt"], refs["seed_streaming"]["Qt"]
    out = [f"Rajaratnam, Katopodis & Mainali (1988): plunging below Qt = {gathered['Qt_plunging_limit']:g}, one line "
           f"for every slope. The seed: a plunging pool at Qt = {seed_p:g} (slope 1/10, this pool) and a streaming "
           f"one at Qt = {seed_s:g} (slope 1/15, with a taller weir, P = 0.54 m: not this pool)."]
    limit = gathered["Qt_plunging_limit"]
    for g in gathered["groups"]:
        parts = []
        for name, h in (("the floor flow", g["hysteresis"]), ("the surface", g["surface_hysteresis"])):
            means = sorted({round(m, 3) for m in (h["rising_mean"], h["falling_mean"]) if m is not None})
            if not means:
                parts.append(f"by {name}: no transition within the levels run")
                continue
            lo, hi = means[0], means[-1]
            rel = "above" if lo > limit else "below" if hi < limit else "around"
            at = f"{lo:.3f}" if lo == hi else f"{lo:.3f}-{hi:.3f} (rising and falling means)"
            times = f"{lo / limit:.2f}x" if lo == hi else f"{lo / limit:.2f}-{hi / limit:.2f}x"
            parts.append(f"by {name} at Qt {at}, {rel} the 0.25 bound" + (f" ({times} it)" if rel == "above" else ""))
        out.append(f"- {g['solver']}, slope {_slope_text(g['slope'])}: " + "; ".join(parts) + ".")
    return out
