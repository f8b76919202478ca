"""Running a generated case: interFoam (serial or MPI) with progress, resumable, then the summary.

The run goes in two stages: up to ``fishway.developed_from`` it writes a time directory every
second (checkpoints: a run that is stopped resumes from its latest one, ``startFrom latestTime``);
over the developed period it writes the fields at the scene's output interval, the frames the
time-mean field and the pictures are made from.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from foamlib import FoamFile

from mps._output import atomic_write

from ._build import CASE_INFO, read_case_info
from ._foam import FoamError, foam_env, foam_run, log_tail, mpirun_prefix, require_openfoam, time_dirs
from ._mesh import CaseError

CHECKPOINT_INTERVAL = 1.0
"""s: time directories written before the developed period (restart points)."""

_TIME_LINE = re.compile(r"^Time = ([0-9.eE+-]+)\s*$")
_DELTA_T = re.compile(r"^deltaT = ([0-9.eE+-]+)")
COLLAPSED_DT = 1e-7
"""s: a time step below this for COLLAPSED_STEPS steps in a row means the run diverged (interFoam
then keeps shrinking dt instead of stopping); it is killed and reported."""
COLLAPSED_STEPS = 50
_COURANT = re.compile(r"^Courant Number mean: \S+ max: (\S+)")


def latest_time(case: Path) -> float:
    """The latest time a run can resume from (processor0's in a decomposed case)."""
    proc = case / "processor0"
    times = time_dirs(proc if proc.is_dir() else case)
    return times[-1][0] if times else 0.0


def stages(info: dict) -> list[tuple[float, float]]:
    """(end time, write interval) of each stage."""
    t_dev, t_end, dt_out = info["developed_from"], info["end_time"], info["output_interval"]
    if 0 < t_dev < t_end:
        return [(t_dev, min(CHECKPOINT_INTERVAL, t_dev)), (t_end, dt_out)]
    return [(t_end, dt_out)]


def _write_decompose_dict(case: Path, n: int) -> None:
    d = FoamFile(case / "system" / "decomposeParDict")
    d["numberOfSubdomains"] = n
    # The scotch/metis libraries in Debian's v1912 are stubs: method simple.  Both cyclic halves
    # stay on one rank, or the patch function objects abort (../shared/notes/openfoam-v1912.md).
    d["method"] = "simple"
    d["simpleCoeffs"] = {"n": [n, 1, 1], "delta": 0.001}
    d["preservePatches"] = ["upstream", "downstream"]


def _restore_uref(case: Path) -> None:
    """readFields reads URef from the start time: a resumed run needs it in its latest time folder
    (in every processor folder of a decomposed case)."""
    roots = sorted(case.glob("processor*")) or [case]
    for root in roots:
        times = time_dirs(root)
        if not times or times[-1][0] == 0.0:
            continue
        latest = times[-1][1]
        if not (latest / "URef").exists():
            shutil.copyfile(root / "0" / "URef", latest / "URef")


def _update_info(case: Path, **changes) -> dict:
    info = read_case_info(case)
    info.update(changes)
    atomic_write(case / CASE_INFO, json.dumps(info, indent=2))
    return info


def _progress_bar(case: Path, t0: float, t_end: float, progress: bool):
    """One bar over the whole run, simulated time t0 -> t_end (s), across its stages; None without
    progress or with nothing left to run."""
    if not progress or t0 >= t_end - 1e-9:
        return None
    from tqdm import tqdm

    return tqdm(total=round(t_end, 6), initial=round(t0, 6), unit="s", desc=f"interFoam {case.name}",
                bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:.2f} s "
                           "[{elapsed}<{remaining}{postfix}]",
                file=sys.stderr)


