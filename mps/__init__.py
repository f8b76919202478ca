"""fishway-mps: the semi-implicit MPS method of Koshizuka & Oka as the seed paper uses it
(Gotoh, Sakai & Shibahara), driven by scene files."""

import os

# Set before numba first starts its OpenMP threads: libgomp's default spin-wait makes a two-thread
# step crawl while another process holds a core (docs/notes/2026-12-24-two-thread-scaling.md).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from fishway import Scene, SceneError, front_error, martin_moyce  # noqa: E402

from ._checks import check_mps_scene, load_scene  # noqa: E402
from ._constants import Constants  # noqa: E402
from ._effects import EFFECTS  # noqa: E402
from ._fishway import analyse_run  # noqa: E402
from ._levels import step_water  # noqa: E402
from ._pressure import PRESSURE_SOLVERS  # noqa: E402
from ._simulation import RunInterrupted, Simulation, SimulationError  # noqa: E402
from .stages import GRADIENTS, LAPLACIANS, REGULARISERS, SOURCES, SURFACES  # noqa: E402

__all__ = [
    "EFFECTS",
    "GRADIENTS",
    "LAPLACIANS",
    "PRESSURE_SOLVERS",
    "REGULARISERS",
    "SOURCES",
    "SURFACES",
    "Constants",
    "RunInterrupted",
    "Scene",
    "SceneError",
    "Simulation",
    "SimulationError",
    "analyse_run",
    "check_mps_scene",
    "front_error",
    "load_scene",
    "martin_moyce",
    "step_water",
]
