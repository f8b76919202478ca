"""A case's written fields, read with pyvista's OpenFOAM reader (VTK's vtkOpenFOAMReader): the
time folders it lists, the internal mesh at a time with its cell data (alpha.water, U, p, p_rgh,
k, epsilon, nut where written) and cell centres.  VTK keeps them in single precision (7 digits):
enough for the measures; the case generator takes its own cell centres from OpenFOAM's
writeCellCentres in double precision, for the initial water to 1e-12."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fishway import cell_dataset, offscreen_pyvista

from ._foam import FoamError


class CaseFields:
    """The written time folders of a reconstructed (serial) case ``case``; ``case.foam`` (an empty
    file the reader opens) is made if missing."""

    def __init__(self, case: str | Path):
        self.case = Path(case)
        marker = self.case / "case.foam"
        if not marker.exists():
            if not (self.case / "system" / "controlDict").is_file():
                raise FoamError(f"{self.case}: not an OpenFOAM case (no system/controlDict)")
            marker.write_text("")
        self._reader = offscreen_pyvista().OpenFOAMReader(str(marker))
        self._reader.cell_to_point_creation = False  # the cells' own values, not averaged to points
        self._reader.disable_all_patch_arrays()
        self._reader.enable_patch_array("internalMesh")

    def times(self, t_min: float = -math.inf) -> list[float]:
        """The written times (s) at or after ``t_min``, ascending."""
        return [float(t) for t in self._reader.time_values if t >= t_min - 1e-9]

    def mesh(self, t: float):
        """The internal mesh at the written time ``t`` with its cell data."""
        self._reader.set_active_time_value(t)
        blocks = self._reader.read()
        mesh = blocks["internalMesh"]
        if mesh is None or mesh.n_cells == 0:
            raise FoamError(f"{self.case}: no internal mesh at t = {t:g} s")
        return mesh

    def cell_arrays(self, t: float, names: tuple[str, ...]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(cell centres (n, 2), {name: cell values}) at ``t``; a field not written there is an error."""
        mesh = self.mesh(t)
        missing = [n for n in names if n not in mesh.cell_data]
        if missing:
            raise FoamError(f"{self.case}: {', '.join(missing)} not written at t = {t:g} s")
        return (np.asarray(mesh.cell_centers().points, float)[:, :2],
                {n: np.asarray(mesh.cell_data[n], float) for n in names})

    def field_dataset(self, t: float):
        """The cells at ``t`` with speed, pressure, vorticity and water (``fishway.cell_dataset``)."""
        return cell_dataset(self.mesh(t))
