"""What each open passage does to Table I (§IV-A): a paired sensitivity study of the readings (A-220).

Table I is evaluated under the ``paper`` profile, under every other value of each reading of
``refimpl.readings.READINGS`` changed alone, and under the ``companion`` profile; each row's change is
a paired difference per mission with a 95 % interval (``study``, its ``results``; run locally or on a
Dask cluster, ``cluster``), reported as Markdown tables and a
heat map (``report``). ``refimpl sensitivity`` runs it from the command line (``command``).
"""

from .cluster import dask_executor
from .report import Gap, format_study, iteration_gap, study_json, write_heatmap
from .results import Contrast, Effect, Study
from .study import MISSIONS, SEEDS, Variant, sensitivity, variants

__all__ = [
    "MISSIONS",
    "SEEDS",
    "Contrast",
    "Effect",
    "Gap",
    "Study",
    "Variant",
    "dask_executor",
    "format_study",
    "iteration_gap",
    "sensitivity",
    "study_json",
    "variants",
    "write_heatmap",
]
