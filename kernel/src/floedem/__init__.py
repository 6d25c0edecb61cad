"""floedem: yield curves of sea ice (and granular materials) from viscous-plastic disk
simulations in a deforming periodic cell, after Hopkins & Hibler (1991)."""



class KernelNotBuiltError(ImportError):
    """The compiled kernel (``floedem._kernel``) does not import: the package was installed
    without it, or from a tree that was never built."""


def _kernel_not_built_hook(kind, value, tb, _previous=None):
    """Where the error reaches the top uncaught (the ``floedem`` command, a script), it is one
    line on stderr, without a traceback; every other error as before."""
    import sys

    if isinstance(value, KernelNotBuiltError):
        print(f"floedem: error: {value}", file=sys.stderr)
    else:
        (_previous or sys.__excepthook__)(kind, value, tb)


try:
    from . import _kernel  # noqa: F401 (the compiled kernel: named here where it is missing)
except ImportError as e:
    import functools
    import sys

    sys.excepthook = functools.partial(_kernel_not_built_hook, _previous=sys.excepthook)
    raise KernelNotBuiltError(f"the kernel is not built: run make install (floedem._kernel "
                              f"does not import: {e})") from None
from .core import (BUILD_FLAGS, CONSTANTS, Constants, KERNEL_HASH, VERSION, InstabilityError,
                   Phase, PhaseResult, SolverError, State, Stop, implicit_time_step, run_phase,
                   time_step)

__version__ = VERSION  # one source: kernel/pyproject.toml

__all__ = [
    "BUILD_FLAGS", "CONSTANTS", "Constants", "KERNEL_HASH", "InstabilityError", "Phase",
    "PhaseResult", "SolverError", "State",
    "Stop", "implicit_time_step", "run_phase", "time_step", "__version__",
]
