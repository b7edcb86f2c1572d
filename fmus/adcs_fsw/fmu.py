"""FMI 2.0 co-simulation adapter of the AdcsFsw model (all logic is in model.py)."""
from ..common.fmi import AdcsSlave
from .interface import ADCS_FSW
from .model import FswModel


class AdcsFsw(AdcsSlave):
    interface = ADCS_FSW
    model_class = FswModel
