import numpy as np
import pytest

from analysis.features.smoothing import (butter_lowpass_sos, cutoff_for_cycles, lowpass, smooth_derivative, sosfilt_zi,
                                sosfiltfilt)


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


# The NumPy filter against scipy.signal, the oracle it follows step by step.
signal = pytest.importorskip("scipy.signal")


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6, 8, 9])
@pytest.mark.parametrize("wn", [1e-3, 0.02, 0.1, 0.37, 0.8, 0.99])
def test_butterworth_design_matches_scipy(order, wn):
    ours = butter_lowpass_sos(order, wn)
    theirs = signal.butter(order, wn, output="sos")
    assert ours.shape == theirs.shape == ((order + 1) // 2, 6)
    np.testing.assert_allclose(ours, theirs, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(sosfilt_zi(theirs), signal.sosfilt_zi(theirs), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("order, wn, padlen", [(4, 0.05, 15), (3, 0.2, 12), (2, 0.6, 0), (6, 0.01, 100)])
def test_zero_phase_filter_matches_scipy(order, wn, padlen):
    rng = np.random.default_rng(order)
    x = rng.normal(size=(600, 2, 2)).cumsum(axis=0)  # random walks: large, drifting ends like the poses
    sos = signal.butter(order, wn, output="sos")
    ours = sosfiltfilt(sos, x, padlen)
    theirs = signal.sosfiltfilt(sos, x, axis=0, padtype="odd", padlen=padlen)
    assert ours.shape == x.shape
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())


def test_lowpass_of_features_matches_scipy_on_a_swimmer_like_signal():
    # the features' call: 4th order, 48 harmonics of a 5 h cycle on a 120 s grid, padlen 15
    t = np.arange(0, 11 * 5 * 3600, 120.0)
    y = np.stack([np.sin(2 * np.pi * t / 18000) + 0.1 * np.sign(np.sin(2 * np.pi * t / 1800)), t / t[-1]], axis=1)
    cutoff = cutoff_for_cycles(np.array([18000.0]), 48)
    wn = cutoff / (0.5 / 120.0)
    expected = signal.sosfiltfilt(signal.butter(4, wn, output="sos"), y, axis=0, padtype="odd", padlen=15)
    np.testing.assert_allclose(lowpass(y, 120.0, cutoff), expected, rtol=1e-12, atol=1e-13)


def test_filter_inputs_are_checked():
    with pytest.raises(ValueError, match="filter order must be an integer >= 1, got 0"):
        butter_lowpass_sos(0, 0.1)
    with pytest.raises(ValueError, match=r"wn = 1.2 must lie in \(0, 1\)"):
        butter_lowpass_sos(4, 1.2)
    with pytest.raises(ValueError, match=r"padlen = 10 must lie in \[0, 9\] for 10 samples"):
        sosfiltfilt(butter_lowpass_sos(2, 0.1), np.zeros(10), 10)
