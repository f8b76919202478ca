"""fishway-mps: the stock interFoam (VOF) reference of the periodic pool-and-weir fishway,
generated from the same scene files as the MPS runs (OpenFOAM v1912, nothing compiled); also the
closed dam-break tank of a tank scene and the N-pool cascade that cross-checks the periodic pool."""

from ._build import build_case, load_fishway_scene
from ._cascade import CascadeMesh, build_cascade_case
from ._case import CASE_FORMAT, read_case_info
from ._fields import CaseFields
from ._foam import FoamError, have_openfoam, openfoam_version
from ._levels import build_level_case, step_alpha
from ._mesh import CaseError, PoolMesh, split_gravity
from ._results import water_snapshots
from ._run import FoamInterrupted, measure_case, run_case

__all__ = [
    "openfoam_version",
    "CASE_FORMAT",
    "CaseFields",
    "CascadeMesh",
    "CaseError",
    "FoamError",
    "FoamInterrupted",
    "PoolMesh",
    "build_cascade_case",
    "build_case",
    "build_level_case",
    "have_openfoam",
    "load_fishway_scene",
    "read_case_info",
    "measure_case",
    "run_case",
    "split_gravity",
    "step_alpha",
    "water_snapshots",
]
