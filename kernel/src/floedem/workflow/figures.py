"""Every figure of the project, in one table: its name (the file results/figures/<name>.png),
the rule that makes it, the yield-curve sets it reads, its plotting function, its size and the
report's caption. The rules (``workflow/rules/*.smk`` through :mod:`floedem.workflow.products`),
``workflow/scripts/figure.py``, :mod:`floedem.plots` (sizes, and the function that draws each:
:func:`floedem.plots.draw.draw`) and the report read it; nothing else lists a figure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

ALL_SETS = ("friction", "damping", "divergence", "size_check")


@dataclass(frozen=True)
class FigureSpec:
    """One figure. ``function``: ``module.name`` in :mod:`floedem.plots`; ``size``: inches
    (None: the function sizes it by its content); ``sets``: the yield-curve sets it reads
    (rule yield_curve_figure), in the order it draws them; ``series``: it also reads a few
    experiments' interval series; ``pdf``: a PDF is written beside the PNG."""

    name: str
    rule: str
    function: str
    caption: str
    size: Optional[tuple] = None
    sets: tuple = ()
    series: bool = False
    pdf: bool = False

    @property
    def path(self) -> str:
        return f"results/figures/{self.name}.png"


FIGURES = {f.name: f for f in (
    FigureSpec(
        "fig1", "fig1", "control_area.fig1", size=(6.0, 6.0), pdf=True,
        caption="The periodic cell with its disks (periodic images at the edges) and a bar at "
                "every contact, centred on the contact point, width proportional to the contact "
                "force, along the force direction (Figure 1 of the paper)."),
    FigureSpec(
        "fig2", "yield_curve_figure", "yield_curves.fig2", size=(6.0, 7.5), sets=("friction",),
        pdf=True,
        caption="Yield curves of the friction set (kv = 100 N s/m) in principal-stress space, in "
                "P*/m^2, one per friction coefficient, each point with its mirror about sigma1 = "
                "sigma2, error bars from the sample spread, strain-rate vectors at the mu = 1.0 "
                "points and the fitted Hibler ellipse dashed (Figure 2)."),
    FigureSpec(
        "fig3", "yield_curve_figure", "yield_curves.fig3", size=(6.0, 7.5), sets=("damping",),
        pdf=True,
        caption="Yield curves of the damping set (mu = 0.5) for kv = 25 (triangles), 100 "
                "(squares) and 2000 (diamonds) N s/m, in P*/m^2, with the fitted ellipses "
                "(Figure 3)."),
    FigureSpec(
        "fig4", "yield_curve_figure", "yield_curves.fig4", size=(6.0, 7.0),
        sets=("divergence",), pdf=True,
        caption="The complete, deformation-dependent yield curve of the divergence runs (mu = "
                "0.5, kv = 2000) with the kv = 2000 sweep, read from the averaging intervals "
                "ending at the configured times (Figure 4)."),
    FigureSpec(
        "normality", "yield_curve_figure", "curve_checks.fig_normality", size=(10.0, 4.0),
        sets=ALL_SETS, pdf=True,
        caption="Deviation of the applied strain-rate vector from the outward normal of the "
                "measured yield curve, in degrees, against the strain-rate ratio e_v / e_c, per "
                "set: a test of the normal flow rule."),
    FigureSpec(
        "failing_fraction", "yield_curve_figure", "curve_checks.fig_failing_fraction",
        size=(12.0, 4.0), sets=ALL_SETS, series=True, pdf=True,
        caption="Fraction of failing contacts (normal force at the plastic limit P*) and "
                "coordination number against K = <d> e_c kv / P*, and their evolution interval "
                "by interval for a few experiments."),
    FigureSpec(
        "size_check", "yield_curve_figure", "curve_checks.fig_size_check", size=(10.0, 4.5),
        sets=("size_check",), pdf=True,
        caption="Yield curve of the doubled cell (twice the area and N) against the normal cell "
                "with the range of its samples, and the verdict whether every doubled point lies "
                "within the range."),
    FigureSpec(
        "runtime_vs_error", "runtime_vs_error_figure", "convergence.plot_runtime_vs_error",
        size=(20.0, 4.8),
        caption="Wall time per experiment against its error, per kv, for the safety-factor sweep "
                "and for each N in pure shear, and the chatter statistic and the half-step check "
                "against the error of every judged run, with their thresholds."),
    FigureSpec(
        "flag_quality", "flag_quality", "convergence.plot_flag_quality", size=(15.0, 8.0),
        caption="For each candidate flag, the share of the runs past the tolerance that it "
                "misses and of the runs under 0.5% error that it flags, against its threshold; "
                "the experiments' own thresholds marked."),
    FigureSpec(
        "kv_limit", "limit_products", "limit.plot_kv_limit", size=(10.0, 4.4),
        caption="The implicit scheme's yield points (sigma_c, sigma_v) in pure and mixed "
                "strain-rate ratios at increasing kv, with the explicit checks and the "
                "extrapolated infinite-viscosity limit, and the approach of sigma1' over the mean "
                "stress to its limit against 1/kv, the seeds' noise dotted."),
    FigureSpec(
        "size_convergence", "size_convergence_figure", "size_convergence.plot_size_convergence",
        caption="The yield points' mean stress and sigma1' against the number of disks N, in "
                "P*/m^2, with the spread over samples (each the mean of its two orientations), "
                "and that spread over the mean stress against N with its fitted c N^(-1/2) and "
                "the tolerance."),
    FigureSpec(
        "preparation_sensitivity", "calibration_table", "calibration.plot_sensitivity",
        caption="Pure-shear and isotropic stresses against each preparation parameter varied "
                "alone, in P*/m^2, with the defaults' run in every panel and the published "
                "pure-shear value."),
    FigureSpec(
        "model_sensitivity", "model_sensitivity", "sensitivity.plot_model_sensitivity",
        caption="Change of the pure-shear deviatoric principal stress parts (normal, tangential, "
                "total, in P*/m^2) against the default for each choice changed alone, with two "
                "standard errors (hollow markers: other samples, not paired per seed); below, "
                "each reading of the model on the friction set against mu: the tangential share "
                "of the total, the total and the fitted ellipse's aspect ratio, beside the "
                "paper's Table 1 (stars; dashed: recalibrated; red circles: flagged runs)."),
)}


def made_by(*rules: str) -> tuple:
    """The names of the figures the given rules make, in the table's order."""
    return tuple(name for name, f in FIGURES.items() if f.rule in rules)
