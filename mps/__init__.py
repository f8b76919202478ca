"""fishway-mps: the semi-implicit MPS method of Koshizuka & Oka as the seed paper uses it
(Gotoh, Sakai & Shibahara), driven by scene files."""

from ._effects import EFFECTS
from ._pressure import PRESSURE_SOLVERS
from ._scene import Scene, SceneError, load_scene
from ._simulation import Constants, Simulation, SimulationError
from ._stages import GRADIENTS, SOURCES
from ._validation import front_error, martin_moyce

__all__ = [
    "EFFECTS",
    "GRADIENTS",
    "PRESSURE_SOLVERS",
    "SOURCES",
    "Constants",
    "Scene",
    "SceneError",
    "Simulation",
    "SimulationError",
    "front_error",
    "load_scene",
    "martin_moyce",
]
