"""fishway-mps: the semi-implicit MPS method of Koshizuka & Oka as the seed paper uses it
(Gotoh, Sakai & Shibahara), driven by scene files."""

from fishway import Scene, SceneError, front_error, martin_moyce

from ._checks import check_mps_scene, load_scene
from ._constants import Constants
from ._effects import EFFECTS
from ._fishway import analyse_run
from ._levels import step_water
from ._pressure import PRESSURE_SOLVERS
from ._simulation import RunInterrupted, Simulation, SimulationError
from .stages import GRADIENTS, LAPLACIANS, REGULARISERS, SOURCES, SURFACES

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
