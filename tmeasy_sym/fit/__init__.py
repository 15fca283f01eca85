"""Fitting TMeasy parameters to a Magic Formula file or measured points (docs/model/fit.md)."""

from .data import FitData, csv_data, tir_data
from .fit import FitResult, fit_tire

__all__ = ["FitData", "FitResult", "csv_data", "fit_tire", "tir_data"]
