"""Where a run's flow has settled: the start of the averaging window, detected from its series
(issue 34) with MSER-5 (White 1997; White, Cobb & Spratt 2000), shared by both solvers.

MSER-5: the series is cut into batches of 5 outputs and reduced to their means Z_1..Z_k; for each
candidate truncation d (batches dropped from the start, searched over the first half) MSER(d) =
sum_{j>d} (Z_j - mean_{j>d} Z)^2 / (k - d)^2, the squared standard error of the mean of what is
kept.  The d* that minimises it is where the initial transient ends: dropping more loses more data
than the bias it removes.  Each series (the crest discharge per output interval, the kinetic
energy where the solver writes it) gives its own truncation.  MSER does not see a slow drift under
fast noise: the window starts at the latest truncation (and not before the scene's
``fishway.developed_from``, the earliest time the averages may use: the interFoam case writes its
fields from there on), and a drift test on every series decides whether the flow has settled over
it: Welch's t between the means of the window's two halves, over batch means of 10 outputs.  A run
that drifts over its window has not settled, and says so."""


from __future__ import annotations

import math

import numpy as np
from scipy import stats

BATCH = 5
"""Outputs per batch of MSER-5."""

METHOD = ("MSER-5 (White, Cobb & Spratt 2000) on each series' batch means of 5 outputs; the window starts at the "
          "latest truncation, not before fishway.developed_from; settled where no series drifts over it (Welch's t "
          "on the means of its halves' 10-output batch means, two-sided 1 %, at least 3 batches a half)")


def mser_truncation(y: np.ndarray, batch: int = BATCH) -> tuple[int, bool]:
    """(d*, settled): the number of leading outputs MSER-``batch`` drops from ``y`` (a multiple of
    ``batch``), searched over the first half of the batches (the usual rule: MSER's statistic is
    erratic near the series' end, where few batches are left); settled when the minimum lies
    inside that half, not on its end (a series that still drifts keeps falling there).  A series
    too short for 4 batches, or with a non-finite value, gives (0, False)."""
    y = np.asarray(y, float)
    k = len(y) // batch
    if k < 4 or not np.all(np.isfinite(y[: k * batch])):
        return 0, False
    z = y[: k * batch].reshape(k, batch).mean(axis=1)
    half = k // 2
    best, d_best = np.inf, 0
    for d in range(half + 1):
        tail = z[d:]
        m = ((tail - tail.mean()) ** 2).sum() / (k - d) ** 2
        if m < best * (1 - 1e-12):  # the earliest of equal minima (a flat series is settled at 0)
            best, d_best = m, d
    return d_best * batch, d_best < half


DRIFT_BATCH = 2 * BATCH
"""Outputs per batch of the drift test (1 s at the fishway scenes' 0.1 s outputs)."""
DRIFT_LEVEL = 0.01
"""Two-sided level of the drift test: a stationary window is called drifting 1 time in 100."""
MIN_BATCHES = 3
"""Drift-test batches each half of the window needs (the window's shortest length: 6 of them)."""


def drift_test(y: np.ndarray, batch: int = DRIFT_BATCH) -> dict | None:
    """Welch's t of the difference between the means of the window's second and first halves,
    each half's mean and variance taken over its batch means (batches of ``batch`` outputs); drift
    where |t| exceeds the two-sided DRIFT_LEVEL quantile of Student's t with Welch's degrees of
    freedom.  None if either half has fewer than MIN_BATCHES batches."""
    y = np.asarray(y, float)
    k = len(y) // batch
    h = k // 2
    if h < MIN_BATCHES:
        return None
    z = y[len(y) - k * batch:].reshape(k, batch).mean(axis=1)  # the batches end at the run's end
    a, b = z[:h], z[k - h:]
    va, vb = a.var(ddof=1) / h, b.var(ddof=1) / h
    se = math.sqrt(va + vb)
    diff = float(b.mean() - a.mean())
    if se == 0.0:
        return {"t": 0.0 if diff == 0.0 else math.inf, "critical": math.inf, "drift": diff != 0.0,
                "relative_change": 0.0 if diff == 0.0 else math.inf}
    dof = (va + vb) ** 2 / ((va * va + vb * vb) / (h - 1))
    crit = float(stats.t.ppf(1 - DRIFT_LEVEL / 2, dof))
    scale = abs(float(z.mean()))
    return {"t": diff / se, "critical": crit, "drift": abs(diff / se) > crit,
            "relative_change": diff / scale if scale > 0 else None}


def steady_window(t: np.ndarray, series: dict[str, np.ndarray], earliest: float) -> dict:
    """The averaging window of a run from its output times ``t`` (s) and ``series`` ({name: values
    at those times}): it starts at the latest of the series' MSER-5 truncations (``detected_s``),
    not before ``earliest``, and runs to the end; ``settled`` when no series drifts over it
    (``drift_test``; a window too short for the test is not settled).  ``mser_settled`` records,
    for each series, whether its MSER minimum lay inside the first half rather than on its end.
    The start is not moved on past a drift: the test would pass at last on a window too short to
    see one, so an unsettled run is said to be one instead."""
    t = np.asarray(t, float)
    detected, mser_settled = {}, {}
    for name, y in series.items():
        d, ok = mser_truncation(np.asarray(y, float))
        detected[name] = float(t[d]) if len(t) else 0.0
        mser_settled[name] = bool(ok)
    start = max([earliest, *detected.values()])
    i = int(np.searchsorted(t, start - 1e-9))
    tests = {name: drift_test(np.asarray(y, float)[i:]) for name, y in series.items()}
    return {
        "start_s": float(start),
        "earliest_s": float(earliest),
        "detected_s": detected,
        "mser_settled": mser_settled,
        "drift": tests,
        "settled": bool(tests) and all(r is not None and not r["drift"] for r in tests.values()),
        "method": METHOD,
    }


def steady_state_line(window: dict) -> str:
    """One line for a run's log: where each series settled and where the averages start."""
    per = ", ".join(f"{k} {v:.1f} s" for k, v in window["detected_s"].items())
    if window["settled"]:
        return f"steady state: MSER-5 truncation {per}; averaging from {window['start_s']:.1f} s, no drift over it"
    drifting = [k for k, r in window["drift"].items() if r is None or r["drift"]]
    return (f"NOT SETTLED: {', '.join(drifting)} drift(s) over the window from {window['start_s']:.1f} s (or it "
            f"is under {2 * MIN_BATCHES} batches long; MSER-5: {per}): its means are of a transient")
