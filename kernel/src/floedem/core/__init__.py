"""The kernel's Python face, the lowest layer (it imports nothing else of floedem): the
physical constants (``constants``), the state of the disks (``state``), the parameters of a
phase (``phase``), its time step (``steps``), the tensor arithmetic of the stresses
(``stress``), checks of plain numbers (``numbers``) and the one call that runs a phase in C++
(``kernel``)."""

from .constants import CONSTANTS, Constants
from .kernel import (BUILD_FLAGS, KERNEL_FIELDS, KERNEL_HASH, VERSION, InstabilityError,
                     SolverError, kernel_params, run_phase)
from .phase import (COULOMB_CAPS, ENERGY_TOLERANCE, Model, EXPLICIT, IMPLICIT, LAWS, MAX_STEPS, SCHEMES, Phase,
                    PhaseResult, Scheme, SolverSettings, Stop, TANGENTIAL, tangent_implicit,
                    validate_phase, validate_solver)
from .state import State, validate_state
from .steps import implicit_time_step, interaction_range, margin_length, step_limit, time_step
from .numbers import whole_multiple

__all__ = [
    "BUILD_FLAGS", "CONSTANTS", "COULOMB_CAPS", "Model", "ENERGY_TOLERANCE", "EXPLICIT", "IMPLICIT", "KERNEL_FIELDS", "KERNEL_HASH", "LAWS",
    "MAX_STEPS", "SCHEMES", "TANGENTIAL", "VERSION", "Constants", "InstabilityError", "Phase", "PhaseResult",
    "Scheme", "SolverError", "SolverSettings", "State", "Stop", "implicit_time_step", "interaction_range", "kernel_params",
    "margin_length", "run_phase", "step_limit", "tangent_implicit", "time_step", "validate_phase", "validate_solver",
    "validate_state", "whole_multiple",
]
