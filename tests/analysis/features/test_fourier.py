import numpy as np
import pytest

from analysis.features.fourier import derivative_series, evaluate_series, fit_series


def test_fit_recovers_a_trigonometric_polynomial(rng):
    phase = rng.uniform(0, 2 * np.pi, 300)
    values = np.column_stack([1 + 2 * np.cos(phase) - 0.5 * np.sin(3 * phase), np.sin(2 * phase)])
    coef = fit_series(phase, values, order=4)
    assert coef.shape == (9, 2)
    np.testing.assert_allclose(coef[:, 0], [1, 2, 0, 0, 0, 0, -0.5, 0, 0], atol=1e-12)
    q = np.linspace(0, 2 * np.pi, 7)
    np.testing.assert_allclose(evaluate_series(coef, q)[:, 1], np.sin(2 * q), atol=1e-12)


def test_derivative_matches_finite_differences(rng):
    coef = rng.normal(size=(7, 3, 2))
    q = np.linspace(0, 2 * np.pi, 50)
    h = 1e-6
    fd = (evaluate_series(coef, q + h) - evaluate_series(coef, q - h)) / (2 * h)
    np.testing.assert_allclose(evaluate_series(derivative_series(coef), q), fd, atol=1e-6)


def test_too_few_samples():
    with pytest.raises(ValueError, match="order 3 needs at least 7 samples, got 5"):
        fit_series(np.linspace(0, 6, 5), np.zeros(5), 3)
