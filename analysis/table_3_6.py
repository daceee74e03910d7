"""Table 3.6: the Table 3.5 laws over one orbital period (5896 s)."""

from ._section_3_5 import ORBIT_PERIOD, study
from .table_3_5 import CONTROLLERS

THESIS = {"Static PD+": (1.005, 4.149, 0.469), "Variable PD+": (0.850, 4.152, 0.822)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    return study("table-3.6", "Table 3.6: static vs variable-gain PD+ over one orbit (5896 s)", CONTROLLERS, THESIS,
                 ORBIT_PERIOD, seeds or (1 if quick else 5))
