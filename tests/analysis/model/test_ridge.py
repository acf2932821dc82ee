import numpy as np
import pytest

from analysis.model.ridge import assign_folds, grouped_cv_errors, ridge_path


def test_vanishing_penalty_is_least_squares(rng):
    X = rng.normal(size=(200, 4)) * [1, 10, 0.01, 3]
    Y = 2.0 + X @ rng.normal(size=(4, 2)) + 0.01 * rng.normal(size=(200, 2))
    b, W = ridge_path(X, Y, np.array([0.0, 1e3]))
    A = np.column_stack([np.ones(200), X])
    ref, *_ = np.linalg.lstsq(A, Y, rcond=None)
    np.testing.assert_allclose(b[0], ref[0], rtol=1e-9)
    np.testing.assert_allclose(W[0], ref[1:], rtol=1e-8)
    scale = X.std(0)[:, None]  # the penalty acts on standardised coefficients
    assert np.linalg.norm(W[1] * scale) < 0.5 * np.linalg.norm(W[0] * scale)


def test_no_intercept(rng):
    X = rng.normal(size=(100, 3))
    Y = X @ np.array([[1.0], [-2.0], [0.5]])
    b, W = ridge_path(X, Y, np.array([0.0]), fit_intercept=False)
    np.testing.assert_array_equal(b, 0.0)
    np.testing.assert_allclose(W[0, :, 0], [1, -2, 0.5], atol=1e-12)


def test_folds_never_split_a_group_and_are_seeded():
    groups = np.repeat(np.arange(23), 7)
    folds = assign_folds(groups, 10, seed=3)
    for g in range(23):
        assert len(set(folds[groups == g])) == 1
    counts = np.bincount(folds) // 7
    assert counts.max() - counts.min() <= 1
    np.testing.assert_array_equal(folds, assign_folds(groups, 10, seed=3))
    with pytest.raises(ValueError, match="10 folds needs at least 10 cycles, got 4"):
        assign_folds(np.repeat(np.arange(4), 3), 10)


def test_cv_prefers_small_penalty_for_clean_data(rng):
    blocks = []
    for _ in range(3):
        X = rng.normal(size=(120, 2))
        blocks.append((X, X @ np.array([[1.0], [2.0]]) + 0.01 * rng.normal(size=(120, 1)), np.repeat(np.arange(12), 10)))
    errors = grouped_cv_errors(blocks, np.array([1e-6, 1.0, 100.0, 1e4]), n_folds=4)
    assert np.argmin(errors) == 0 and errors[-1] > 10 * errors[0]
