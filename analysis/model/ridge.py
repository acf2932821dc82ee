"""Ridge regression along a path of penalties, and cross-validation grouped by cycle.

Regressors are centred and scaled to unit variance on the training rows, so
one penalty ``alpha`` means the same for every column; the intercept is not
penalised. Coefficients are returned in the original units.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ridge_path", "assign_folds", "grouped_cv_errors"]


def ridge_path(X: np.ndarray, Y: np.ndarray, alphas: np.ndarray,
               fit_intercept: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Ridge fits for every penalty.

    Parameters
    ----------
    X : ndarray, shape (n, p)
    Y : ndarray, shape (n, q)
    alphas : ndarray, shape (a,)
    fit_intercept : bool
        Without an intercept the columns are scaled but not centred and the
        returned intercept is zero.

    Returns
    -------
    intercept : ndarray, shape (a, q)
    coef : ndarray, shape (a, p, q)
        So that ``Y ~ intercept[i] + X @ coef[i]``.
    """
    if fit_intercept:
        x_mean, y_mean = X.mean(0), Y.mean(0)
        scale = X.std(0)
    else:
        x_mean, y_mean = np.zeros(X.shape[1]), np.zeros(Y.shape[1])
        scale = np.sqrt((X**2).mean(0))
    scale[scale == 0] = 1.0  # a constant column carries no information
    Xs = (X - x_mean) / scale
    U, s, Vt = np.linalg.svd(Xs, full_matrices=False)
    UtY = U.T @ (Y - y_mean)  # (k, q)
    shrink = s / (s**2 + np.asarray(alphas)[:, None])  # (a, k)
    coef_s = np.einsum("pk,ak,kq->apq", Vt.T, shrink, UtY)
    coef = coef_s / scale[None, :, None]
    intercept = y_mean - np.einsum("p,apq->aq", x_mean, coef)
    return intercept, coef


def assign_folds(groups: np.ndarray, n_folds: int, seed: int = 0) -> np.ndarray:
    """Fold of every sample: the groups are shuffled (seeded) and dealt round-robin to folds.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    unique, inverse = np.unique(groups, return_inverse=True)
    if len(unique) < n_folds:
        raise ValueError(
            f"cross-validation with {n_folds} folds needs at least {n_folds} cycles, got {len(unique)}"
        )
    fold_of_group = np.empty(len(unique), dtype=np.int64)
    fold_of_group[np.random.default_rng(seed).permutation(len(unique))] = np.arange(len(unique)) % n_folds
    return fold_of_group[inverse]


def grouped_cv_errors(blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], alphas: np.ndarray,
                      n_folds: int, seed: int = 0, fit_intercept: bool = True) -> np.ndarray:
    """Held-out squared error for each penalty, summed over blocks (phase windows).

    Parameters
    ----------
    blocks : list of (X (n_b, p), Y (n_b, q), groups (n_b,))
        One regression problem per block; folds are shared across blocks so a
        cycle is held out of every block at once.
    alphas : ndarray, shape (a,)

    Returns
    -------
    ndarray, shape (a,)
        Sum over blocks, folds and outputs of squared errors, each output
        scaled by its overall variance.
    """
    all_groups = np.concatenate([g for _, _, g in blocks])
    unique = np.unique(all_groups)
    fold_of_group = assign_folds(unique, n_folds, seed)
    y_all = np.concatenate([Y for _, Y, _ in blocks])
    y_var = y_all.var(0)
    y_var[y_var == 0] = 1.0
    err = np.zeros(len(alphas))
    for X, Y, g in blocks:
        fold = fold_of_group[np.searchsorted(unique, g)]
        for f in range(n_folds):
            test = fold == f
            train = ~test
            if not test.any() or train.sum() <= X.shape[1]:
                continue
            b, W = ridge_path(X[train], Y[train], alphas, fit_intercept)
            pred = b[:, None, :] + np.einsum("np,apq->anq", X[test], W)
            err += (((pred - Y[test]) ** 2) / y_var).sum(axis=(1, 2))
    return err
