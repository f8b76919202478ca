"""Validation of results the make targets produced (``pytest -m validation``; MPS_RESULTS=results).

These read a finished run; they do not run the solver.  ``make plunging`` runs them after the dam
break (until the fishway arrives, issue 3).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest

from mps import front_error

pytestmark = pytest.mark.validation

RESULTS = Path(os.environ.get("MPS_RESULTS", "results"))
A = 0.146  # m, column width of scenes/dam_break.toml


@pytest.fixture(scope="module")
def dam_break():
    run = RESULTS / "dam_break"
    if not (run / "summary.json").exists():
        pytest.fail(f"{run}/summary.json missing: run `make plunging` first")
    rows = list(csv.DictReader(open(run / "series.csv")))
    return json.loads((run / "summary.json").read_text()), rows


def test_dam_break_completed_soundly(dam_break):
    summary, rows = dam_break
    assert summary["status"] == "completed"
    assert summary["ppe"]["failures"] == 0
    assert summary["max_wall_penetrations"] == 0 and summary["max_escaped"] == 0
    assert {int(r["n_fluid"]) for r in rows} == {summary["particles"]["fluid"]}
    assert all(int(r["nonfinite"]) == 0 for r in rows)


def test_dam_break_front_against_martin_moyce(dam_break):
    _, rows = dam_break
    t = np.array([float(r["t"]) for r in rows])
    x = np.array([float(r["front_x"]) for r in rows])
    raw = front_error(t, x, A)
    shifted = front_error(t, x, A, shift=0.175)
    print(f"front RMS error (T <= 3): raw {raw['rms']:.3f} a, with +0.175 T shift {shifted['rms']:.3f} a")
    # Standard MPS leads the experiment (Koshizuka & Oka: Z(2) = 2.63 vs 2.35 measured, +0.28 a);
    # the gate's late opening is ~0.1-0.2 in T.  Raw RMS within 0.35 a; with the stated shift 0.2 a.
    assert raw["rms"] < 0.35
    assert shifted["rms"] < 0.2
