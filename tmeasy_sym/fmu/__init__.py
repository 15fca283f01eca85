"""FMI 2.0 FMUs of the tire, the quarter car and the vertical car (``tmeasy fmu``), and
co-simulation FMUs of sampled systems (:mod:`tmeasy_sym.fmu.sampled`), the models of other
packages joining ``tmeasy fmu`` through :mod:`tmeasy_sym.fmu.plugins`."""

from .build import build_fmu, fmi2_headers
from .models import MODELS, FmuModel, quarter_car_model, tire_model, vertical_car_model
from .plugins import FmuPlugin, fmu_plugins
from .sampled import SampledModel, build_sampled_fmu

__all__ = [
    "MODELS",
    "FmuModel",
    "FmuPlugin",
    "SampledModel",
    "build_fmu",
    "build_sampled_fmu",
    "fmi2_headers",
    "fmu_plugins",
    "quarter_car_model",
    "tire_model",
    "vertical_car_model",
]
