"""Phase windows of the local models: centres, membership and the checks of their parameters.

The phase circle carries ``n_windows`` equally spaced window centres
``phi_m = 2 pi m / n_windows``; window ``m`` holds the samples within
``window_width / 2`` window spacings of ``phi_m``. This module needs numpy
only, so the config check (:mod:`analysis.pipeline.config`) uses it without importing
scikit-learn.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_ALPHAS", "window_centres", "window_members", "check_windows", "check_window_params"]

DEFAULT_ALPHAS = (1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0)
"""Ridge penalties tried by grouped cross-validation (on standardised regressors)."""


def window_centres(n_windows: int) -> np.ndarray:
    """Window centres ``2 pi m / n_windows`` (rad), shape (n_windows,)."""
    return 2 * np.pi * np.arange(n_windows) / n_windows


def window_members(phase: np.ndarray, n_windows: int, width: float) -> np.ndarray:
    """Membership of each sample in each window, bool array of shape (n_windows, n).

    ``width`` is the window's full width in window spacings.
    """
    half = 0.5 * width * 2 * np.pi / n_windows
    dist = np.abs(np.angle(np.exp(1j * (phase[None, :] - window_centres(n_windows)[:, None]))))
    return dist <= half + 1e-12


def check_window_params(name: str, n_windows: int, window_width: float, coefficient_order: int, alphas,
                        cv_folds: int) -> None:
    """Raise a ValueError naming ``name`` (e.g. "actuator model") and the value if a parameter is out of range.

    Parameters
    ----------
    name : str
    n_windows : int
        At least 3.
    window_width : float
        In ``[1, n_windows]`` window spacings.
    coefficient_order : int
        In ``[0, (n_windows - 1) // 2]``.
    alphas : sequence of float
        Non-empty, every penalty >= 0.
    cv_folds : int
        At least 2.
    """
    check_windows(name, n_windows, window_width, coefficient_order)
    a = np.asarray(alphas, dtype=float)
    if a.ndim != 1 or a.size == 0 or np.any(a < 0):
        raise ValueError(f"{name}: alphas must be a non-empty list of penalties >= 0, got {alphas!r}")
    if int(cv_folds) != cv_folds or cv_folds < 2:
        raise ValueError(f"{name}: cv_folds must be an integer >= 2, got {cv_folds!r}")


def check_windows(name: str, n_windows: int, window_width: float, coefficient_order: int) -> None:
    """The window checks of :func:`check_window_params` (also those of the adaptive models, which have no ridge)."""
    M, K = n_windows, coefficient_order
    if int(M) != M or M < 3:
        raise ValueError(f"{name}: n_windows must be an integer >= 3, got {M!r}")
    if not 1.0 <= window_width <= M:
        raise ValueError(f"{name}: window_width must be in [1, n_windows] window spacings, got {window_width!r}")
    if int(K) != K or not 0 <= K <= (M - 1) // 2:
        raise ValueError(f"{name}: coefficient_order must be an integer in [0, {(M - 1) // 2}] "
                         f"for {M} windows, got {K!r}")
