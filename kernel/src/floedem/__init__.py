"""floedem: yield curves of sea ice (and granular materials) from viscous-plastic disk
simulations in a deforming periodic cell, after Hopkins & Hibler (1991)."""

from .core import (BUILD_FLAGS, CONSTANTS, Constants, KERNEL_HASH, VERSION, InstabilityError,
                   Phase, PhaseResult, SolverError, State, Stop, implicit_time_step, run_phase,
                   time_step)

__version__ = VERSION  # one source: kernel/pyproject.toml

__all__ = [
    "BUILD_FLAGS", "CONSTANTS", "Constants", "KERNEL_HASH", "InstabilityError", "Phase",
    "PhaseResult", "SolverError", "State",
    "Stop", "implicit_time_step", "run_phase", "time_step", "__version__",
]
