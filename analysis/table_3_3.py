"""Table 3.3: the Table 3.2 laws over one orbital period (5896 s), where noise dominates."""

from ._section_3_5 import ORBIT_PERIOD, study
from .table_3_2 import CONTROLLERS

THESIS = {"Static PD+": (6.476, 4.489, 0.850), "Exponential PD+": (3.961, 4.171, 0.797)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    return study("table-3.3", "Table 3.3: static vs exponential PD+ over one orbit (5896 s)", CONTROLLERS, THESIS,
                 ORBIT_PERIOD, seeds or (1 if quick else 5))
