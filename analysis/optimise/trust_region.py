"""A trust region for the acquisitions: where the next cycle is looked for (docs/design.md, section 8).

Expected improvement over the whole box keeps testing far corners long after the good region is known.
The trust region is a rectangle around the incumbent (the best verified cycle) whose edge ``L`` grows
after a run of successes and shrinks after a run of failures, the rule of TuRBO (Eriksson et al. 2019,
"Scalable global optimization via local Bayesian optimization"). It is a pure function of the verified
``F`` in the order they ran, so a rerun of the workflow finds the same region.

Coordinates are box-normalised: the unit cube, edges in fractions of the box.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["TrustRule", "TURBO", "trust_length", "trust_bounds"]


@dataclass(frozen=True)
class TrustRule:
    """The trust region's edge rule (unit-cube fractions).

    Attributes
    ----------
    initial, largest, smallest : float
        ``L`` at the start, its cap, and the length below which the region restarts at ``initial``.
    successes : int
        Consecutive successes that double ``L``.
    failures : int or None
        Consecutive failures that halve ``L``; None: ``max(4, p)`` for ``p`` parameters.
    tolerance : float
        A verified ``F`` is a success when it beats the incumbent by more than ``tolerance * |incumbent|``.
    """

    initial: float = 0.8
    largest: float = 1.6
    smallest: float = 2.0 ** -7
    successes: int = 3
    failures: int | None = None
    tolerance: float = 1e-3

    def failure_limit(self, p: int) -> int:
        """Consecutive failures that halve the edge, for ``p`` parameters."""
        return self.failures if self.failures is not None else max(4, int(p))


#: TuRBO's rule (the defaults of :class:`TrustRule`), the workflow's
TURBO = TrustRule()


def trust_length(F: Sequence[float], p: int, rule: TrustRule = TURBO) -> float:
    """The trust region's edge after the verified ``F`` of ``F``, in the order they ran.

    The first value sets the incumbent; each later one is a success or a failure against the incumbent
    before it (see :class:`TrustRule`).

    Parameters
    ----------
    F : sequence of float
        Verified ``F`` (% body length per cycle), oldest first; at least one.
    p : int
        Number of free parameters (the default failure limit).
    rule : TrustRule

    Returns
    -------
    float
        The edge ``L``, a unit-cube fraction.

    Raises
    ------
    ValueError
        If ``F`` is empty or holds a value that is not finite.
    """
    F = np.asarray(F, dtype=float).ravel()
    if F.size == 0 or not np.isfinite(F).all():
        raise ValueError(f"need at least one finite verified F, got {F.tolist()}")
    length, best, wins, losses = rule.initial, F[0], 0, 0
    for value in F[1:]:
        if value > best + rule.tolerance * abs(best):
            wins, losses = wins + 1, 0
        else:
            wins, losses = 0, losses + 1
        best = max(best, value)
        if wins == rule.successes:
            length, wins = min(2.0 * length, rule.largest), 0
        elif losses == rule.failure_limit(p):
            length, losses = length / 2.0, 0
            if length < rule.smallest:
                length = rule.initial
    return float(length)


def trust_bounds(centre: np.ndarray, length: float, length_scales: np.ndarray | None = None,
                 free: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The trust region: a rectangle of volume ``length ** p`` around ``centre``, clipped to the unit cube.

    Parameters
    ----------
    centre : ndarray, shape (p,)
        The incumbent, unit-cube coordinates.
    length : float
        The edge of a cube of the same volume (:func:`trust_length`).
    length_scales : ndarray, shape (p,), optional
        A Gaussian process's length scales: each edge is in proportion to its length scale (their geometric
        mean over the free parameters is 1), so a parameter the landscape barely depends on is searched
        more widely. None: a cube.
    free : ndarray of bool, shape (p,), optional
        The parameters that vary (a fixed one keeps ``low = high = centre``); None: all.

    Returns
    -------
    low, high : ndarray, shape (p,)
    """
    centre = np.asarray(centre, dtype=float)
    free = np.ones(centre.shape, dtype=bool) if free is None else np.asarray(free, dtype=bool)
    weights = np.ones_like(centre) if length_scales is None else np.asarray(length_scales, dtype=float).copy()
    if free.any():
        weights = weights / np.exp(np.mean(np.log(weights[free])))
    half = np.where(free, 0.5 * length * weights, 0.0)
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
