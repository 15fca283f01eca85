"""FMI 2.0 FMUs of the tire, the quarter car and the vertical car (``tmeasy fmu``)."""

from .build import build_fmu, fmi2_headers
from .models import MODELS, FmuModel, quarter_car_model, tire_model, vertical_car_model

__all__ = [
    "MODELS",
    "FmuModel",
    "build_fmu",
    "fmi2_headers",
    "quarter_car_model",
    "tire_model",
    "vertical_car_model",
]
