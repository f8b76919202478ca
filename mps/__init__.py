"""fishway-mps: the semi-implicit MPS method of Koshizuka & Oka as the seed paper uses it
(Gotoh, Sakai & Shibahara), driven by scene files."""

from ._effects import EFFECTS
from ._fishway import analyse_run
from ._pressure import PRESSURE_SOLVERS
from ._scene import Scene, SceneError, load_scene
from ._simulation import Constants, RunInterrupted, Simulation, SimulationError
from ._stages import GRADIENTS, SOURCES
from ._validation import front_error, martin_moyce

__all__ = [
    "EFFECTS",
    "GRADIENTS",
    "PRESSURE_SOLVERS",
    "SOURCES",
    "Constants",
    "RunInterrupted",
    "Scene",
    "SceneError",
    "Simulation",
    "SimulationError",
    "analyse_run",
    "front_error",
    "load_scene",
    "martin_moyce",
]
