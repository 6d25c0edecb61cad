"""The physical constants of the paper's programme, the one place their defaults are written."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class Constants:
    """The physical constants of the paper's programme (docs/model.md section 7), the one place
    their defaults are written; config ``constants:``."""

    mean_diameter: float = 0.05  # m, <d> of eq. (9)
    pstar: float = 0.00625       # N, plastic limit P*
    ks: float = 2.5e5            # N/m, tangential spring
    rho: float = 1.0             # kg m-2 (unit thickness)

    @classmethod
    def from_config(cls, config: dict) -> "Constants":
        """From a workflow config (its ``constants`` section)."""
        section = config["constants"]
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(section) - set(known))
        if unknown:
            raise ValueError(f"constants: unknown key {unknown[0]!r} (known: {known})")
        return cls(**section)


CONSTANTS = Constants()
