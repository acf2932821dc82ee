"""A trust region for the optimiser: stay near the sampled training cycles (DESIGN section 8, extended).

The chained model is a local expansion about the sampled tube, so where the box holds no
training cycle it extrapolates, and SLSQP finds the model's errors there: on the crawler
main job's iteration 0 the unconstrained optimum sat on four bounds at once (t_cool 8 h,
eta_cool 1/32, T_high 65 C, t_heat 3 h), predicted 2.69 %BL per cycle and verified 1.86
(44 % below), while the box centre, inside the data, was predicted within 1 %.

Distance to the data, in box-normalised coordinates ``z = (p - low) / width``: the mean
Euclidean distance from ``z`` to its ``k`` nearest training cycles,

``d_k(z) = (1 / k) sum_{i in kNN(z)} ||z - z_i||``.

It is scale-free (the box's units drop out) and iteration-invariant for a fixed budget
(every iteration samples its box uniformly). The radius is relative to the data's own
spread: ``radius = factor * median_i d_k^{(-i)}(z_i)``, the median of the training cycles'
leave-one-out distances, so ``factor = 1`` admits candidates as close to the data as the
typical training cycle. On iteration 0 of the crawler main job (100 training cycles,
``k = 5``) that median is 0.483, the box centre lies at 0.448 (0.93 x), the best sampled
cycle at 0.433 (0.90 x), the farthest training cycle at 0.639 (1.32 x) and the
unconstrained optimum at 0.698 (1.45 x).

:class:`DataDistance` gives ``d_k`` and its gradient (exact wherever the neighbour set
does not change: the mean of the unit vectors from the neighbours), which SLSQP uses as the
inequality constraint ``radius - d_k(z) >= 0``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DataDistance"]

_EPS = 1e-12


class DataDistance:
    """Mean distance to the ``k`` nearest data points, in box-normalised coordinates.

    Parameters
    ----------
    points : ndarray, shape (n, p)
        The sampled training cycles in box-normalised coordinates (``(params - low) / width``).
    neighbours : int
        ``k``, in ``[1, n - 1]`` (the leave-one-out distances need ``n - 1 >= k``).

    Raises
    ------
    ValueError
        If ``points`` is not a finite 2-D array or ``neighbours`` is out of range.
    """

    def __init__(self, points: np.ndarray, neighbours: int = 5):
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[0] == 0 or not np.isfinite(points).all():
            raise ValueError(f"data points must be a finite (n, p) array with n >= 1, got shape {points.shape}")
        if isinstance(neighbours, bool) or int(neighbours) != neighbours or not 1 <= neighbours <= len(points) - 1:
            raise ValueError(f"trust-region neighbours must be an integer in [1, {len(points) - 1}] (one less than "
                             f"the {len(points)} training cycles), got {neighbours!r}")
        self.points = points
        self.neighbours = int(neighbours)

    def _nearest(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        diff = np.atleast_2d(z)[:, None, :] - self.points[None]  # (m, n, p)
        dist = np.linalg.norm(diff, axis=-1)
        idx = np.argsort(dist, axis=1, kind="stable")[:, :self.neighbours]
        return diff, dist, idx

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """``d_k`` at ``z`` of shape (p,) or (m, p): shape () or (m,)."""
        z = np.asarray(z, dtype=float)
        _, dist, idx = self._nearest(z)
        d = np.take_along_axis(dist, idx, axis=1).mean(1)
        return d[0] if z.ndim == 1 else d

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """``grad d_k`` at one point ``z`` (p,): shape (p,)."""
        diff, dist, idx = self._nearest(np.asarray(z, dtype=float))
        near = idx[0]
        unit = diff[0, near] / np.maximum(dist[0, near], _EPS)[:, None]
        return unit.mean(0)

    def leave_one_out(self) -> np.ndarray:
        """Each data point's ``d_k`` to the other points, shape (n,)."""
        dist = np.linalg.norm(self.points[:, None, :] - self.points[None], axis=-1)
        np.fill_diagonal(dist, np.inf)
        return np.sort(dist, axis=1)[:, :self.neighbours].mean(1)

    def radius(self, factor: float) -> float:
        """``factor`` times the median leave-one-out distance (``factor > 0``)."""
        if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not factor > 0 \
                or not np.isfinite(factor):
            raise ValueError(f"trust-region radius factor must be a finite number > 0, got {factor!r}")
        return float(factor * np.median(self.leave_one_out()))
