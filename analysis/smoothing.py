"""Zero-phase low-pass smoothing and derivatives (DESIGN section 7.3).

A Butterworth filter (second-order sections) runs forward and backward
(:func:`scipy.signal.sosfiltfilt`), so it adds no lag and its amplitude
response is squared. The cutoff is set relative to the cycle time: by default
``cutoff_harmonics = 48`` harmonics of the *shortest* cycle of a simulation,
i.e. ``f_c = 48 / min(t_cycle)`` (a 5 h cycle keeps periods down to about
6 minutes). Near-square temperature cycles (ramp fractions of a few per cent)
drive shape transients of tens of minutes, which a lower cutoff smears: on the
swimmer's late, narrow boxes a 12-harmonic cutoff left the free-running
displacement 5-10 % low. The shortest cycle is used so that no cycle loses its
own harmonics; with every signal filtered by the same filter, linear relations
between them survive. Derivatives are then second-order central differences.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cutoff_for_cycles", "lowpass", "smooth_derivative"]


def cutoff_for_cycles(cycle_times_s: np.ndarray, harmonics: float) -> float:
    """Cutoff frequency (Hz): ``harmonics`` over the shortest cycle time (s)."""
    cycle_times_s = np.asarray(cycle_times_s, dtype=float)
    if cycle_times_s.size == 0 or np.any(cycle_times_s <= 0):
        raise ValueError(f"cycle times must be positive, got {cycle_times_s.tolist()}")
    if harmonics <= 0:
        raise ValueError(f"cutoff_harmonics must be positive, got {harmonics!r}")
    return float(harmonics / cycle_times_s.min())


def lowpass(y: np.ndarray, dt_s: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``y`` along axis 0.

    Parameters
    ----------
    y : ndarray, shape (n, ...)
        Uniformly sampled signal(s).
    dt_s : float
        Sample spacing, s.
    cutoff_hz : float
        -3 dB frequency of one pass (-6 dB after both passes).
    order : int
        Filter order of one pass.

    Returns
    -------
    ndarray, same shape as ``y``. If the cutoff is at or above the Nyquist
    frequency there is nothing to remove and ``y`` is returned unchanged.
    """
    y = np.asarray(y, dtype=float)
    nyquist = 0.5 / dt_s
    wn = cutoff_hz / nyquist
    if wn >= 1.0:
        return y.copy()
    from scipy import signal  # imported here: scipy.signal alone takes about 1 s to import

    sos = signal.butter(order, wn, output="sos")
    padlen = min(3 * (2 * len(sos) + 1), len(y) - 1)
    return signal.sosfiltfilt(sos, y, axis=0, padtype="odd", padlen=padlen)


def smooth_derivative(t: np.ndarray, y: np.ndarray, cutoff_hz: float, order: int = 4):
    """Low-pass ``y`` then differentiate by central differences.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniform sample times, s (the last interval may be shorter; it is
        differentiated correctly but filtered as if uniform).
    y : ndarray, shape (n, ...)

    Returns
    -------
    smooth, rate : ndarray, shape (n, ...)
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 3:
        raise ValueError(f"smoothing needs at least 3 samples, got {len(t)}")
    dt = float(np.median(np.diff(t)))
    smooth = lowpass(y, dt, cutoff_hz, order)
    return smooth, np.gradient(smooth, t, axis=0)
