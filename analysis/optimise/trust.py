"""A trust region for the optimiser: stay near the sampled training cycles (docs/design.md, section 8, extended).

The chained model is a local expansion about the sampled tube, so where the box holds no
training cycle it extrapolates, and SLSQP finds the model's errors there: on the crawler
main job's iteration 0 the unconstrained optimum sat on four bounds at once (t_cool 8 h,
eta_cool 1/32, T_high 65 C, t_heat 3 h), predicted 2.69 %BL per cycle and verified 1.86
(44 % below), while the box centre, inside the data, was predicted within 1 %.

Distance to the data, in box-normalised coordinates ``z = (p - low) / width``: a smooth
soft minimum of the Euclidean distances ``r_i = ||z - z_i||`` to the ``n`` training cycles,

``d_h(z) = sqrt(-2 h^2 log((1 / n) sum_i exp(-r_i^2 / (2 h^2))))``,

the distance at which an isotropic Gaussian kernel density of bandwidth ``h`` would fall
to its value. It is the nearest distance for ``h -> 0`` and averages over more neighbours
as ``h`` grows; unlike a k-nearest-neighbour mean it is smooth, so SLSQP's finite-difference
gradients see no kinks at neighbour switches. It is scale-free (the box's units drop
out) and iteration-invariant for a fixed budget (every iteration samples its box
uniformly).

The radius is relative to the data's own spread: ``radius = factor * median_i d_h^{(-i)}(z_i)``,
the median over the training cycles of their leave-one-out distance to the others, so
``factor = 1`` admits candidates as close to the data as the typical training cycle. On
iteration 0 of the crawler main job (100 training cycles, ``h = 0.2``) that median is 0.656;
the box centre lies at 0.91 x, the best sampled cycle at 0.90 x, the farthest training cycle
at 1.20 x and the unconstrained optimum at 1.27 x.

:class:`DataDistance` gives ``d_h`` and its gradient, ``sum_i w_i (z - z_i) / d_h`` with the
kernel's softmax weights ``w_i``. :func:`analysis.optimise.slsqp.optimise_cycle` keeps candidates
inside ``d_h(z) <= radius`` by an exterior penalty and pulls an end point just outside back
onto the boundary.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp, softmax

__all__ = ["DataDistance"]

_EPS = 1e-12


class DataDistance:
    """Soft-minimum distance to the data points, in box-normalised coordinates.

    Parameters
    ----------
    points : ndarray, shape (n, p)
        The sampled training cycles in box-normalised coordinates (``(params - low) / width``), n >= 2.
    bandwidth : float
        ``h`` (> 0), box-normalised.

    Raises
    ------
    ValueError
        If ``points`` is not a finite (n, p) array with n >= 2 or ``bandwidth`` is not a finite number > 0.
    """

    def __init__(self, points: np.ndarray, bandwidth: float = 0.2):
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[0] < 2 or not np.isfinite(points).all():
            raise ValueError(f"data points must be a finite (n, p) array with n >= 2, got shape {points.shape}")
        if isinstance(bandwidth, bool) or not isinstance(bandwidth, (int, float, np.floating)) \
                or not np.isfinite(bandwidth) or not bandwidth > 0:
            raise ValueError(f"trust-region bandwidth must be a finite number > 0, got {bandwidth!r}")
        self.points = points
        self.bandwidth = float(bandwidth)

    def _exponents(self, z: np.ndarray, points: np.ndarray) -> np.ndarray:
        r2 = ((np.atleast_2d(z)[:, None, :] - points[None]) ** 2).sum(-1)  # (m, n)
        return -r2 / (2 * self.bandwidth**2)

    def _distance(self, z: np.ndarray, points: np.ndarray) -> np.ndarray:
        a = self._exponents(z, points)
        return np.sqrt(np.maximum(-2 * self.bandwidth**2 * (logsumexp(a, axis=1) - np.log(points.shape[0])), 0.0))

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """``d_h`` at ``z`` of shape (p,) or (m, p): shape () or (m,)."""
        z = np.asarray(z, dtype=float)
        d = self._distance(z, self.points)
        return d[0] if z.ndim == 1 else d

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """``grad d_h`` at one point ``z`` (p,): shape (p,)."""
        z = np.asarray(z, dtype=float)
        w = softmax(self._exponents(z, self.points)[0])
        return (w[:, None] * (z - self.points)).sum(0) / max(float(self(z)), _EPS)

    def leave_one_out(self) -> np.ndarray:
        """Each data point's ``d_h`` to the other points, shape (n,)."""
        n = self.points.shape[0]
        return np.array([self._distance(self.points[i], np.delete(self.points, i, axis=0))[0] for i in range(n)])

    def radius(self, factor: float) -> float:
        """``factor`` times the median leave-one-out distance (``factor > 0``)."""
        if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not factor > 0 \
                or not np.isfinite(factor):
            raise ValueError(f"trust-region radius factor must be a finite number > 0, got {factor!r}")
        return float(factor * np.median(self.leave_one_out()))
