"""The objective of the optimisation loop: ``F = dx - lambda t_cycle`` (docs/design.md, section 8).

``dx`` is the forward displacement per cycle in % of body length, ``t_cycle``
the cycle time in hours and ``lambda`` (``optimisation.lambda_percent_per_h``)
the penalty on cycle time in % body length per hour. One :class:`Objective`
scores the model's predictions (the optimiser), the sampled cycles and the
verified optimum (the verification), and names lambda in the summary; it is
built from a run's config in one place, :meth:`Objective.from_config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.cycle.waveforms import PARAMETERISATIONS, cycle_time_h

__all__ = ["Objective"]


@dataclass(frozen=True)
class Objective:
    """``F(dx, p) = dx - lambda t_cycle(p)`` for cycle parameters ``p`` of one parameterisation.

    Parameters
    ----------
    lambda_percent_per_h : float
        Penalty on cycle time, % body length per hour (finite, >= 0).
    parameterisation : {"six", "symmetric"}
        How the cycle parameters are laid out (:mod:`analysis.cycle.waveforms`).

    Raises
    ------
    ValueError
        For a negative, non-finite or non-numeric lambda, or an unknown parameterisation.
    """

    lambda_percent_per_h: float
    parameterisation: str

    def __post_init__(self) -> None:
        lam = self.lambda_percent_per_h
        if isinstance(lam, bool) or not isinstance(lam, (int, float)) or not math.isfinite(lam) or lam < 0:
            raise ValueError(f"lambda must be a finite number >= 0 (% body length per hour), got {lam!r}")
        if self.parameterisation not in PARAMETERISATIONS:
            raise ValueError(f"parameterisation must be one of {sorted(PARAMETERISATIONS)}, "
                             f"got {self.parameterisation!r}")
        object.__setattr__(self, "lambda_percent_per_h", float(lam))

    @classmethod
    def from_config(cls, run: dict) -> "Objective":
        """The objective of a validated run config: ``optimisation.lambda_percent_per_h`` and
        ``waveform.parameterisation`` (the one place the config's lambda is read)."""
        return cls(run["optimisation"]["lambda_percent_per_h"], run["waveform"]["parameterisation"])

    def to_mapping(self) -> dict:
        """``{"lambda_percent_per_h": ..., "parameterisation": ...}`` (a rule's params; JSON)."""
        return {"lambda_percent_per_h": self.lambda_percent_per_h, "parameterisation": self.parameterisation}

    @classmethod
    def from_mapping(cls, mapping: dict) -> "Objective":
        """The inverse of :meth:`to_mapping`."""
        return cls(mapping["lambda_percent_per_h"], mapping["parameterisation"])

    def t_cycle_h(self, params: np.ndarray) -> np.ndarray:
        """Cycle time (h), shape (m,), of cycle parameters of shape (m, p) (or (p,): shape (1,))."""
        return cycle_time_h(np.atleast_2d(params), self.parameterisation)

    def __call__(self, dx_percent: np.ndarray, params: np.ndarray) -> np.ndarray:
        """``F`` (% body length per cycle), shape (m,), of displacements (m,) and cycle parameters (m, p)."""
        return np.asarray(dx_percent, dtype=float) - self.lambda_percent_per_h * self.t_cycle_h(params)
