"""The numbers the paper publishes, stored once: Table 1 of Hopkins, M. A. and Hibler, W. D. III
(1991), "Numerical experiments on a compact, convergent system of ice floes", Annals of
Glaciology 15.

Table 1: the deviatoric principal stress sigma1' in pure shear (e_c = -e_v = 0.02 1/s,
kv = 100 N s/m), in units of P*/m^2, split into the parts carried by the normal and by the
tangential contact forces, for three friction coefficients mu. Only the total at mu = 0.5
enters floedem (the calibration of the densest state, config ``calibration.target``); the
other eight values are predictions to compare with (``results/tables/table1_vs_paper.csv``),
made before the project saw them: no parameter may be chosen to fit them.

This module imports nothing from floedem, so that any layer may read it.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

CITATION = ("Hopkins, M. A. and Hibler, W. D. III (1991): Numerical experiments on a compact, "
            "convergent system of ice floes. Annals of Glaciology 15.")


@dataclass(frozen=True)
class Table1Row:
    """One row of the paper's Table 1: sigma1' (P*/m^2) and its two parts at friction ``mu``."""

    mu: float
    normal: float
    tangential: float
    total: float


# The conditions of Table 1.
TABLE1_CONDITIONS: Mapping[str, float] = MappingProxyType({"e_c": 0.02, "e_v": -0.02, "kv": 100.0})

TABLE1: tuple[Table1Row, ...] = (
    Table1Row(mu=0.1, normal=5.98, tangential=0.27, total=6.25),
    Table1Row(mu=0.5, normal=6.05, tangential=0.84, total=6.90),
    Table1Row(mu=1.0, normal=6.60, tangential=1.18, total=7.78),
)

# The one value floedem is calibrated to (the total at this mu); every other one is a prediction.
CALIBRATION_MU: float = 0.5


def table1_row(mu: float) -> Table1Row:
    """The paper's Table 1 row at friction ``mu``; KeyError where the paper has none."""
    for row in TABLE1:
        if abs(row.mu - mu) < 1e-12:
            return row
    raise KeyError(f"the paper's Table 1 has no row at mu = {mu:g} "
                   f"(it has mu = {', '.join(f'{r.mu:g}' for r in TABLE1)})")
