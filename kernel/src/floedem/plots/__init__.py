"""Every figure, from stored results alone, one module per family:

- :mod:`~floedem.plots.control_area`: Figure 1, the periodic cell and its contact forces;
- :mod:`~floedem.plots.yield_curves`: Figures 2-4, yield curves in principal-stress space;
- :mod:`~floedem.plots.curve_checks`: the normal flow rule, failing contacts, the size check;
- :mod:`~floedem.plots.convergence`: run time against error, the quality of the flags;
- :mod:`~floedem.plots.calibration`: the preparation's sensitivity (the calibration);
- :mod:`~floedem.plots.sensitivity`: the model's sensitivity to each open choice;
- :mod:`~floedem.plots.size_convergence`: the yield points against the cell size.

The table of every figure (name, rule, sets, function, size, caption) is
:mod:`floedem.workflow.figures`; :func:`~floedem.plots.draw.draw` draws one of them;
:mod:`~floedem.plots.canvas` draws on an Agg canvas of the table's size and writes
every figure atomically; :mod:`~floedem.plots.style` holds what they share, among it the red
circle over a flagged point (:func:`mark_flagged`).
"""

import importlib

from .draw import draw, plot_function  # eager: the function, not the module of its name

# what each name is imported from, on first use (PEP 562): a job that draws one figure imports
# that figure's module alone, not every family's and the studies behind them
_FROM = {
    "plot_sensitivity": "calibration", "DPI": "canvas", "new_figure": "canvas",
    "pixel_size": "canvas", "save": "canvas", "fig1": "control_area",
    "plot_flag_quality": "convergence", "plot_runtime_vs_error": "convergence",
    "fig_failing_fraction": "curve_checks", "fig_normality": "curve_checks",
    "fig_size_check": "curve_checks",
    "plot_kv_limit": "limit", "plot_model_sensitivity": "sensitivity",
    "plot_size_convergence": "size_convergence", "STRESS_LABEL": "style",
    "mark_flagged": "style", "fig2": "yield_curves", "fig3": "yield_curves",
    "fig4": "yield_curves", "FIGURES": "..workflow.figures", "FigureSpec": "..workflow.figures",
}


def __getattr__(name: str):
    if name == "FIGSIZE":
        from ..workflow.figures import FIGURES
        value = {n: f.size for n, f in FIGURES.items() if f.size is not None}
    elif name in _FROM:
        module = _FROM[name]
        value = getattr(importlib.import_module(module if module.startswith("..") else f".{module}",
                                                __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list:
    return sorted(set(globals()) | set(__all__))


__all__ = ["DPI", "FIGSIZE", "FIGURES", "FigureSpec", "STRESS_LABEL", "draw", "fig1", "fig2", "fig3",
           "fig4", "fig_failing_fraction", "fig_normality", "fig_size_check", "mark_flagged",
           "new_figure", "pixel_size", "plot_flag_quality", "plot_kv_limit", "plot_model_sensitivity",
           "plot_function", "plot_runtime_vs_error", "plot_sensitivity", "plot_size_convergence",
           "save"]
