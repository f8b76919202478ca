"""Numbers and options read from the command line or the environment: checked before any work."""

from __future__ import annotations

import argparse
import math
import os
import sys


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def finite_float(text: str) -> float:
    """argparse type: a finite number (no nan, no inf)."""
    return _number(text)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def from_environment(name: str, parse, default):
    """The value of environment variable ``name`` (as make passes its variables) through ``parse``
    (an argparse type); ``default`` where it is unset or empty.  A bad value raises ValueError
    naming the variable."""
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        return parse(text)
    except argparse.ArgumentTypeError as e:
        raise ValueError(f"{name}: {e}") from None


def run_command(work, errors: tuple[type, ...] = (), failures: tuple[type, ...] = (), resume: str = "",
                failure_note: str = "") -> int:
    """Run a command's ``work()`` (returning its exit status) and turn what it raises into one line
    on stderr and the exit status: bad input (``errors``, the suite's file errors, an OSError such as
    a folder that cannot be made) 2; a run that failed (``failures``) 1, with ``failure_note``; an
    interruption (an exception with ``signal_name`` and ``exit_code``, or Ctrl-C) 130 or 143, with
    ``resume``, how to go on."""
    from ._files import RunFileError

    try:
        return work()
    except KeyboardInterrupt as e:
        name = getattr(e, "signal_name", None)
        said = f"interrupted by {name}" + (f" ({e})" if str(e) else "") if name else "stopped"
        print(f"\n{said}; {resume or 'run the same command again to go on'}", file=sys.stderr)
        return getattr(e, "exit_code", 130)
    except (RunFileError, *errors) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename + ': ' if e.filename else ''}{e.strerror or e}", file=sys.stderr)
        return 2
    except failures as e:
        print(f"error: {e}" + (f"\n({failure_note})" if failure_note else ""), file=sys.stderr)
        return 1
