"""Data-driven phase estimation in the style of Phaser (Revzen and Guckenheimer, 2008).

For each channel: remove the mean and scale to unit variance, take the
Hilbert protophase ``theta = unwrap(angle(x + i H[x]))``, and correct it to a
phase that advances uniformly on the limit cycle with the Fourier series of
Kralemann et al. (2008)::

    phi = theta + sum_{k=1..K} 2 Re[ S_k / (i k) (exp(i k theta) - 1) ],
    S_k = mean_j exp(-i k theta_j)

The channels' phases are aligned to the first channel by their mean circular
offset, averaged on the circle, and corrected once more. ``K`` (``order``) is
explicit. The zero of the result is arbitrary (it is the first channel's
Hilbert zero); compare it with other phases only up to a constant offset.

Short or noisy trials: fewer than ``min_cycles`` protophase turns in any
channel is an error; a protophase that runs backwards in more than
``max_backward`` of the steps (noise swamping the oscillation) raises a
warning, because the phase is then unreliable.
"""

from __future__ import annotations

import warnings

import numpy as np

from analysis.features.smoothing import lowpass

__all__ = ["PhaseWarning", "analytic_signal", "protophase", "fourier_correction", "estimate_phase"]


class PhaseWarning(UserWarning):
    """The estimated phase is unreliable (noisy or irregular protophase)."""


def protophase(x: np.ndarray) -> np.ndarray:
    """Unwrapped Hilbert protophase of one channel, shape (n,)."""
    x = np.asarray(x, dtype=float)
    std = x.std()
    if not np.isfinite(std) or std == 0:
        raise ValueError("a channel is constant or not finite; it has no phase")
    z = analytic_signal((x - x.mean()) / std)
    return np.unwrap(np.angle(z))


def analytic_signal(x: np.ndarray) -> np.ndarray:
    """Analytic signal ``x + i H[x]`` of a real signal along axis 0 (``scipy.signal.hilbert``, in NumPy).

    The spectrum's negative frequencies are zeroed and its positive ones
    doubled. Written with :mod:`numpy.fft` because :mod:`scipy.signal` takes
    about a second to import in every feature-extraction job; it agrees with
    SciPy to round-off (the tests compare them).

    Parameters
    ----------
    x : ndarray, shape (n, ...)
        Real samples, n >= 1.

    Returns
    -------
    ndarray of complex, same shape as ``x``.
    """
    x = np.asarray(x)
    if np.iscomplexobj(x):
        raise ValueError(f"the analytic signal needs a real signal, got dtype {x.dtype}")
    n = x.shape[0]
    if n < 1:
        raise ValueError("the analytic signal needs at least 1 sample, got 0")
    spectrum = np.fft.fft(x, axis=0)
    if n % 2 == 0:  # the Nyquist bin n / 2 is kept once
        spectrum[1:n // 2] *= 2.0
        spectrum[n // 2 + 1:] = 0.0
    else:
        spectrum[1:(n + 1) // 2] *= 2.0
        spectrum[(n + 1) // 2:] = 0.0
    return np.fft.ifft(spectrum, axis=0)


def fourier_correction(theta: np.ndarray, order: int) -> np.ndarray:
    """Kralemann's protophase-to-phase correction of order ``order`` (see module docstring)."""
    theta = np.asarray(theta, dtype=float)
    phi = theta.copy()
    for k in range(1, order + 1):
        S = np.mean(np.exp(-1j * k * theta))
        phi += 2 * np.real(S / (1j * k) * (np.exp(1j * k * theta) - 1))
    return phi


def estimate_phase(signals: np.ndarray, order: int = 10, dt_s: float | None = None,
                   cutoff_hz: float | None = None, min_cycles: float = 3.0,
                   max_backward: float = 0.05) -> np.ndarray:
    """Phase of a multichannel oscillation.

    Parameters
    ----------
    signals : ndarray, shape (n, c)
        Uniformly sampled channels (a 1-D array is one channel).
    order : int
        Fourier order ``K`` of the protophase correction.
    dt_s, cutoff_hz : float, optional
        If both are given, each channel is first low-passed (zero phase).
    min_cycles : float
        Fewest protophase turns accepted per channel.
    max_backward : float
        Largest tolerated fraction of steps where the protophase decreases.

    Returns
    -------
    ndarray, shape (n,)
        Unwrapped phase (rad); take ``% (2 pi)`` for ``[0, 2 pi)``.
    """
    x = np.asarray(signals, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 16:
        raise ValueError(f"phase estimation needs an (n >= 16, c) array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x))[0]
        raise ValueError(f"signal has a non-finite value at sample {bad[0]}, channel {bad[1]}")
    if order < 1:
        raise ValueError(f"Fourier order must be >= 1, got {order}")
    if dt_s is not None and cutoff_hz is not None:
        x = lowpass(x, dt_s, cutoff_hz)
    phases = []
    for c in range(x.shape[1]):
        theta = protophase(x[:, c])
        turns = (theta[-1] - theta[0]) / (2 * np.pi)
        if turns < min_cycles:
            raise ValueError(
                f"channel {c} shows {turns:.2f} cycles; phase estimation needs at least {min_cycles:g}"
            )
        backward = np.mean(np.diff(theta) < 0)
        if backward > max_backward:
            warnings.warn(
                f"channel {c}: protophase runs backwards in {100 * backward:.1f}% of steps "
                f"(limit {100 * max_backward:.1f}%); the signal is too noisy for a reliable phase",
                PhaseWarning, stacklevel=2,
            )
        phases.append(fourier_correction(theta, order))
    ref = phases[0]
    aligned = [p - np.angle(np.mean(np.exp(1j * (p - ref)))) for p in phases]
    combined = ref + np.angle(np.mean([np.exp(1j * (p - ref)) for p in aligned], axis=0))
    return fourier_correction(combined, order)
