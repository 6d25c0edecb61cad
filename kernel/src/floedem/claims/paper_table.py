"""The paper's Table 1 beside floedem's, ``results/tables/table1_vs_paper.csv``
(:data:`TABLE1_VS_PAPER_COLUMNS`): sigma1' and its normal and tangential parts in pure shear
at the friction set's kv, per mu, with the standard error over samples.

Only the paper's total at mu = 0.5 enters floedem (the calibration of the densest state,
:data:`floedem.data.paper.CALIBRATION_MU`); the other eight values of the paper's table are
predictions, made before the project saw them, and no parameter is chosen to fit them."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
import xarray as xr

from ..analysis import mean_se
from ..data import paper
from ..data.io import write_csv_atomic
from .friction import PURE_SHEAR
from .geometry import _at, _curves_by_value, per_seed

TABLE1_VS_PAPER_COLUMNS = ("mu", "part", "paper", "floedem", "uncertainty", "difference",
                           "relative_difference")

# part -> the yield curves' variable (its per-run values: <name>_raw)
PARTS = {"normal": "sigma_dev_normal", "tangential": "sigma_dev_tangential", "total": "sigma_dev"}


def table1_vs_paper(fr: xr.Dataset, kv: Optional[float] = None) -> pd.DataFrame:
    """Per mu of the friction set that the paper's Table 1 has, and per part (normal,
    tangential, total): the paper's value, floedem's (the mean over samples of sigma1' at
    pure shear, each sample's orientations averaged first, P*/m^2), its standard error over
    the samples (NaN with one), floedem minus the paper and that over the paper's value.
    ``kv``: the curves' kv to take (default: the paper's, 100); a mu without a curve at it
    is left out."""
    kv = paper.TABLE1_CONDITIONS["kv"] if kv is None else float(kv)
    rows = []
    for mu, curve in _curves_by_value(fr).items():
        if not np.isclose(float(fr["kv"].sel(curve=curve)), kv):
            continue
        try:
            theirs = paper.table1_row(mu)
        except KeyError:
            continue
        for part, name in PARTS.items():
            ours = mean_se(_at(per_seed(fr, curve, name), PURE_SHEAR).values)
            ref = float(getattr(theirs, part))
            rows.append(dict(mu=mu, part=part, paper=ref, floedem=ours.value,
                             uncertainty=ours.se, difference=ours.value - ref,
                             relative_difference=(ours.value - ref) / ref if ref else math.nan))
    if not rows:
        raise ValueError(f"table1_vs_paper: no curve at kv = {kv:g} and a mu of the paper's "
                         f"Table 1 ({', '.join(f'{r.mu:g}' for r in paper.TABLE1)})")
    return pd.DataFrame(rows, columns=list(TABLE1_VS_PAPER_COLUMNS))


def write_table1_vs_paper(fr: xr.Dataset, path, **kw) -> Path:
    """Write :func:`table1_vs_paper` as CSV with exactly :data:`TABLE1_VS_PAPER_COLUMNS`."""
    return write_csv_atomic(table1_vs_paper(fr, **kw), path)
