"""Drake models of the OSCAR-6 arm, its wrist RgbdSensor, the table and the target."""

from plants.camera import Observation
from plants.oscar import CAMERA_MODES, GOAL_HEIGHT, OscarPlant
from plants.parameters import NOMINAL, PlantParameters

__all__ = ["CAMERA_MODES", "GOAL_HEIGHT", "NOMINAL", "Observation", "OscarPlant", "PlantParameters"]
