"""floedem: yield curves of sea ice (and granular materials) from viscous-plastic disk
simulations in a deforming periodic cell, after Hopkins & Hibler (1991)."""

try:
    from . import _kernel  # noqa: F401 (the compiled kernel: named here where it is missing)
except ImportError as e:
    raise ImportError(f"the kernel is not built: run make install (floedem._kernel does not "
                      f"import: {e})") from None
from .core import (BUILD_FLAGS, CONSTANTS, Constants, KERNEL_HASH, VERSION, InstabilityError,
                   Phase, PhaseResult, SolverError, State, Stop, implicit_time_step, run_phase,
                   time_step)

__version__ = VERSION  # one source: kernel/pyproject.toml

__all__ = [
    "BUILD_FLAGS", "CONSTANTS", "Constants", "KERNEL_HASH", "InstabilityError", "Phase",
    "PhaseResult", "SolverError", "State",
    "Stop", "implicit_time_step", "run_phase", "time_step", "__version__",
]
