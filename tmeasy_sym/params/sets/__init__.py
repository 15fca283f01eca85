"""Published parameter sets, one module each, citing its source."""

from .rill_hirschberg_2009 import quarter_car as paper_quarter_car
from .rill_hirschberg_2009 import tire as paper_tire

__all__ = ["paper_quarter_car", "paper_tire"]
