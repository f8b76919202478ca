"""What every generated case shares: the atomic write from the template, the mesh and its cell
centres, the fluid and gravity files."""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np
from foamlib import FoamFieldFile, FoamFile

from fishway import check_disk, check_memory, finite_number, mark_folder, read_json

from ._foam import foam_run, require_openfoam
from ._mesh import CaseError

TEMPLATE = Path(__file__).parent / "template"
CASE_INFO = "case.json"
"""What the generator decided (dx, cells, gravity split, sections); read back by run and summary."""
CASE_FORMAT = {"periodic": 3, "tank": 1, "cascade": 2}
"""What interFoam computes in each kind of generated case, as a number written into its case.json
(``case_format``; none is 1): bumped whenever the generator changes the physics of that kind, so a
finished run of an older case is known as stale (the accuracy sweep runs it again).  periodic 2 and
cascade 2: the air held at rest along the slope (``_build.slope_forces``) and the inlet band;
periodic 3: the gauges every fishway series shares (``fishway.SERIES_COLUMNS``: the water's
kinetic energy, the velocity probes), whose outputs an older case lacks."""


def check_end_time(end_time: float | None) -> None:
    if end_time is not None and not (end_time > 0 and math.isfinite(end_time)):
        raise CaseError(f"--end-time: must be a positive number of seconds, got {end_time!r}")


BYTES_PER_CELL = 2500
"""Peak memory of interFoam per cell (k-epsilon, 2D): 99.8 and 202.6 MB measured at 3 546 and
56 736 cells, so about 1.9 kB a cell over a base of about 95 MB per rank."""
BASE_BYTES_PER_RANK = 128 * 2**20
BYTES_PER_CELL_WRITTEN = 120
"""One written time folder per cell (binary): U, alpha, alphaPhi0, phi (faces), p, p_rgh and a
closure's k, epsilon/omega and nut, at 8 bytes a value."""


def check_case_size(n_cells: int, writes: int, out: str | Path) -> None:
    """Refuse a case whose mesh would not fit in memory (one rank) or whose time folders would not
    fit on the disk under ``out``, with the estimate and the option to change."""
    check_memory(BASE_BYTES_PER_RANK + BYTES_PER_CELL * n_cells, f"{n_cells:.3g} cells", "--dx")
    check_disk(BYTES_PER_CELL_WRITTEN * n_cells * writes, out, f"{writes} time folders of {n_cells:.3g} cells",
               "--dx (or the scene's run.output_interval)")


def _copy_plain(src: Path, dst: Path) -> None:
    """Copy a folder of case files; files and folders take the umask (the package's own modes stay)."""
    dst.mkdir(exist_ok=True)
    for p in src.iterdir():
        if p.is_dir():
            _copy_plain(p, dst / p.name)
        else:
            shutil.copyfile(p, dst / p.name)


def write_case_atomically(out: str | Path, write: Callable[[Path], None], split_gravity: bool = True,
                          overlay: Path | None = None) -> Path:
    """Copy the template into a fresh folder beside ``out``, let ``write`` fill it in, and move it
    to ``out`` only once it is complete.  ``out`` must be new (or an empty folder): nothing a user
    ran is overwritten.  Without ``split_gravity`` the slope-gravity source (fvOptions, URef) is
    left out; ``overlay`` (a folder of case files) replaces template files."""
    out = Path(out)
    if out.exists() and not (out.is_dir() and not any(out.iterdir())):
        raise CaseError(f"--out: {out} exists; choose a new folder (a finished case is never overwritten)")
    require_openfoam()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CaseError(f"--out: {out.parent} cannot be made ({e.strerror or e})") from None
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        case = tmp / "case"
        _copy_plain(TEMPLATE, case)
        if not split_gravity:
            (case / "0" / "URef").unlink()
            (case / "system" / "fvOptions").unlink()
        if overlay is not None:
            _copy_plain(overlay, case)
        mark_folder(case, "interFoam")
        write(case)
        if out.exists():
            out.rmdir()  # the empty folder the case replaces
        os.replace(case, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def write_fluid(case: Path, scene, g: tuple[float, float]) -> None:
    """constant/g (the gravity the solver gets) and the water's properties from ``[fluid]``."""
    FoamFile(case / "constant" / "g")["value"] = [float(g[0]), float(g[1]), 0.0]
    tp = FoamFile(case / "constant" / "transportProperties")
    tp["water", "nu"] = float(scene.fluid.kinematic_viscosity)
    tp["water", "rho"] = float(scene.fluid.density)


def mesh_and_centres(case: Path) -> np.ndarray:
    """blockMesh, checkMesh (which must say "Mesh OK."), topoSet where the case has a topoSetDict,
    and the cell centres: written once to constant/C, returned as (n, 2) (m)."""
    foam_run(["blockMesh"], case, "blockMesh")
    foam_run(["checkMesh"], case, "checkMesh")
    if "Mesh OK." not in (case / "log.checkMesh").read_text(errors="replace"):
        raise CaseError(f"{case}: checkMesh did not pass; see {case / 'log.checkMesh'}")
    if (case / "system" / "topoSetDict").exists():
        foam_run(["topoSet"], case, "topoSet")
    foam_run(["postProcess", "-func", "writeCellCentres", "-time", "0"], case, "writeCellCentres")
    for extra in ("Cx", "Cy", "Cz", "V"):
        (case / "0" / extra).unlink(missing_ok=True)
    (case / "0" / "C").replace(case / "constant" / "C")
    return np.asarray(FoamFieldFile(case / "constant" / "C").internal_field, float)[:, :2]


def read_case_info(case: Path) -> dict:
    """The generator's record of a case (case.json), checked: a bad one is named in one line."""
    path = Path(case) / CASE_INFO
    if not Path(case).is_dir():
        raise CaseError(f"{case}: no such case folder")
    if not path.exists():
        raise CaseError(f"{case}: not an interFoam case written by `python -m openfoam_cases build` (no {CASE_INFO})")
    what = "the case's settings, written by python -m openfoam_cases build"
    info = read_json(path, what, keys=("dx", "end_time", "output_interval", "wall_time_s"))
    for key in ("dx", "end_time", "output_interval", "wall_time_s"):
        finite_number(info[key], key, path, what)
    return info
