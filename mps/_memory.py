"""Keep freed heap memory in the process for the next step instead of handing it back to the OS.

Every step's kernels allocate and free a few MiB of scratch (the PPE's CSR arrays and row
slots, the Verlet list's slots).  glibc by default maps blocks that large afresh and trims the
top of the heap once it is free, so the next step page-faults the same memory in again; in this
project's virtual machines that cost about 15 % of a streaming step (``make bench``).

With mmap off (``M_MMAP_MAX`` 0) every block comes from the heap, so no mmap threshold is set;
glibc still maps memory where the heap cannot grow (other threads' arenas, a failed brk).
Measured: docs/notes/2026-12-docstring-measurements.md.
"""

from __future__ import annotations

import ctypes

# glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_MAX = -4

_TRIM_THRESHOLD = 256 * 2**20  # free memory at the heap's top kept up to this much
_TOP_PAD = 16 * 2**20  # each heap growth asks for this much more

_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Set glibc's allocator to reuse freed memory (once per process); False where the C library
    has no ``mallopt`` (not glibc) or refuses a setting, which changes nothing but speed."""
    global _applied
    if _applied is None:
        try:
            mallopt = ctypes.CDLL(None).mallopt
        except (OSError, AttributeError):
            _applied = False
        else:
            mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
            _applied = all(mallopt(param, value) == 1 for param, value in (
                (_M_TRIM_THRESHOLD, _TRIM_THRESHOLD),
                (_M_TOP_PAD, _TOP_PAD),
                (_M_MMAP_MAX, 0),  # no block is mapped afresh, whatever its size: all from the heap
            ))
    return _applied
