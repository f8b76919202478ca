"""Finding and calling the stock OpenFOAM v1912 binaries (Debian's ``openfoam`` package)."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
from pathlib import Path

import rich
from foamlib import CalledProcessError, FoamCase

DEBIAN_PROJECT_DIR = "/usr/share/openfoam"
INSTALL_HINT = (
    "interFoam not found: install OpenFOAM v1912 (Debian/Ubuntu: `apt-get update && apt-get install -y openfoam`; "
    "`make test` and `make plunging` do this themselves when run as root)"
)


class FoamError(RuntimeError):
    """An OpenFOAM tool failed or is missing; the message carries the log's last lines."""


def foam_env(case: Path | None = None) -> dict[str, str]:
    """The environment the binaries need.  Sourcing Debian's etc/bashrc breaks the shell (a helper
    it calls is missing); WM_PROJECT_DIR alone is enough (../shared/notes/openfoam-v1912.md)."""
    env = dict(os.environ)
    if "WM_PROJECT_DIR" not in env and Path(DEBIAN_PROJECT_DIR, "etc").is_dir():
        env["WM_PROJECT_DIR"] = DEBIAN_PROJECT_DIR
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")  # containers without CMA
    if case is not None:
        env["PWD"] = str(Path(case).resolve())  # else OpenFOAM warns on every rank that PWD is not the cwd
    return env


@functools.cache
def openfoam_version() -> str | None:
    """The OpenFOAM that ``interFoam`` on PATH is, from its ``-help`` banner ("Using: OpenFOAM-
    (1912)", "Build: (patch=200626)"), as "v1912 (patch=200626)"; None without interFoam."""
    exe = shutil.which("interFoam")
    if exe is None:
        return None
    try:
        r = subprocess.run([exe, "-help"], capture_output=True, text=True, timeout=60, env=foam_env(), cwd="/")
    except (OSError, subprocess.SubprocessError):
        return f"unknown ({exe})"
    version = build = None
    for line in r.stdout.splitlines():
        if line.startswith("Using:") and "(" in line:
            version = "v" + line.split("(", 1)[1].split(")", 1)[0].strip()
        elif line.startswith("Build:") and "(" in line:
            build = line.split("(", 1)[1].split(")", 1)[0].strip()
    if version is None:
        return f"unknown ({exe})"
    return version + (f" ({build})" if build else "")


def have_openfoam() -> bool:
    return shutil.which("interFoam") is not None and shutil.which("blockMesh") is not None


def require_openfoam() -> None:
    if not have_openfoam():
        raise FoamError(INSTALL_HINT)


def time_dirs(root: Path) -> list[tuple[float, Path]]:
    """The time folders of a case (or of one processor folder), (time, path) sorted by time."""
    out = []
    for p in root.iterdir() if root.is_dir() else ():
        if p.is_dir():
            try:
                out.append((float(p.name), p))
            except ValueError:
                pass
    return sorted(out)


def log_tail(path: Path, lines: int = 25) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(text[-lines:])


def foam_run(args: list[str], case: Path, log_name: str) -> None:
    """Run one OpenFOAM utility in ``case`` through foamlib's case runner (``FoamCase.run``), with its
    output in ``case/log.<log_name>``; a non-zero exit raises :class:`FoamError` with the log's last
    lines.  The environment the binaries need (``foam_env``) is set in this process for it."""
    require_openfoam()
    for key, value in foam_env().items():
        if key in ("WM_PROJECT_DIR", "OMPI_MCA_btl_vader_single_copy_mechanism"):
            os.environ.setdefault(key, value)
    log = Path(case).resolve() / f"log.{log_name}"  # foamlib joins a relative log path to the case's
    console = rich.get_console()
    quiet, console.quiet = console.quiet, True  # foamlib's progress bar: the log has the tool's output
    try:
        FoamCase(case).run([str(a) for a in args], parallel=False, check=True, log=log)
    except CalledProcessError as e:
        raise FoamError(f"{' '.join(args)} failed in {case} (exit {e.returncode}); {log}:\n{log_tail(log)}") from None
    finally:
        console.quiet = quiet


def mpirun_prefix(n: int) -> list[str]:
    """``mpirun -np n`` (with --allow-run-as-root where it is needed, and --oversubscribe so that a
    2-rank test also runs on a 1-core machine)."""
    cmd = ["mpirun", "-np", str(n), "--oversubscribe"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    return cmd
