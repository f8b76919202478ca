"""fishway-mps: MPS and interFoam side by side on the same periodic fishway: one snapshot type,
metrics as pure functions, and the report."""

from ._grid import Grid, TimeMeanOnGrid, interpolate
from ._metrics import (
    dips_then_peaks,
    relative_difference,
    scalar_difference,
    surface_difference,
    surface_peak,
    velocity_difference,
)
from ._report import CompareError, compare_runs
from ._snapshot import mps_snapshots, read_snapshots, vof_snapshots

__all__ = [
    "CompareError",
    "Grid",
    "TimeMeanOnGrid",
    "compare_runs",
    "dips_then_peaks",
    "interpolate",
    "mps_snapshots",
    "read_snapshots",
    "relative_difference",
    "scalar_difference",
    "surface_difference",
    "surface_peak",
    "velocity_difference",
    "vof_snapshots",
]
