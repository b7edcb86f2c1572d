"""FMI 2.0 co-simulation adapter of the Sensors model (all logic is in model.py)."""
from ..common.fmi import AdcsSlave
from .interface import SENSORS
from .model import SensorsModel


class Sensors(AdcsSlave):
    interface = SENSORS
    model_class = SensorsModel
