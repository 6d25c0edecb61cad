"""floedem: yield curves of sea ice (and granular materials) from viscous-plastic disk
simulations in a deforming periodic cell, after Hopkins & Hibler (1991)."""

from .kernel import (
    BUILD_FLAGS,
    KERNEL_HASH,
    InstabilityError,
    Phase,
    PhaseResult,
    SolverError,
    State,
    Stop,
    implicit_time_step,
    run_phase,
    time_step,
)

__version__ = "0.1.0"

__all__ = [
    "BUILD_FLAGS", "KERNEL_HASH", "InstabilityError", "Phase", "PhaseResult", "SolverError", "State",
    "Stop", "implicit_time_step", "run_phase", "time_step", "__version__",
]
