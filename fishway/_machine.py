"""What this machine can hold: memory and disk, checked before a run allocates or writes.

A run that cannot fit is refused up front with its estimate and the scene key that sets its size,
instead of failing with a MemoryError (or a full disk) after minutes of work.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from ._files import RunFileError

GiB = 2.0**30

FIT = 0.9
"""An estimate must stay under this share of what is available (the rest: the OS, other programs)."""


class TooLargeError(RunFileError):
    """The run would not fit this machine's memory or disk; the message has the estimate and the key."""


def available_memory() -> float | None:
    """Bytes the process can still take: MemAvailable, or less where a cgroup limits it; None if unknown."""
    avail = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                avail = float(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:  # cgroup v2: a container's limit, less what it uses now
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit != "max":
            free = float(limit) - float(Path("/sys/fs/cgroup/memory.current").read_text())
            avail = free if avail is None else min(avail, free)
    except (OSError, ValueError):
        pass
    return avail


def free_disk(path: str | Path) -> float | None:
    """Free bytes on the file system that holds ``path`` (or the nearest folder above it that exists)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return None


def _size(b: float) -> str:
    return f"{b / GiB:.3g} GiB" if b >= 0.1 * GiB else f"{b / 2**20:.3g} MiB"


def check_memory(need: float, what: str, key: str) -> None:
    """Refuse ``what`` (e.g. '1.2e7 particles') needing ``need`` bytes if it does not fit; ``key``
    names the setting to change."""
    avail = available_memory()
    if avail is not None and need > FIT * avail:
        raise TooLargeError(f"{key}: {what} need about {_size(need)} of memory; this machine has {_size(avail)} "
                            f"available: make the run coarser")


def check_disk(need: float, path: str | Path, what: str, key: str) -> None:
    """Refuse writing ``need`` bytes of ``what`` under ``path`` if the disk cannot take it."""
    free = free_disk(path)
    if free is not None and need > FIT * free:
        raise TooLargeError(f"{key}: {what} need about {_size(need)} of disk under {path}; {_size(free)} is free")
