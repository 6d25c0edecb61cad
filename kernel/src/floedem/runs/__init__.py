"""Runs of the kernel: sample preparation (``samples``), one experiment (``experiment``), the
flags of a time step past its limit (``checks``, ``step_check``, ``flags``) and the stress
error they measure (``stress_error``). Imports only :mod:`floedem.core` and :mod:`floedem.data`."""
