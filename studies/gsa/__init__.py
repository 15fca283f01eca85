"""Global sensitivity analysis of the hill and braking outputs (SALib, Dask).

Entry points: :func:`make_study` (checked definition), :func:`run_study`
(evaluate on Dask or in this process, write rows, analyse) and
:func:`write_report`.  Modules: :mod:`~studies.gsa.inputs` (names, ranges),
:mod:`~studies.gsa.outputs` (what a worker evaluates),
:mod:`~studies.gsa.methods` (Morris, Sobol, DGSM),
:mod:`~studies.gsa.runner` (batches, Dask), :mod:`~studies.gsa.store`
(rows on disk), :mod:`~studies.gsa.report` (Markdown and bar charts).
"""

from .analytic import Ishigami
from .inputs import Input, InputSpace, read_ranges
from .report import write_report
from .runner import StudyResult, run_study
from .study import Study, make_study

__all__ = [
    "Input",
    "InputSpace",
    "Ishigami",
    "Study",
    "StudyResult",
    "make_study",
    "read_ranges",
    "run_study",
    "write_report",
]
