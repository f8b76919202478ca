"""Keep freed heap memory in the process for the next step instead of handing it back to the OS.

Every step's kernels allocate and free a few MiB of scratch (the PPE's CSR arrays and row
slots, the Verlet list's slots).  glibc by default maps blocks that large afresh and trims the
top of the heap once it is free, so the next step page-faults the same memory in again; in this
project's virtual machines that cost about 15 % of a streaming step (``make bench``).

With mmap off (``M_MMAP_MAX`` 0) every block comes from the heap, so no mmap threshold is set.
Raising the threshold to glibc's largest (32 MiB) instead, as until 2026-12-19, still mapped the
larger blocks afresh: at 112k PPE rows the assembly's row slots and matrix data (58 and 41 MB),
23 000-25 000 minor faults a step.  With mmap off: measured on the dam break at 112k rows
(20 steps, three processes of each alternating, 2026-12-19), 420 faults a step, the assembly
99-100 against 134-141 ms and the step 523-541 against 568-598 ms; at 640 rows no change.  glibc
still maps memory where the heap cannot grow (other threads' arenas, a failed brk).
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
