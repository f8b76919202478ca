"""The hard-case suite: every hard case against every stabilisation option, its measures and its report.

Cases (docs/hard_cases.md): the dam break onto a wall with pressure sensors (Lobovsky et al. 2014), a
still tank for 20 s, a column released into a shallow layer, the plunging fishway at its d0 and at
half of it, and the dam break at three spacings against Martin & Moyce (1952).  Options are scene
overrides on top of each case's own numerics (``OPTIONS``).

Every row carries the same soundness figures (``compare._sweep.soundness``) and one noise figure,
``pressure_noise``: the time-mean RMS, over the fluid particles in the PPE, of a particle's pressure
minus the w-weighted mean of its neighbours' (``mps._diagnostics.pressure_noise``), divided by
rho g H, H the case's water depth scale (``HardCase.depth``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np

from fishway import atomic_write, best_release_shift, pyplot, read_csv_rows, save_png

from ._sweep import ROOT, RUNAWAY, Case, soundness

_STABLE = "numerics.gradient='cmps'", "numerics.source='error_compensating'", "numerics.laplacian='higher_order'"
_PLAIN = ("numerics.regularisation=[]",)
_DS = ("numerics.regularisation=['dynamic_stabilisation']",)

OPTIONS: dict[str, tuple[str, ...]] = {
    "default": (),
    "plain": _PLAIN,
    "cmps": ("numerics.gradient='cmps'", *_PLAIN),
    "hs": ("numerics.source='higher_order'", *_PLAIN),
    "ecs": ("numerics.source='error_compensating'", *_PLAIN),
    "hl": ("numerics.laplacian='higher_order'", *_PLAIN),
    "shifting": ("numerics.regularisation=['shifting']",),
    "cmps_hs_hl_ecs": (*_STABLE, *_PLAIN),
    "cmps_hs_hl_ecs_gc": (*_STABLE, "numerics.gradient_correction=true", *_PLAIN),
    "cmps_hs_hl_ecs_ds": (*_STABLE, *_DS),
    "cmps_hs_hl_ecs_shifting": (*_STABLE, "numerics.regularisation=['shifting']"),
}
"""The stabilised MPS family and the combinations people use (ECS contains HS: its source is HS's
plus the error-compensating terms).  'default' is each case's scene as it stands, which regularises
by DS; 'plain' is the scene without DS (the scenes' numerics before DS became the default), and every
other option names its own regularisation, so that each differs from 'plain' by what it names alone."""


@dataclass(frozen=True)
class HardCase:
    name: str
    scene: str
    spacings: tuple[float, ...]
    """d0 of each run (m); every option runs at each, except ``default_only``'s."""
    end_time: float
    depth: float
    """H of the noise scale rho g H (m): the initial water depth (column height for a column)."""
    frames: bool = False
    default_only: tuple[float, ...] = ()
    """Spacings run with the default option alone (the costly ones)."""
    sets: tuple[str, ...] = ()
    """Overrides of the case itself (before the option's)."""
    max_steps: int = 0
    """A run past this many steps is stopped as a runaway (about 3-6 times what the sound runs take;
    the 5 mm plunging run, twice finer, gets twice)."""

    @property
    def runaway_speed(self) -> float:
        """m/s: a run whose fastest particle passes ``RUNAWAY_SPEED`` sqrt(2 g H) is stopped as a runaway."""
        return RUNAWAY_SPEED * math.sqrt(2 * G * self.depth)


RUNAWAY_SPEED = 4.0
"""The runaway speed in free-fall speeds sqrt(2 g H) from the case's depth scale: 1.4 times the fastest
sound run's (2.9, the dam break a/20 with shifting; Lobovsky's run-up jet with CMPS 2.8), and passed
by every blow-up of the suite well before its time step collapsed
(docs/notes/2026-12-23-stabilised-family-stability.md)."""
G = 9.81
"""m/s^2, the free-fall speed's g."""

A = 0.146
"""m, the dam break's column width (scenes/dam_break.toml)."""

CASES = (
    HardCase("lobovsky", "scenes/lobovsky.toml", (0.006,), 1.2, 0.3, frames=True, max_steps=40_000),
    HardCase("still_tank", "scenes/still_tank.toml", (0.01,), 20.0, 0.2, max_steps=60_000),
    HardCase("column_on_layer", "scenes/column_on_layer.toml", (0.005,), 1.0, 0.4, frames=True, max_steps=40_000),
    HardCase("plunging", "scenes/plunging.toml", (0.01,), 8.0, 0.18, default_only=(0.005,),
             sets=("fishway.developed_from=4.0",), max_steps=60_000),
    HardCase("dam_break", "scenes/dam_break.toml", (A / 20, A / 30, A / 40), 0.6, 2 * A, max_steps=40_000),
)
QUICK = {"lobovsky": ((0.02,), 0.05, ()), "still_tank": ((0.02,), 0.2, ()), "column_on_layer": ((0.02,), 0.05, ()),
         "plunging": ((0.02,), 0.3, ("fishway.developed_from=0.1",)), "dam_break": ((A / 6, A / 8), 0.05, ())}
"""``--quick``: coarse, short versions of every case (spacings, end time, extra overrides)."""


def plan(quick: bool = False, options: tuple[str, ...] | None = None) -> list[Case]:
    """Every case at every spacing with every option (and the default-only spacings)."""
    names = tuple(OPTIONS) if options is None else options
    cases = []
    for hc in CASES:
        spacings, end, quick_sets = QUICK[hc.name] if quick else (hc.spacings, hc.end_time, ())
        extra = () if quick else hc.default_only
        for d0 in (*spacings, *extra):
            for opt in names if d0 in spacings else ("default",):
                sets = (*(quick_sets or hc.sets), *OPTIONS[opt])
                budget = hc.max_steps * (2 if d0 < min(spacings) else 1)
                cases.append(Case(hc.name, "mps", hc.scene, d0, end, sets=sets, option=opt, label=hc.name,
                                  frames=hc.frames and not quick, max_steps=0 if quick else budget,
                                  max_speed=hc.runaway_speed))
    return cases


# ---------------------------------------------------------------------------------------------
# Measures of one run.

_BLOW_UP = ("blew up", "non-finite", "time step collapsed", "pressure solve failed", RUNAWAY)


def status_of(result: dict) -> str:
    """'ok': completed and sound; 'unsound': completed with particles lost, inside walls, non-finite or
    unconverged solves; 'blew_up': stopped by a blow-up (non-finite state, time step collapse, a solve
    that failed or did not converge, a runaway past the case's steps); 'failed': any other error."""
    if result["status"] != "completed":
        err = result.get("error", "")
        return "blew_up" if any(k in err for k in (*_BLOW_UP, "did not converge")) else "failed"
    bad = (result.get("lost_particles", 0), result.get("wall_penetrations", 0), result.get("nan_rows", 0),
           result.get("ppe_failures", 0))
    return "ok" if not any(bad) else "unsound"


def _rows(result: dict) -> list[dict]:
    run = Path(result.get("folder", "")) / "run" / "series.csv"
    return read_csv_rows(run, "a hard case's series") if run.exists() else []


def _case_of(name: str) -> HardCase:
    return next(h for h in CASES if h.name == name)


def row(result: dict) -> dict:
    """One summary row: the case, the option, cost, soundness, noise and status (blown-up runs read
    their partial run folder)."""
    c = result["case"]
    hc = _case_of(c["group"])
    rows = _rows(result)
    rho = 997.0 if hc.name == "lobovsky" else 1000.0
    if result["status"] != "completed" and rows:  # what the run wrote before it stopped
        result = {**soundness(rows), **result}
    summary = _summary(result)
    noise = result.get("pressure_noise_pa")
    return {
        "case": hc.name,
        "option": c["option"],
        "d0": c["resolution"],
        "wall_seconds": result.get("wall_time_s", summary.get("wall_time_s")),
        "particles": result.get("particles", (summary.get("particles") or {}).get("fluid")),
        "steps": result.get("steps", summary.get("steps")),
        "nan_steps": int(result.get("nan_rows", 0)) + (1 if "non-finite" in result.get("error", "") else 0),
        "lost_particles": result.get("lost_particles"),
        "wall_penetrations": result.get("wall_penetrations"),
        "unconverged_solves": result.get("ppe_failures", (summary.get("ppe") or {}).get("failures")),
        "pressure_noise": None if noise is None else noise / (rho * 9.81 * hc.depth),
        "reached_s": float(rows[-1]["t"]) if rows else None,
        "status": status_of(result),
        "error": result.get("error", ""),
    }


def _summary(result: dict) -> dict:
    path = Path(result.get("folder", "")) / "run" / "summary.json"
    try:
        return json.loads(path.read_text()) if path.exists() else {}
    except (OSError, ValueError):
        return {}


# ---------------------------------------------------------------------------------------------
# Lobovsky et al. (2014): the sensors against the measured peaks and sensor 2's measured history.

SENSORS = ("p1", "p2", "p3", "p4")
SAMPLE_S = 5.0e-4
"""The sensors' sampling of scenes/lobovsky.toml (its run.output_interval)."""


def lobovsky_reference() -> dict:
    """Table 2's peaks (Pa; mbar x 100) and Fig. 31's sensor-2 history (t*, p* percentiles)."""
    data = ROOT / "validation"
    peaks = [r for r in csv.DictReader(io.StringIO(_strip(data / "lobovsky_2014_h300_peaks.csv")))]
    hist = np.loadtxt(io.StringIO(_strip(data / "lobovsky_2014_h300_sensor2_history.csv")), delimiter=",",
                      skiprows=1)
    median = hist[:, 2]
    k = int(np.argmax(median))
    return {
        "peaks_pa": [{"sensor": f"p{r['sensor']}", "height_m": float(r["height_m"]),
                      "median": 100 * float(r["median_mbar"]), "low": 100 * float(r["p2_5_mbar"]),
                      "high": 100 * float(r["p97_5_mbar"])} for r in peaks],
        "history": hist,
        "p2_peak_t_star": float(hist[k, 0]),
        "p2_peak_p_star": float(median[k]),
        "p2_arrival_t_star": float(hist[np.argmax(median > 0.05), 0]),
    }


def _strip(path: Path) -> str:
    return "\n".join(line for line in path.read_text().splitlines() if line and not line.startswith("#"))


def lobovsky_measures(rows: list[dict], depth: float = 0.3, g: float = G, rho: float = 997.0) -> dict:
    """Each sensor's peak (Pa) and its time (s and t* = t sqrt(g/H)) over the run, the time sensor 2
    first reads above 0.05 rho g H, and sensor 2's history against the measured median (RMS of
    p* - median over t* <= the last sample, and inside the 2.5-97.5 % band's share)."""
    t = np.array([r["t"] for r in rows], float)
    scale = math.sqrt(g / depth)
    p2 = np.array([r["p2"] for r in rows], float) / (rho * g * depth)
    arrived = np.nonzero(p2 > 0.05)[0]
    out = {}
    for s in SENSORS:
        p = np.array([r[s] for r in rows], float)
        k = int(np.argmax(p))
        # A run stopped before the surge reached the wall has no peak to compare.
        out[s] = ({"peak_pa": float(p[k]), "peak_t": float(t[k]), "peak_t_star": float(t[k] * scale)} if len(arrived)
                  else {"peak_pa": None, "peak_t": None, "peak_t_star": None})
    ref = lobovsky_reference()
    ts = t * scale
    out["p2_arrival_t_star"] = float(ts[arrived[0]]) if len(arrived) else None
    h = ref["history"]
    sel = h[:, 0] <= ts[-1]
    if sel.any():
        sim = np.interp(h[sel, 0], ts, p2)
        out["p2_history_rms"] = float(np.sqrt(np.mean((sim - h[sel, 2]) ** 2)))
        out["p2_in_band"] = float(np.mean((sim >= h[sel, 1]) & (sim <= h[sel, 3])))
    return out


def write_pressure_csv(rows: list[dict], path: Path) -> None:
    """t (s) and p1..p4 (Pa), one line a sample."""
    lines = ["t," + ",".join(SENSORS)]
    lines += [f"{r['t']:.6g}," + ",".join(f"{r[s]:.6g}" for s in SENSORS) for r in rows]
    atomic_write(path, "\n".join(lines) + "\n")


# ---------------------------------------------------------------------------------------------
# Case-specific figures.


def still_measures(rows: list[dict]) -> dict:
    """Means over the last quarter of the run, and drift: the change of the water level and of the
    floor pressure error from the first quarter to the last (after t = 0)."""
    rows = [r for r in rows if r["t"] > 0]
    if len(rows) < 4:
        return {}
    q = max(len(rows) // 4, 1)
    first, last = rows[:q], rows[-q:]

    def mean(rs, k):
        return float(np.mean([r[k] for r in rs]))

    return {
        "floor_pressure_error": mean(last, "floor_pressure_error"),
        "floor_pressure_noise": mean(last, "floor_pressure_noise"),
        "surface_flatness_m": mean(last, "surface_flatness"),
        "velocity_noise": mean(last, "velocity_noise"),
        "level_drift_m": mean(last, "water_level") - mean(first, "water_level"),
        "floor_error_drift": mean(last, "floor_pressure_error") - mean(first, "floor_pressure_error"),
    }


def dam_break_measures(result: dict) -> dict:
    """The front's RMS error against Martin & Moyce (T <= 3, raw and with the fixed release shift), the
    release shift that fits best and the RMS left after it (``best_release_shift``: what the shift
    removes is the release, what is left the front's motion), and the residual column height at the
    last row (m)."""
    out = {k: result.get(k) for k in ("front_error_rms_a", "front_error_rms_a_shifted")}
    rows = _rows(result)
    if rows and "front_x" in rows[-1]:
        best = best_release_shift(np.array([r["t"] for r in rows], float),
                                  np.array([r["front_x"] for r in rows], float), A)
        out["best_release_shift_T"], out["front_error_rms_a_best_shift"] = best["shift"], best["rms"]
    if rows and "column_height" in rows[-1]:
        out["residual_height_m"] = float(rows[-1]["column_height"])
    return out


def converges(errors: list[tuple[float, float]]) -> bool | None:
    """Whether the front error falls as d0 falls over the spacings run (None with fewer than two)."""
    e = [err for _, err in sorted(errors, reverse=True) if err is not None and not math.isnan(err)]
    if len(e) < 2:
        return None
    return all(b < a for a, b in zip(e, e[1:], strict=False))  # neighbours in order: one shorter


# ---------------------------------------------------------------------------------------------
# The summary, the report and its pictures.


def analyse(results: list[dict], out: Path) -> dict:
    """summary.json's content: one row per case, spacing and option, with the case's own figures;
    the Lobovsky sensor files written on the way."""
    rows = []
    for res in results:
        r = row(res)
        series = _rows(res)
        if r["case"] == "lobovsky" and series and "p1" in series[0]:
            write_pressure_csv(series, out / "lobovsky" / r["option"] / "pressure.csv")
            r["lobovsky"] = lobovsky_measures(series)
        elif r["case"] == "still_tank" and series:
            r["still_tank"] = still_measures(series)
        elif r["case"] == "dam_break":
            r["dam_break"] = dam_break_measures(res)
        elif r["case"] == "plunging" and res["status"] == "completed":
            r["plunging"] = {k: res.get(k) for k in ("q_crest", "Qt", "regime", "R")}
        rows.append(r)
    conv = {}
    for opt in OPTIONS:
        errs = [(r["d0"], (r.get("dam_break") or {}).get("front_error_rms_a")) for r in rows
                if r["case"] == "dam_break" and r["option"] == opt and r["status"] in ("ok", "unsound")]
        conv[opt] = converges(errs)
    ref = lobovsky_reference()
    return {"cases": rows, "dam_break_error_falls": conv,
            "lobovsky_reference": {"peaks_pa": ref["peaks_pa"], "p2_peak_t_star": ref["p2_peak_t_star"],
                                   "p2_peak_p_star": ref["p2_peak_p_star"],
                                   "p2_arrival_t_star": ref["p2_arrival_t_star"]},
            "ranking": ranking(rows)}


def ranking(rows: list[dict]) -> list[dict]:
    """Options sound on every case they ran, by noise per unit of wall time against the default: the
    geometric mean over the cases (at their first spacing) of (noise / default noise) x (wall time /
    default wall time), with the dam break's front error and Lobovsky's sensor-1 peak error beside."""
    first = {h.name: h.spacings[0] for h in CASES}
    base = {r["case"]: r for r in rows if r["option"] == "default" and math.isclose(r["d0"], first[r["case"]])}
    out = []
    for opt in OPTIONS:
        mine = [r for r in rows if r["option"] == opt]
        if not mine:
            continue
        sound = all(r["status"] == "ok" for r in mine)
        logs = []
        for r in mine:
            b = base.get(r["case"])
            if b is None or not math.isclose(r["d0"], first[r["case"]]) or r["status"] != "ok" or b["status"] != "ok":
                continue
            if r["pressure_noise"] and b["pressure_noise"] and r["wall_seconds"] and b["wall_seconds"]:
                logs.append(math.log(r["pressure_noise"] / b["pressure_noise"] * r["wall_seconds"] / b["wall_seconds"]))
        db = [(r.get("dam_break") or {}).get("front_error_rms_a") for r in mine if r["case"] == "dam_break"]
        lob = next((r["lobovsky"] for r in mine if r.get("lobovsky")), None)
        peak = lobovsky_reference()["peaks_pa"][0]["median"]
        out.append({"option": opt, "sound_everywhere": sound,
                    "noise_x_time_vs_default": math.exp(sum(logs) / len(logs)) if logs else None,
                    "dam_break_front_rms_a": db,
                    "lobovsky_p1_peak_ratio": lob["p1"]["peak_pa"] / peak if lob and lob["p1"]["peak_pa"] else None})
    return out


def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def report_markdown(an: dict, meta: dict) -> str:
    rows = an["cases"]
    L = ["# Hard cases: every case against every stabilisation option", "",
         f"Machine: {meta.get('machine', '?')}; one numba thread a case, {meta.get('workers', '?')} cases at a time"
         + (" (quick: coarse and short, not the suite's figures)" if meta.get("quick") else "") + "."
         + (f"  The cases ran within {meta['sweep_span_s'] / 60:.1f} minutes (first start to last finish, over "
            f"every call that ran them), {meta['cases_elapsed_sum_s'] / 60:.1f} core-minutes in all, "
            f"{sum(r['wall_seconds'] or 0 for r in an['cases'] if r['status'] != 'ok') / 60:.1f} of them "
            "(the runs' own wall time) in runs that did not end ok." if meta.get("sweep_span_s") else ""),
         "Options are overrides of each case's own numerics (`compare._hard_cases.OPTIONS`); `pressure_noise` is "
         "the time-mean RMS of a particle's pressure minus its neighbours' w-weighted mean, over rho g H "
         "(docs/hard_cases.md).", "",
         "## Every case and option", "",
         "| case | d0 (m) | option | status | wall (s) | particles | NaN | lost | in walls | unconverged | "
         "pressure noise | reached (s) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['case']} | {r['d0']:.4g} | {r['option']} | {r['status']} | {_fmt(r['wall_seconds'])} | "
                 f"{_fmt(r['particles'])} | {_fmt(r['nan_steps'])} | {_fmt(r['lost_particles'])} | "
                 f"{_fmt(r['wall_penetrations'])} | {_fmt(r['unconverged_solves'])} | {_fmt(r['pressure_noise'])} | "
                 f"{_fmt(r['reached_s'])} |")
    bad = [r for r in rows if r["status"] not in ("ok",)]
    if bad:
        L += ["", "Runs that were not sound, and why:", ""]
        L += [f"- {r['case']} d0 {r['d0']:.4g} {r['option']}: {r['status']}"
              + (f" ({r['error']})" if r["error"] else f" (lost {r['lost_particles']}, in walls "
                 f"{r['wall_penetrations']}, unconverged {r['unconverged_solves']})") for r in bad]
    ref = an["lobovsky_reference"]
    lob = [r for r in rows if r.get("lobovsky")]
    if lob:
        L += ["", "## Lobovsky et al. (2014): wall pressure sensors", "",
              "Measured (100 runs, Table 2): peak median and 2.5-97.5 % band; sensor 2's measured history (Fig. 31) "
              f"peaks at t* = {ref['p2_peak_t_star']:.2f} (median p* = {ref['p2_peak_p_star']:.2f}) and first reads "
              f"above 0.05 rho g H at t* = {ref['p2_arrival_t_star']:.2f}; t* = t sqrt(g/H), t from the gate's first "
              "motion (the simulation releases at once, a lead of up to the gate's 0.069 s is expected).", "",
              "| option | " + " | ".join(f"{s} peak (Pa) [t*]" for s in SENSORS)
              + " | p2 arrival t* | p2 RMS vs median (p*) | p2 in band |",
              "|---|" + "---|" * (len(SENSORS) + 3),
              "| measured | " + " | ".join(f"{p['median']:.0f} ({p['low']:.0f}-{p['high']:.0f})"
                                         for p in ref["peaks_pa"])
              + f" | {ref['p2_arrival_t_star']:.2f} | - | - |"]
        for r in lob:
            m = r["lobovsky"]
            L.append(f"| {r['option']} | " + " | ".join(f"{m[s]['peak_pa']:.0f} [{m[s]['peak_t_star']:.2f}]"
                                                      if m[s]["peak_pa"] is not None else "-" for s in SENSORS)
                     + f" | {_fmt(m.get('p2_arrival_t_star'))} | {_fmt(m.get('p2_history_rms'))} | "
                     f"{_fmt(m.get('p2_in_band'))} |")
        L += ["", "![sensor pressures](lobovsky_sensors.png)", "", "![snapshots](lobovsky_snapshots.png)"]
    st = [r for r in rows if r.get("still_tank")]
    if st:
        L += ["", "## Still tank", "",
              "Means over the last quarter of the run; drift from the first quarter to the last.",
              "", "| option | floor p error | floor p noise | surface std (m) | velocity noise | level drift (m) | "
              "floor error drift |", "|---|---|---|---|---|---|---|"]
        for r in st:
            m = r["still_tank"]
            L.append(f"| {r['option']} | {_fmt(m.get('floor_pressure_error'))} | "
                     f"{_fmt(m.get('floor_pressure_noise'))} | "
                     f"{_fmt(m.get('surface_flatness_m'))} | {_fmt(m.get('velocity_noise'))} | "
                     f"{_fmt(m.get('level_drift_m'))} | {_fmt(m.get('floor_error_drift'))} |")
    db = [r for r in rows if r.get("dam_break")]
    if db:
        L += ["", "## Dam break against Martin & Moyce (1952), three spacings", "",
              "RMS of Z = front/a against the measured front for T <= 3 (raw / with the fixed release shift / "
              "after the release shift that fits best, that shift in T in brackets); whether the raw error "
              "falls with d0.  A best shift that grows as d0 falls, with the RMS after it flat, is a release "
              "that converges towards the instantaneous one, which leads the experiment's gate.", "",
              "| option | " + " | ".join(f"a/{A / d:.0f}" for d in CASES[-1].spacings) + " | falls with d0 |",
              "|---|" + "---|" * (len(CASES[-1].spacings) + 1)]
        for opt in OPTIONS:
            mine = {round(r["d0"], 9): r for r in db if r["option"] == opt}
            if not mine:
                continue
            cells = []
            for d in CASES[-1].spacings:
                r = mine.get(round(d, 9))
                m = (r or {}).get("dam_break") or {}
                cells.append(f"{_fmt(m.get('front_error_rms_a'))} / {_fmt(m.get('front_error_rms_a_shifted'))} / "
                             f"{_fmt(m.get('front_error_rms_a_best_shift'))} [{_fmt(m.get('best_release_shift_T'))}]"
                             if r and r["status"] != "blew_up" else (r or {}).get("status", "-"))
            L.append(f"| {opt} | " + " | ".join(cells) + f" | {_fmt(an['dam_break_error_falls'].get(opt))} |")
    pl = [r for r in rows if r.get("plunging")]
    if pl:
        L += ["", "## Plunging fishway (8 s; q over 4-8 s, still developing)", "",
              "| d0 (m) | option | q (m^2/s) | Qt | regime | R |", "|---|---|---|---|---|---|"]
        L += [f"| {r['d0']:.3g} | {r['option']} | {_fmt(r['plunging'].get('q_crest'))} | "
              f"{_fmt(r['plunging'].get('Qt'))} | "
              f"{r['plunging'].get('regime')} | {_fmt(r['plunging'].get('R'))} |" for r in pl]
    L += ["", "## Options by noise per unit of wall time", "",
          "Geometric mean over the cases (first spacing, sound runs) of (noise / default's) x (wall time / "
          "default's): below 1 is less noise per second spent.", "",
          "| option | sound everywhere | noise x time vs default | dam break front RMS (a/20, a/30, a/40) | "
          "Lobovsky p1 peak / measured median |", "|---|---|---|---|---|"]
    for k in an["ranking"]:
        L.append(f"| {k['option']} | {k['sound_everywhere']} | {_fmt(k['noise_x_time_vs_default'])} | "
                 f"{', '.join(_fmt(e) for e in k['dam_break_front_rms_a'])} | {_fmt(k['lobovsky_p1_peak_ratio'])} |")
    L += ["", "![noise against wall time](noise_vs_time.png)", ""]
    return "\n".join(L) + "\n"


def pictures(an: dict, results: list[dict], out: Path) -> None:
    plt = pyplot()
    rows = an["cases"]
    lob = [(r, res) for r, res in zip(rows, results, strict=True) if r.get("lobovsky")]
    if lob:
        ref = lobovsky_reference()
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        scale = math.sqrt(9.81 / 0.3)
        for k, (ax, s) in enumerate(zip(axes.flat, SENSORS, strict=True)):
            p = ref["peaks_pa"][k]
            ax.axhspan(p["low"] / 2934.2, p["high"] / 2934.2, color="0.85", label="measured peak 2.5-97.5 %")
            if s == "p2":
                h = ref["history"]
                ax.fill_between(h[:, 0], h[:, 1], h[:, 3], color="tab:orange", alpha=0.3, lw=0,
                                label="measured history 2.5-97.5 %")
                ax.plot(h[:, 0], h[:, 2], color="tab:orange", lw=1, label="measured median")
            for r, res in lob:
                series = _rows(res)
                t = np.array([x["t"] for x in series]) * scale
                ax.plot(t, np.array([x[s] for x in series]) / (997 * 9.81 * 0.3), lw=0.7, label=r["option"])
            ax.set_title(f"{s} ({p['height_m'] * 1000:.0f} mm above the floor)")
            ax.set_xlim(1.5, 7.0)
            ax.set_ylabel("p / (rho g H)")
        for ax in axes[-1]:
            ax.set_xlabel("t sqrt(g/H)")
        axes.flat[1].legend(fontsize=6, ncol=2)
        fig.suptitle("Lobovsky et al. (2014) dam break, H = 0.3 m: far-wall sensors")
        fig.tight_layout()
        save_png(fig, out / "lobovsky_sensors.png")
        snapshot_panels([res for r, res in lob if r["option"] in ("default", "cmps_hs_hl_ecs")][:2],
                        (0.45, 1.0), out / "lobovsky_snapshots.png", plt, save_png)
    fig, ax = plt.subplots(figsize=(8, 5))
    for name in {r["case"] for r in rows}:
        pts = [(r["wall_seconds"], r["pressure_noise"], r["option"]) for r in rows
               if r["case"] == name and r["status"] == "ok" and r["pressure_noise"] and r["wall_seconds"]]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], label=name, s=14)
            for x, y, opt in pts:
                ax.annotate(opt, (x, y), fontsize=5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time (s, one thread)")
    ax.set_ylabel("pressure noise / (rho g H)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_png(fig, out / "noise_vs_time.png")


def snapshot_panels(results: list[dict], times: tuple[float, ...], path: Path, plt, save_png) -> None:
    """Particles coloured by pressure at the frames nearest ``times``, one row a run."""
    runs = [(res["case"]["option"], Path(res["folder"]) / "run") for res in results]
    runs = [(o, r) for o, r in runs if (r / "frames.pvd").exists()]
    if not runs:
        return
    fig, axes = plt.subplots(len(runs), len(times), figsize=(5 * len(times), 2.6 * len(runs)), squeeze=False)
    for i, (opt, run) in enumerate(runs):
        frames = _pvd(run / "frames.pvd")
        for j, t in enumerate(times):
            ax = axes[i, j]
            tt, rel = min(frames, key=lambda f: abs(f[0] - t))
            m = meshio.read(run / rel)
            fluid = m.point_data["kind"] == 0
            sc = ax.scatter(m.points[fluid, 0], m.points[fluid, 1], c=m.point_data["pressure"][fluid], s=0.6,
                            cmap="viridis", vmin=0, vmax=6000)
            ax.scatter(m.points[~fluid, 0], m.points[~fluid, 1], c="0.6", s=0.3)
            ax.set_aspect("equal")
            ax.set_title(f"{opt}, t = {tt:.3f} s", fontsize=8)
            fig.colorbar(sc, ax=ax, label="p (Pa)", shrink=0.7)
    fig.tight_layout()
    save_png(fig, path)


def _pvd(path: Path) -> list[tuple[float, str]]:
    return [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)" part="0" file="([^"]+)"', path.read_text())]


def write_report(results: list[dict], out: Path, meta: dict) -> dict:
    an = analyse(results, out)
    summary = {"meta": meta, **{k: v for k, v in an.items()}}
    atomic_write(out / "summary.json", json.dumps(summary, indent=2, default=float))
    pictures(an, results, out)
    atomic_write(out / "report.md", report_markdown(an, meta))
    return an
