"""python -m compare MPS_RUN VOF_CASE --out DIR: the comparison report of one fishway scene."""

from __future__ import annotations

import argparse
import sys

from ._report import CompareError, compare_runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare", description=__doc__)
    ap.add_argument("mps_run", help="an analysed MPS fishway run (fishway.json)")
    ap.add_argument("vof_case", help="a finished interFoam case of the same scene (summary.json)")
    ap.add_argument("--out", required=True, help="folder for report.md, report.html, comparison.json, pictures/")
    a = ap.parse_args(argv)
    try:
        c = compare_runs(a.mps_run, a.vof_case, a.out)
    except (CompareError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print_summary(c)
    return 0 if c["passed"] else 1


def print_summary(c: dict) -> None:
    """The judged metrics, one line each, for the end of make plunging / make streaming."""
    print(f"{c['scene']}: MPS vs interFoam")
    for name, m in c["metrics"].items():
        if m["pass"] is None:
            continue
        v = m["value"]
        val = f"{v:.4g}" if isinstance(v, float) else str(v)
        tol = f" (tolerance {m['sense']} {m['tolerance']:g})" if m["tolerance"] is not None else ""
        print(f"  {'pass' if m['pass'] else 'FAIL'}  {name} = {val}{tol}")


if __name__ == "__main__":
    sys.exit(main())