def _interfoam(case: Path, n: int, t0: float, t_end: float, bar) -> None:
    """interFoam on n ranks from t0 to t_end (s), its output into log.interFoam, ``bar`` (or None)
    advanced with the simulated time; the caller closes the bar."""
    cmd = ["interFoam"] if n == 1 else mpirun_prefix(n) + ["interFoam", "-parallel"]
    log = case / "log.interFoam"
    with open(log, "a") as f:
        f.write(f"\n// fishway-mps: {' '.join(cmd)} from t = {t0:g} s to {t_end:g} s\n")
        f.flush()
        proc = subprocess.Popen(cmd, cwd=case, env=foam_env(case), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, bufsize=1)
        assert proc.stdout is not None
        co = ""
        tiny = 0
        for line in proc.stdout:
            f.write(line)
            m = _DELTA_T.match(line)
            if m:
                tiny = tiny + 1 if float(m.group(1)) < COLLAPSED_DT else 0
                if tiny >= COLLAPSED_STEPS:
                    proc.kill()
                    proc.wait()
                    raise FoamError(
                        f"interFoam diverged in {case}: the time step fell below {COLLAPSED_DT:g} s for "
                        f"{COLLAPSED_STEPS} steps (last {m.group(1)} s); {log}:\n{log_tail(log)}"
                    )
            if bar is None:
                continue
            m = _COURANT.match(line)
            if m:
                co = m.group(1)
            m = _TIME_LINE.match(line)
            if m:
                t = round(min(float(m.group(1)), t_end), 6)
                bar.set_postfix_str(f"Co {co}", refresh=False)
                bar.update(t - bar.n)  # redrawn at tqdm's own rate, not every step
        rc = proc.wait()
    if rc != 0:
        raise FoamError(f"interFoam failed in {case} (exit {rc}); {log}:\n{log_tail(log)}")


def run_serial_to_end(case: Path, info: dict, progress: bool) -> dict:
    """interFoam on one rank from the latest time to the end time (the case's wall time kept in
    case.json); raises if it stops short.  Returns the updated case info."""
    t0 = latest_time(case)
    if t0 < info["end_time"] - 1e-9:
        start = time.perf_counter()
        bar = _progress_bar(case, t0, info["end_time"], progress)
        try:
            _interfoam(case, 1, t0, info["end_time"], bar)
        finally:
            if bar is not None:
                bar.close()
            info = _update_info(case, wall_time_s=info["wall_time_s"] + time.perf_counter() - start)
    if not math.isclose(latest_time(case), info["end_time"], abs_tol=1e-6):
        raise FoamError(f"{case}: the run stopped at t = {latest_time(case):g} s before {info['end_time']:g} s")
    return info


def run_case(case: str | Path, np: int = 1, progress: bool = True, log=print) -> dict:
    """Run (or resume) the case to its end time, reconstruct a parallel run and write
    ``summary.json`` and ``series.csv``; returns the summary."""
    from ._results import summarise

    case = Path(case)
    info = read_case_info(case)
    kind = info.get("kind")
    if kind in ("cascade", "tank"):  # small cases: one stage, one rank
        from ._cascade import summarise_cascade
        from ._tank import summarise_tank

        if np != 1:
            raise CaseError(f"--np: a {kind} case runs on one rank")
        require_openfoam()
        run_serial_to_end(case, info, progress)
        return (summarise_cascade if kind == "cascade" else summarise_tank)(case, log=log)
    if not isinstance(np, int) or np < 1:
        raise CaseError(f"--np: the number of MPI ranks must be a whole number >= 1, got {np!r}")
    require_openfoam()
    decomposed = sorted(case.glob("processor*"))
    if decomposed and len(decomposed) != np:
        n = len(decomposed)
        raise CaseError(f"--np: {case} is decomposed into {n} ranks; resume it with --np {n}")
    if np > 1 and not decomposed:
        _write_decompose_dict(case, np)
        foam_run(["decomposePar", "-force"], case, "decomposePar")
    cd = FoamFile(case / "system" / "controlDict")
    bar = _progress_bar(case, latest_time(case), info["end_time"], progress)
    try:
        for t_end, write_interval in stages(info):
            t0 = latest_time(case)
            if t0 >= t_end - 1e-9:
                continue
            cd["endTime"] = t_end
            cd["writeInterval"] = write_interval
            _restore_uref(case)
            start = time.perf_counter()
            try:
                _interfoam(case, np, t0, t_end, bar)
            finally:
                info = _update_info(case, wall_time_s=info["wall_time_s"] + time.perf_counter() - start, np=np)
    finally:
        if bar is not None:
            bar.close()
    if np > 1:
        foam_run(["reconstructPar", "-newTimes"], case, "reconstructPar")
        for p in case.glob("processor*"):
            shutil.rmtree(p)
    if not math.isclose(latest_time(case), info["end_time"], abs_tol=1e-6):
        raise FoamError(
            f"{case}: the run stopped at t = {latest_time(case):g} s before its end time {info['end_time']:g} s"
        )
    return summarise(case, log=log)
