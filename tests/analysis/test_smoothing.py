import numpy as np
import pytest

from analysis.smoothing import cutoff_for_cycles, lowpass, smooth_derivative


def test_zero_phase_lowpass_keeps_slow_and_removes_fast():
    t = np.arange(0, 20 * 3600, 120.0)
    period = 5 * 3600
    slow = np.sin(2 * np.pi * t / period)
    fast = 0.3 * np.sin(2 * np.pi * 40 * t / period)
    out = lowpass(slow + fast, 120.0, cutoff_for_cycles(np.array([period]), 12), order=4)
    inner = slice(100, -100)
    # the 12-harmonic cutoff passes harmonic 1 untouched (no lag) and removes harmonic 40
    np.testing.assert_allclose(out[inner], slow[inner], atol=2e-3)


def test_derivative_of_a_sine():
    t = np.arange(0, 10 * 3600, 120.0)
    w = 2 * np.pi / (4 * 3600)
    _, rate = smooth_derivative(t, np.sin(w * t)[:, None], cutoff_hz=12 / (4 * 3600))
    inner = slice(50, -50)
    np.testing.assert_allclose(rate[inner, 0], w * np.cos(w * t[inner]), atol=1e-3 * w)


def test_cutoff_above_nyquist_is_identity():
    y = np.random.default_rng(0).normal(size=50)
    np.testing.assert_array_equal(lowpass(y, 1.0, 0.6), y)


def test_bad_cutoff_inputs():
    with pytest.raises(ValueError, match="cycle times must be positive"):
        cutoff_for_cycles(np.array([3600.0, 0.0]), 12)
    with pytest.raises(ValueError, match="cutoff_harmonics must be positive, got -1"):
        cutoff_for_cycles(np.array([3600.0]), -1)
    with pytest.raises(ValueError, match="at least 3 samples"):
        smooth_derivative(np.array([0.0, 1.0]), np.zeros(2), 0.1)
