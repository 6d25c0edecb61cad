"""Draw a figure of the figure table (:mod:`floedem.workflow.figures`) from loaded data: the
table names each figure's function as ``module.name`` in this package."""

from __future__ import annotations

import importlib
from typing import Callable, Optional

from ..workflow.figures import FigureSpec


def plot_function(figure: FigureSpec) -> Callable:
    """The plotting function the table names for ``figure``."""
    module, _, name = figure.function.rpartition(".")
    return getattr(importlib.import_module(f"{__package__}.{module}"), name)


def draw(figure: FigureSpec, path, curves: Optional[dict] = None, snapshot=None, series=()):
    """Draw ``figure`` to ``path``: from the snapshot (no sets), the one set's yield curves, or
    every set's as a list (then the series, where it reads them)."""
    if not figure.sets:
        args = (snapshot,)
    elif len(figure.sets) == 1:
        args = (curves[figure.sets[0]],)
    else:
        args = ([curves[s] for s in figure.sets],)
    if figure.series:
        args += (list(series),)
    return plot_function(figure)(*args, path)
