"""Recursive least squares with exponential forgetting, in a numerically symmetric (Joseph) form.

One filter estimates ``y ~ x . w`` from a stream of regressors ``x`` (n,) and
targets ``y`` (q,); the ``q`` outputs of one filter share the regressor and
the forgetting factor, so they share one covariance ``P`` (n, n), and the
result is exactly that of ``q`` independent single-output filters. For each
sample, with forgetting factor ``lam`` in (0, 1]:

* a-priori error ``e = y - w^T x``;
* gain ``k = P x / (lam + x^T P x)``;
* weights ``w <- w + k e^T``;
* covariance, Joseph form: ``P <- (I - k x^T) (P / lam) (I - k x^T)^T + k k^T``.

The Joseph form equals the textbook ``(P - k x^T P) / lam`` in exact
arithmetic, but it is a sum of two positive semi-definite terms, so round-off
cannot make ``P`` indefinite; the result is also symmetrised. Forgetting
inflates ``P`` by ``1 / lam`` along directions the regressors do not excite
(covariance wind-up: a phase window with collinear regressors would overflow
within a few thousand samples at ``lam = 0.7``). So ``P`` is bounded: when
``trace(P)`` exceeds ``n delta`` (``delta`` the initial covariance
``P_0 = delta I``), its eigenvalues are clipped to at most ``delta``, i.e. no
direction is ever less certain than the prior. The bound never acts on a
persistently exciting stream with slow forgetting, where the update is the
plain RLS recursion (the tests compare it with ``padasip.filters.FilterRLS``
to 1e-10).
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_SAMPLES_PER_CYCLE", "check_samples_per_cycle", "RLSError", "check_forgetting", "check_covariance", "rls_update"]


class RLSError(ValueError):
    """An RLS setting or input is invalid; the message names it and its value."""


def check_forgetting(name: str, value: float) -> float:
    """``value`` as a float if it is a forgetting factor in (0, 1], else an :class:`RLSError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not 0.0 < value <= 1.0:
        raise RLSError(f"{name} must be a forgetting factor in (0, 1], got {value!r}")
    return float(value)


def rls_update(w: np.ndarray, P: np.ndarray, x: np.ndarray, y: np.ndarray, lam: float,
               delta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One RLS step (see the module docstring); returns new arrays.

    Parameters
    ----------
    w : ndarray, shape (n, q)
        Weights.
    P : ndarray, shape (n, n)
        Covariance, symmetric positive definite.
    x : ndarray, shape (n,)
        Regressor.
    y : ndarray, shape (q,)
        Target.
    lam : float
        Forgetting factor in (0, 1].
    delta : float
        Initial covariance scale; the bound on ``P`` (``trace(P) <= n delta``, then eigenvalues ``<= delta``).

    Returns
    -------
    w, P : ndarray
        Updated weights (n, q) and covariance (n, n).
    e : ndarray, shape (q,)
        The a-priori error ``y - w^T x`` (old weights).
    """
    e = y - x @ w
    Px = P @ x
    k = Px / (lam + x @ Px)
    w = w + np.outer(k, e)
    A = np.eye(len(x)) - np.outer(k, x)
    P = A @ (P / lam) @ A.T + np.outer(k, k)
    P = 0.5 * (P + P.T)
    if np.trace(P) > len(x) * delta:
        vals, vecs = np.linalg.eigh(P)
        P = (vecs * np.minimum(vals, delta)) @ vecs.T
        P = 0.5 * (P + P.T)
    return w, P, e


def check_covariance(value: float) -> float:
    """``value`` as a float if it is a finite initial covariance > 0, else an :class:`RLSError`."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not np.isfinite(value) \
            or value <= 0:
        raise RLSError(f"initial_covariance must be a finite number > 0, got {value!r}")
    return float(value)


MAX_SAMPLES_PER_CYCLE = 100_000


def check_samples_per_cycle(value, n_windows: int) -> int | None:
    """``value`` if it is None or an integer in ``[n_windows, 100000]``, else an :class:`RLSError` naming it."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or \
            not n_windows <= value <= MAX_SAMPLES_PER_CYCLE:
        raise RLSError(f"samples_per_cycle must be null or an integer in [n_windows = {n_windows}, "
                       f"{MAX_SAMPLES_PER_CYCLE}], got {value!r}")
    return int(value)
