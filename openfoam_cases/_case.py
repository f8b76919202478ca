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

from ._foam import foam_run, require_openfoam
from ._mesh import CaseError

TEMPLATE = Path(__file__).parent / "template"
CASE_FORMAT = {"periodic": 2, "tank": 1, "cascade": 2}
"""What interFoam computes in each kind of generated case, as a number written into its case.json
(``case_format``; none is 1): bumped whenever the generator changes the physics of that kind, so a
finished run of an older case is known as stale (the accuracy sweep runs it again).  periodic 2 and
cascade 2: the air held at rest along the slope (``_build.slope_forces``) and the inlet band."""


def check_end_time(end_time: float | None) -> None:
    if end_time is not None and not (end_time > 0 and math.isfinite(end_time)):
        raise CaseError(f"--end-time: must be a positive number of seconds, got {end_time!r}")


def write_case_atomically(out: str | Path, write: Callable[[Path], None], split_gravity: bool = True,
                          overlay: Path | None = None) -> Path:
    """Copy the template into a fresh folder beside ``out``, let ``write`` fill it in, and move it
    to ``out`` only once it is complete.  ``out`` must not exist: nothing a user ran is overwritten.
    Without ``split_gravity`` the slope-gravity source (fvOptions, URef) is left out; ``overlay``
    (a folder of case files) replaces template files."""
    out = Path(out)
    if out.exists():
        raise CaseError(f"--out: {out} exists; choose a new folder (a finished case is never overwritten)")
    require_openfoam()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        case = tmp / "case"
        shutil.copytree(TEMPLATE, case)
        if not split_gravity:
            (case / "0" / "URef").unlink()
            (case / "system" / "fvOptions").unlink()
        if overlay is not None:
            shutil.copytree(overlay, case, dirs_exist_ok=True)
        write(case)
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
