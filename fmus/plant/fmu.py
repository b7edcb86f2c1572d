"""FMI 2.0 co-simulation adapter of the Plant model (all logic is in model.py)."""
from ..common.fmi import AdcsSlave
from .interface import PLANT
from .model import PlantModel


class Plant(AdcsSlave):
    interface = PLANT
    model_class = PlantModel
