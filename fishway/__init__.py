"""The solver-neutral core of fishway-mps: what the MPS solver, the interFoam cases and the
comparison share.  So far: the files a run writes and reads back (atomic, umask, one-line
errors), run folders (which tool wrote one, a lock while one works in it), guards of memory and
disk, stopping at a safe point on a signal, checked command-line numbers, and escaping of scene
text."""

from ._cli import finite_float, from_environment, nonnegative_float, positive_float, positive_int, run_command
from ._files import (
    RunFileError,
    atomic_write,
    file_mode,
    finite_number,
    folder_mode,
    read_csv_rows,
    read_json,
    read_npz,
    read_text,
    require_finite,
    to_jsonable,
    write_atomically,
    write_csv,
    write_json,
)
from ._folders import FolderLock, claim_folder, folder_tool, mark_folder
from ._machine import TooLargeError, available_memory, check_disk, check_memory, free_disk
from ._signals import StopRequest
from ._text import html_text, markdown_code, markdown_text, plot_text, toml_string

__all__ = [
    "FolderLock",
    "RunFileError",
    "StopRequest",
    "TooLargeError",
    "atomic_write",
    "available_memory",
    "check_disk",
    "check_memory",
    "claim_folder",
    "file_mode",
    "finite_number",
    "finite_float",
    "folder_mode",
    "folder_tool",
    "free_disk",
    "from_environment",
    "html_text",
    "mark_folder",
    "markdown_code",
    "markdown_text",
    "nonnegative_float",
    "plot_text",
    "positive_float",
    "positive_int",
    "read_csv_rows",
    "read_json",
    "read_npz",
    "read_text",
    "run_command",
    "require_finite",
    "to_jsonable",
    "toml_string",
    "write_atomically",
    "write_csv",
    "write_json",
]
