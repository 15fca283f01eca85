"""Published parameter sets, one module or data file each, citing its source.

- ``paper``: Rill & Hirschberg 2009 (module :mod:`.rill_hirschberg_2009`);
- ``hmmwv``, ``hmmwv-converted``, ``suv-converted``: the values of Project
  Chrono's TMeasy tire files (BSD-3-Clause, see ``LICENSE-chrono``), stored
  as tmeasy-sym TOML files in this folder (:data:`TOML_SETS`).
"""

from .rill_hirschberg_2009 import quarter_car as paper_quarter_car
from .rill_hirschberg_2009 import tire as paper_tire

#: Built-in sets stored as TOML files in this package: name -> file name.
TOML_SETS = {
    "hmmwv": "hmmwv.toml",
    "hmmwv-converted": "hmmwv-converted.toml",
    "suv-converted": "suv-converted.toml",
}

__all__ = ["TOML_SETS", "paper_quarter_car", "paper_tire"]
