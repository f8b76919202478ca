"""Files the suite writes and reads back.

Writes are atomic (a temporary name in the same folder, then a rename), so an interrupted run never
leaves a half-written file, and they take the user's umask (``tempfile`` alone would give 0600).
Readers of the files the suite wrote fail with :class:`RunFileError`, one line naming the file and
what is wrong, instead of a traceback.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Callable

import numpy as np


class RunFileError(ValueError):
    """A file the suite wrote (or a folder it made) is missing, truncated, corrupt or not the suite's;
    the message names the file and what is wrong."""


def current_umask() -> int:
    """The process's umask, read without changing it where /proc tells it (Linux)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: read by setting it, then put it back at once
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a plain ``open(path, 'w')`` would give a new file: 0666 less the umask."""
    return 0o666 & ~current_umask()


def folder_mode() -> int:
    """The mode ``mkdir`` would give a new folder: 0777 less the umask."""
    return 0o777 & ~current_umask()


def write_atomically(path: str | Path, write: Callable[[str], None], suffix: str = ".tmp") -> None:
    """``write(tmp)`` fills a temporary file beside ``path``, which then replaces ``path`` in one
    rename, with the umask's mode; on any error the temporary file is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    try:
        os.close(fd)
        write(tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write(path: str | Path, data: bytes | str) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` atomically."""
    raw = data.encode() if isinstance(data, str) else data

    def fill(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(raw)

    write_atomically(path, fill)


def to_jsonable(o):
    """``json.dumps``'s ``default``: numpy numbers and arrays, and paths, as JSON values."""
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def write_json(path: str | Path, obj) -> None:
    atomic_write(path, json.dumps(obj, indent=2, sort_keys=False, default=to_jsonable) + "\n")


def write_csv(path: str | Path, rows: list[dict]) -> None:
    """Rows (dicts) as CSV, columns in first-seen order, floats at full precision; atomic."""
    if not rows:
        return
    cols = list(rows[0].keys())
    for r in rows[1:]:
        cols += [c for c in r if c not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write(path, buf.getvalue())


def read_text(path: str | Path, what: str) -> str:
    """The UTF-8 text of ``path``; ``what`` says what the file is, for the error."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunFileError(f"{path}: missing ({what})") from None
    except IsADirectoryError:
        raise RunFileError(f"{path}: a folder, not a file ({what})") from None
    except UnicodeDecodeError:
        raise RunFileError(f"{path}: not a text file ({what})") from None
    except OSError as e:
        raise RunFileError(f"{path}: cannot read ({e.strerror}; {what})") from None


def read_json(path: str | Path, what: str, keys: tuple[str, ...] = ()) -> dict:
    """A JSON object the suite wrote; ``keys`` must be present in it."""
    path = Path(path)
    text = read_text(path, what)
    if not text.strip():
        raise RunFileError(f"{path}: empty ({what}); was its writer killed? Run the step that writes it again")
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as e:
        raise RunFileError(f"{path}: not valid JSON at line {e.lineno}, column {e.colno} ({what}: "
                           "truncated or edited?)") from None
    if not isinstance(obj, dict):
        raise RunFileError(f"{path}: expected a JSON object ({what}), got {type(obj).__name__}")
    missing = [k for k in keys if k not in obj]
    if missing:
        raise RunFileError(f"{path}: lacks {', '.join(missing)} ({what})")
    return obj


def read_csv_rows(path: str | Path, what: str) -> list[dict[str, float]]:
    """The rows of a CSV of numbers the suite wrote (empty cells left out)."""
    path = Path(path)
    text = read_text(path, what)
    rows, i = [], 1
    try:
        for i, r in enumerate(csv.DictReader(io.StringIO(text)), start=2):
            row = {}
            for k, v in r.items():
                if k is None or v is None:
                    raise RunFileError(f"{path}: line {i} has a different number of columns ({what})")
                if v != "":
                    row[k] = float(v)
            rows.append(row)
    except ValueError as e:
        if isinstance(e, RunFileError):
            raise
        raise RunFileError(f"{path}: line {i}: {e} ({what})") from None
    if not rows:
        raise RunFileError(f"{path}: no rows ({what})")
    return rows


def read_npz(path: str | Path, what: str, keys: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """The arrays of a .npz the suite wrote (no pickles); ``keys`` must be among them."""
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"{path}: missing ({what})")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, EOFError, ValueError, KeyError, OSError, zipfile.LargeZipFile) as e:
        detail = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise RunFileError(f"{path}: truncated or corrupt ({what}: {detail})") from None
    missing = [k for k in keys if k not in arrays]
    if missing:
        raise RunFileError(f"{path}: lacks {', '.join(missing)} ({what})")
    return arrays


def require_finite(path: str | Path, arrays: dict[str, np.ndarray], what: str) -> None:
    """Every float array in ``arrays`` holds finite values only."""
    for name, a in arrays.items():
        if a.dtype.kind == "f" and not np.isfinite(a).all():
            bad = int((~np.isfinite(a)).sum())
            raise RunFileError(f"{path}: {name} holds {bad} non-finite value{'s' * (bad != 1)} ({what})")


def finite_number(value, name: str, path: str | Path, what: str) -> float:
    """``value`` read from a file as a finite float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RunFileError(f"{path}: {name} = {value!r} is not a finite number ({what})")
    return float(value)
