"""fishway-mps: the stock interFoam (VOF) reference of the periodic pool-and-weir fishway,
generated from the same scene files as the MPS runs (OpenFOAM v1912, nothing compiled)."""

from ._build import build_case, load_fishway_scene, read_case_info
from ._foam import FoamError, have_openfoam
from ._mesh import CaseError, PoolMesh, split_gravity

__all__ = [
    "CaseError",
    "FoamError",
    "PoolMesh",
    "build_case",
    "have_openfoam",
    "load_fishway_scene",
    "read_case_info",
    "split_gravity",
]
