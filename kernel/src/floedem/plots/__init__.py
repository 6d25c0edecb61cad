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

from .calibration import plot_sensitivity
from .canvas import DPI, new_figure, pixel_size, save
from .control_area import fig1
from .convergence import plot_flag_quality, plot_runtime_vs_error
from .curve_checks import fig_failing_fraction, fig_normality, fig_size_check
from .draw import draw, plot_function
from .limit import plot_kv_limit
from .sensitivity import plot_model_sensitivity
from .size_convergence import plot_size_convergence
from .style import STRESS_LABEL, mark_flagged
from .yield_curves import fig2, fig3, fig4
from ..workflow.figures import FIGURES, FigureSpec

FIGSIZE = {name: f.size for name, f in FIGURES.items() if f.size is not None}

__all__ = ["DPI", "FIGSIZE", "FIGURES", "FigureSpec", "STRESS_LABEL", "draw", "fig1", "fig2", "fig3",
           "fig4", "fig_failing_fraction", "fig_normality", "fig_size_check", "mark_flagged",
           "new_figure", "pixel_size", "plot_flag_quality", "plot_kv_limit", "plot_model_sensitivity",
           "plot_function", "plot_runtime_vs_error", "plot_sensitivity", "plot_size_convergence",
           "save"]
