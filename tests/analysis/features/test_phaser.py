import warnings

import numpy as np
import pytest

from analysis.features.phaser import PhaseWarning, analytic_signal, estimate_phase
from analysis.cycle.waveforms import build_schedule, input_phase
from fea.plants.swimmer import simulate_swimmer

PERIOD = 200  # samples per cycle


def oscillator(noise, cycles=20, seed=0):
    """Three nonlinear observables of a uniform phase, plus Gaussian noise of std ``noise``."""
    t = np.arange(cycles * PERIOD, dtype=float)
    phi = 2 * np.pi * t / PERIOD + 0.3
    x = np.column_stack([np.cos(phi) + 0.4 * np.cos(2 * phi + 1), np.sin(phi + 0.5) + 0.3 * np.sin(3 * phi),
                         np.cos(phi - 1) ** 3])
    return phi, x + noise * np.random.default_rng(seed).normal(size=x.shape)


def rms_error_up_to_offset(estimate, truth, trim):
    d = np.angle(np.exp(1j * (estimate - truth)))
    d = np.angle(np.exp(1j * (d - np.angle(np.mean(np.exp(1j * d))))))
    return float(np.sqrt(np.mean(d[trim:-trim] ** 2)))


@pytest.mark.parametrize("noise", [0.0, 0.1])
def test_recovers_a_known_phase(noise):
    # Moderate noise: std 0.1 against channel amplitudes of about 1 (signal-to-noise about 10).
    phi, x = oscillator(noise)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhaseWarning)
        est = estimate_phase(x, order=10, dt_s=1.0, cutoff_hz=5 / PERIOD)
    assert rms_error_up_to_offset(est, phi, trim=2 * PERIOD) < 0.05


def test_fourier_correction_matters():
    phi, x = oscillator(0.0)
    with_corr = rms_error_up_to_offset(estimate_phase(x[:, :1], order=10), phi, 2 * PERIOD)
    from analysis.features.phaser import protophase

    raw = rms_error_up_to_offset(protophase(x[:, 0]), phi, 2 * PERIOD)
    assert with_corr < 0.2 * raw


def test_short_and_noisy_trials():
    phi, x = oscillator(0.0, cycles=2)
    with pytest.raises(ValueError, match=r"channel 0 shows [12]\.\d\d cycles; phase estimation needs at least 3"):
        estimate_phase(x)
    _, noisy = oscillator(1.0)
    with pytest.warns(PhaseWarning, match="too noisy"):
        estimate_phase(noisy)
    bad = x.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite value at sample 5, channel 1"):
        estimate_phase(bad)


def test_agrees_with_input_phase_on_the_swimmer(swimmer_settings):
    schedule = build_schedule([[30.5, 55.0, 5.0, 0.5]] * 8, "symmetric", 50.0)
    rec = simulate_swimmer(schedule, swimmer_settings)
    est = estimate_phase(rec.shape, order=10)
    phase, cycle = input_phase(rec.time_s, schedule)
    keep = (cycle >= 2) & (cycle <= 6)  # periodic orbit, away from the ends
    d = np.angle(np.exp(1j * (est[keep] - phase[keep])))
    spread = np.abs(np.angle(np.exp(1j * (d - np.angle(np.mean(np.exp(1j * d)))))))
    assert spread.max() < 0.1, spread.max()


@pytest.mark.parametrize("n", [1, 16, 17, 1651])
def test_analytic_signal_matches_scipy_hilbert(n):
    signal = pytest.importorskip("scipy.signal")
    x = np.random.default_rng(n).normal(size=(n, 2))
    np.testing.assert_allclose(analytic_signal(x), signal.hilbert(x, axis=0), rtol=0, atol=1e-12)
    # a cosine's analytic signal is exp(i w t): its Hilbert transform is the sine
    t = np.arange(64)
    np.testing.assert_allclose(analytic_signal(np.cos(2 * np.pi * 4 * t / 64)), np.exp(2j * np.pi * 4 * t / 64),
                               atol=1e-12)
    with pytest.raises(ValueError, match="needs a real signal, got dtype complex128"):
        analytic_signal(x + 1j)
