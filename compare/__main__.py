"""python -m compare MPS_RUN VOF_CASE --out DIR: the comparison report of one fishway scene."""

from __future__ import annotations

import argparse
import sys

from fishway import run_command
from mps import SceneError

from ._report import CompareError, compare_runs, print_summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare", description=__doc__)
    ap.add_argument("mps_run", help="an analysed MPS fishway run (fishway.json)")
    ap.add_argument("vof_case", help="a finished interFoam case of the same scene (summary.json)")
    ap.add_argument("--out", required=True, help="folder for report.md, report.html, comparison.json, pictures/")
    a = ap.parse_args(argv)

    def work() -> int:
        c = compare_runs(a.mps_run, a.vof_case, a.out)
        print_summary(c)
        return 0 if c["passed"] else 1

    return run_command(work, errors=(CompareError, SceneError, FileNotFoundError))


if __name__ == "__main__":
    sys.exit(main())
