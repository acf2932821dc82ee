"""Real Fourier series in a phase variable: design matrices, least-squares fits, evaluation.

A series of order ``K`` has ``2K + 1`` coefficients ordered
``[a0, a1, b1, a2, b2, ..., aK, bK]`` for
``f(phi) = a0 + sum_k a_k cos(k phi) + b_k sin(k phi)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["design", "fit_series", "evaluate_series", "derivative_series"]


def design(phase: np.ndarray, order: int) -> np.ndarray:
    """Design matrix of shape (n, 2 order + 1) at phases ``phase`` (rad)."""
    phase = np.asarray(phase, dtype=float)
    k = np.arange(1, order + 1)
    arg = phase[..., None] * k
    out = np.empty(phase.shape + (2 * order + 1,))
    out[..., 0] = 1.0
    out[..., 1::2] = np.cos(arg)
    out[..., 2::2] = np.sin(arg)
    return out


def fit_series(phase: np.ndarray, values: np.ndarray, order: int) -> np.ndarray:
    """Least-squares Fourier coefficients of ``values`` against ``phase``.

    Parameters
    ----------
    phase : ndarray, shape (n,)
    values : ndarray, shape (n, ...)
        Any trailing shape; each entry gets its own series.
    order : int
        Series order ``K``; needs more than ``2K + 1`` distinct phases.

    Returns
    -------
    ndarray, shape (2 order + 1, ...)
    """
    values = np.asarray(values, dtype=float)
    n = len(phase)
    if n < 2 * order + 1:
        raise ValueError(f"a Fourier series of order {order} needs at least {2 * order + 1} samples, got {n}")
    X = design(phase, order)
    flat = values.reshape(n, -1)
    coef, *_ = np.linalg.lstsq(X, flat, rcond=None)
    return coef.reshape((2 * order + 1,) + values.shape[1:])


def evaluate_series(coef: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Evaluate series ``coef`` (2K + 1, ...) at ``phase`` (any shape) -> phase.shape + coef.shape[1:]."""
    order = (coef.shape[0] - 1) // 2
    X = design(phase, order)
    return np.tensordot(X, coef, axes=([-1], [0]))


def derivative_series(coef: np.ndarray) -> np.ndarray:
    """Coefficients of ``d f / d phi`` (same layout)."""
    order = (coef.shape[0] - 1) // 2
    out = np.zeros_like(coef)
    k = np.arange(1, order + 1).reshape((-1,) + (1,) * (coef.ndim - 1))
    out[1::2] = k * coef[2::2]
    out[2::2] = -k * coef[1::2]
    return out
