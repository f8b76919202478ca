"""How a result was made: ``provenance.json`` in every run folder (issue 34).

The project's commit and whether its tree was dirty, the versions of Python, of the direct
dependencies and of OpenFOAM, the host (CPU model, cores, threads), the resolved scene, the command
line, and when the work started and ended.  A folder worked in again (a resumed run) keeps the
earlier sessions' records under ``earlier_sessions``, newest last."""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import shutil
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

from ._files import RunFileError, read_json, write_json

PROVENANCE = "provenance.json"
"""The file's name in a run folder."""

ROOT = Path(__file__).resolve().parent.parent
"""The project's checkout (the git work tree whose commit is recorded)."""

DEPENDENCIES = ("numpy", "numba", "llvmlite", "scipy", "pyamg", "meshio", "pyvista", "vtk", "matplotlib",
                "foamlib", "tqdm", "tomli-w", "dask", "distributed")
"""The direct dependencies whose versions are recorded (requirements.txt pins them)."""

def now_utc() -> str:
    """The time now, ISO 8601 in UTC to the microsecond (a session's start names it: two sessions
    in one folder within a second stay two)."""
    return datetime.now(timezone.utc).isoformat()


def _git(*args: str) -> str | None:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return None
    try:
        r = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


@functools.cache
def source_state() -> dict:
    """The project's commit and whether tracked or new (not ignored) files differ from it, read
    once a process (the code a process runs is what it imported at its start)."""
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=normal")
    return {"commit": commit, "dirty": None if status is None else bool(status),
            "changed_files": None if status is None else len(status.splitlines())}


@functools.cache
def package_versions(names: tuple[str, ...] = DEPENDENCIES) -> dict[str, str | None]:
    """Installed versions of ``names`` from their metadata (nothing imported); None if absent."""
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (Linux), else what ``platform`` says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def host() -> dict:
    """The machine: CPU model, cores it has and cores this process may use, platform."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {"name": platform.node(), "cpu_model": cpu_model(), "cpu_count": os.cpu_count(),
            "usable_cores": usable, "platform": platform.platform()}


def provenance(tool: str, started: str, ended: str | None = None, scene: dict | None = None,
               threads: dict | None = None, openfoam: str | None = None, extra: dict | None = None) -> dict:
    """One session's record.  ``scene``: the resolved scene as a tree (``scene_file_tree``);
    ``threads``: the thread counts used (e.g. ``{"numba": 2}``, ``{"mpi_ranks": 2}``);
    ``openfoam``: OpenFOAM's version, from the tools that run it (``openfoam_cases``)."""
    record = {
        "tool": tool,
        "command": [sys.executable, *sys.argv],
        "working_directory": os.getcwd(),
        "started": started,
        "ended": ended,
        "source": dict(source_state()),
        "python": platform.python_version(),
        "packages": dict(package_versions()),
        "openfoam": openfoam,
        "host": host(),
        "threads": threads or {},
        "environment": {k: os.environ[k] for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OMP_WAIT_POLICY")
                        if k in os.environ},
    }
    if scene is not None:
        record["scene"] = scene
    if extra:
        record.update(extra)
    return record


def write_provenance(folder: str | Path, record: dict) -> Path:
    """Write ``record`` as ``folder/provenance.json`` (atomically).  A record already there from an
    earlier session (another start time) is kept in ``earlier_sessions``; the same session's is
    replaced (a record written at the start and again at the end)."""
    path = Path(folder) / PROVENANCE
    earlier: list = []
    if path.exists():
        try:
            old = read_json(path, "the run's provenance")
        except RunFileError:
            old = None  # unreadable: replaced, never a reason to stop a run
        if isinstance(old, dict):
            earlier = list(old.pop("earlier_sessions", []))
            if old.get("started") != record.get("started"):
                earlier.append(old)
    out = dict(record)
    if earlier:
        out["earlier_sessions"] = earlier
    write_json(path, out)
    return path


def read_provenance(folder: str | Path) -> dict | None:
    """``folder/provenance.json``, or None where there is none (a folder from before issue 34)."""
    path = Path(folder) / PROVENANCE
    return read_json(path, "the run's provenance") if path.exists() else None


def _seconds(stamp: str | None) -> str | None:
    """An ISO time to the second, for reading ("2026-12-24 05:34:41 UTC")."""
    return f"{stamp[:19].replace('T', ' ')} UTC" if stamp else None


def footer_lines(record: dict | None) -> list[str]:
    """A short human summary of a record for a report's footer (a few lines of plain text)."""
    if not record:
        return ["no provenance recorded (a folder written before provenance.json existed)"]
    src = record.get("source") or {}
    commit = (src.get("commit") or "unknown")[:12]
    dirty = {True: " (tree dirty)", False: "", None: " (tree state unknown)"}[src.get("dirty")]
    pk = record.get("packages") or {}
    versions = ", ".join(f"{k} {v}" for k, v in pk.items() if v and k in ("numpy", "numba", "scipy", "foamlib",
                                                                         "pyvista"))
    h = record.get("host") or {}
    threads = ", ".join(f"{k} {v}" for k, v in (record.get("threads") or {}).items())
    lines = [f"{record.get('tool', '?')}: commit {commit}{dirty}, Python {record.get('python', '?')}, {versions}",
             f"host {h.get('cpu_model', '?')}, {h.get('usable_cores', '?')} of {h.get('cpu_count', '?')} cores"
             + (f", threads: {threads}" if threads else "")
             + (f", OpenFOAM {record['openfoam']}" if record.get("openfoam") else ""),
             f"started {_seconds(record.get('started'))}, ended {_seconds(record.get('ended')) or 'not recorded'}"
             + (f" ({len(record['earlier_sessions'])} earlier session(s))" if record.get("earlier_sessions") else "")]
    return lines
