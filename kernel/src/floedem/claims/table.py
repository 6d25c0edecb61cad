"""The claims table, ``results/tables/claims.csv``: every claim's rows in one table
(:data:`CLAIMS_COLUMNS`)."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

import pandas as pd
import xarray as xr

from ..data.io import write_csv_atomic
from .contacts import contact_table
from .network import network_control, network_kept
from .orientation import failing_by_orientation
from .similarity import kv_changes_shape, similar_across_mu
from .divergence import (contact_network, divergence_mechanism, divergent_curve_ends,
                         divergent_stress_fall, stress_fall_fastest)
from .friction import friction_breadth, friction_parts, normality, shape
from .series import interval_table
from .size import doubled_cell
from .verdicts import Settings
from .viscosity import (failing_fraction_with_K, failing_rise_beyond_step_error,
                        kv_moves_toward_convergence, largest_shift_at_uniaxial,
                        near_infinite_viscosity, uniaxial_stresses)

CLAIMS_COLUMNS = ("claim", "paper_says", "quantity", "value", "uncertainty", "verdict",
                  "test", "t", "p", "p_opposite", "confidence", "number", "effect", "direction", "reference",
                  "tolerance", "n", "unit", "uncertainty_from", "detail", "flagged")


def claims_table(curves: Mapping[str, xr.Dataset], sweeps: Iterable = (),
                 divergence: Iterable = (), settings: Settings = Settings(),
                 contacts: Iterable = ()) -> pd.DataFrame:
    """Every claim (:data:`CLAIMS_COLUMNS`, one row per comparison), each verdict at
    ``settings.confidence``. ``curves``: yield-curve datasets by set (``friction``,
    ``damping``, ``divergence``, ``size_check``; a missing set gives rows that are not
    resolved); ``sweeps``: the sweep experiments (claim 10); ``divergence``: the divergence
    experiments (claim 11's fall rate and mechanism). Experiments are datasets, paths, or
    already an :func:`interval_table`."""
    tolerances = settings.tolerances
    fr, dm = curves.get("friction"), curves.get("damping")
    dv, sz = curves.get("divergence"), curves.get("size_check")
    iv_sweep = sweeps if isinstance(sweeps, pd.DataFrame) else interval_table(sweeps)
    iv_div = divergence if isinstance(divergence, pd.DataFrame) else interval_table(divergence)
    ct = contacts if isinstance(contacts, pd.DataFrame) else contact_table(
        contacts, settings.orientation_bins)
    rows = [*friction_parts(fr), *friction_breadth(fr), *normality(fr),
            *kv_moves_toward_convergence(dm), *largest_shift_at_uniaxial(dm),
            *uniaxial_stresses(dm, tolerances), *near_infinite_viscosity(dm),
            *failing_fraction_with_K(dm), *failing_rise_beyond_step_error(dm, settings.step_error),
            *contact_network(iv_sweep, tolerances), *network_kept(ct, tolerances),
            *network_control(ct, tolerances), *normality(dm, "kv"),
            *divergent_stress_fall(dv), *stress_fall_fastest(iv_div, settings.stress_floor),
            *divergence_mechanism(iv_div),
            *divergent_curve_ends(dv, tolerances), *doubled_cell(sz, tolerances),
            *shape(fr, tolerances), *similar_across_mu(fr, tolerances),
            *kv_changes_shape(dm, tolerances), *failing_by_orientation(ct)]
    ids = [r.claim for r in rows]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"claims: duplicate claim ids {dup}")
    return pd.DataFrame([r.at_confidence(settings.confidence).as_dict() for r in rows],
                        columns=list(CLAIMS_COLUMNS))


def write_claims(curves: Mapping[str, xr.Dataset], path, **kw) -> Path:
    """Write :func:`claims_table` as CSV with :data:`CLAIMS_COLUMNS`."""
    return write_csv_atomic(claims_table(curves, **kw), path)
