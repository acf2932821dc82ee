"""Zero-phase low-pass smoothing and derivatives (docs/design.md, section 7.3).

A Butterworth filter (second-order sections) runs forward and backward, so it
adds no lag and its amplitude response is squared. The cutoff is set relative
to the cycle time: by default ``cutoff_harmonics = 48`` harmonics of the
*shortest* cycle of a simulation, i.e. ``f_c = 48 / min(t_cycle)`` (a 5 h
cycle keeps periods down to about 6 minutes). Near-square temperature cycles
(ramp fractions of a few per cent) drive shape transients of tens of minutes,
which a lower cutoff smears: on the swimmer's late, narrow boxes a 12-harmonic
cutoff left the free-running displacement 5-10 % low. The shortest cycle is
used so that no cycle loses its own harmonics; with every signal filtered by
the same filter, linear relations between them survive. Derivatives are then
second-order central differences.

The filter is written here in NumPy (:func:`butter_lowpass_sos`,
:func:`sosfilt_zi`, :func:`sosfiltfilt`) instead of calling
:mod:`scipy.signal`, which takes about a second to import, once in every
feature-extraction job. The functions follow SciPy's algorithms step by step
(``scipy.signal.butter(..., output="sos")`` with its default pole-zero
pairing, ``sosfilt_zi``, and ``sosfiltfilt`` with odd padding and the
transposed direct form II of ``sosfilt``), so they agree with SciPy to
round-off; the tests use SciPy as the oracle.
"""

from __future__ import annotations

import numpy as np

__all__ = ["butter_lowpass_sos", "cutoff_for_cycles", "lowpass", "smooth_derivative", "sosfilt_zi",
           "sosfiltfilt"]


def cutoff_for_cycles(cycle_times_s: np.ndarray, harmonics: float) -> float:
    """Cutoff frequency (Hz): ``harmonics`` over the shortest cycle time (s)."""
    cycle_times_s = np.asarray(cycle_times_s, dtype=float)
    if cycle_times_s.size == 0 or np.any(cycle_times_s <= 0):
        raise ValueError(f"cycle times must be positive, got {cycle_times_s.tolist()}")
    if harmonics <= 0:
        raise ValueError(f"cutoff_harmonics must be positive, got {harmonics!r}")
    return float(harmonics / cycle_times_s.min())


def _conjugate_pairs(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split roots into one member of each conjugate pair and the real roots (SciPy's ``_cplxreal``)."""
    tol = 100 * np.finfo(float).eps
    z = z[np.lexsort((abs(z.imag), z.real))]
    real = abs(z.imag) <= tol * abs(z)
    zr = z[real].real
    if len(zr) == len(z):
        return np.array([]), zr
    z = z[~real]
    zp, zn = z[z.imag > 0], z[z.imag < 0]
    if len(zp) != len(zn):
        raise ValueError(f"roots {z.tolist()} hold a complex value with no matching conjugate")
    same_real = np.diff(zp.real) <= tol * abs(zp[:-1])
    diffs = np.diff(np.concatenate(([0], same_real, [0])))
    for start, stop in zip(np.nonzero(diffs > 0)[0], np.nonzero(diffs < 0)[0] + 1):
        for chunk in (zp[start:stop], zn[start:stop]):
            chunk[...] = chunk[np.lexsort([abs(chunk.imag)])]
    if np.any(abs(zp - zn.conj()) > tol * abs(zn)):
        raise ValueError(f"roots {z.tolist()} hold a complex value with no matching conjugate")
    return (zp + zn.conj()) / 2, zr


def _nearest(roots: np.ndarray, to: complex, which: str) -> int:
    """Index of the root nearest ``to``: any root, or the nearest real one (``which="real"``)."""
    order = np.argsort(np.abs(roots - to))
    if which == "any":
        return int(order[0])
    mask = np.isreal(roots[order])
    if which == "complex":
        mask = ~mask
    return int(order[np.nonzero(mask)[0][0]])


def _section(zeros: list, poles: list) -> np.ndarray:
    """One second-order section ``[b0, b1, b2, 1, a1, a2]`` from up to two zeros and two poles."""
    sos = np.zeros(6)
    b, a = np.atleast_1d(np.poly(zeros)), np.atleast_1d(np.poly(poles))
    sos[3 - len(b):3] = b
    sos[6 - len(a):6] = a
    return sos


def _zpk_to_sos(z: np.ndarray, p: np.ndarray, k: float) -> np.ndarray:
    """Second-order sections of a digital filter, SciPy's ``zpk2sos`` with ``pairing="nearest"``.

    The poles nearest the unit circle go into the last section, each paired
    with its nearest zeros; the gain goes into the first section.
    """
    p = np.concatenate((p, np.zeros(max(len(z) - len(p), 0))))
    z = np.concatenate((z, np.zeros(max(len(p) - len(z), 0))))
    n_sections = (max(len(p), len(z)) + 1) // 2
    if len(p) % 2 == 1:
        p, z = np.concatenate((p, [0.0])), np.concatenate((z, [0.0]))
    z = np.concatenate(_conjugate_pairs(z))
    p = np.concatenate(_conjugate_pairs(p))

    def worst(roots: np.ndarray) -> int:
        return int(np.argmin(np.abs(1 - np.abs(roots))))

    sos = np.zeros((n_sections, 6))
    for si in range(n_sections - 1, -1, -1):
        i = worst(p)
        p1, p = p[i], np.delete(p, i)
        if np.isreal(p1) and np.isreal(p).sum() == 0:  # the last real pole
            j = _nearest(z, p1, "real")
            z1, z = z[j], np.delete(z, j)
            sos[si] = _section([z1, 0], [p1, 0])
        elif len(p) + 1 == len(z) and not np.isreal(p1) and np.isreal(p).sum() == 1 and np.isreal(z).sum() == 1:
            j = _nearest(z, p1, "complex")  # one real pole and zero left: pair with a complex zero
            z1, z = z[j], np.delete(z, j)
            sos[si] = _section([z1, z1.conj()], [p1, p1.conj()])
        else:
            if np.isreal(p1):
                real = np.flatnonzero(np.isreal(p))
                j = real[worst(p[real])]
                p2, p = p[j], np.delete(p, j)
            else:
                p2 = p1.conj()
            if len(z) == 0:
                sos[si] = _section([], [p1, p2])
                continue
            j = _nearest(z, p1, "any")
            z1, z = z[j], np.delete(z, j)
            if not np.isreal(z1):
                sos[si] = _section([z1, z1.conj()], [p1, p2])
            elif len(z) > 0:
                j = _nearest(z, p1, "real")
                z2, z = z[j], np.delete(z, j)
                sos[si] = _section([z1, z2], [p1, p2])
            else:
                sos[si] = _section([z1], [p1, p2])
    sos[0][:3] *= k
    return sos


def butter_lowpass_sos(order: int, wn: float) -> np.ndarray:
    """Digital Butterworth low-pass as second-order sections.

    The same design as ``scipy.signal.butter(order, wn, output="sos")``: the
    analog prototype's poles, the pre-warped cutoff, the bilinear transform
    and SciPy's pole-zero pairing.

    Parameters
    ----------
    order : int
        Filter order, >= 1.
    wn : float
        -3 dB frequency over the Nyquist frequency, in (0, 1).

    Returns
    -------
    ndarray, shape (ceil(order / 2), 6)
        Rows ``[b0, b1, b2, 1, a1, a2]``.
    """
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"filter order must be an integer >= 1, got {order!r}")
    if not 0.0 < wn < 1.0:
        raise ValueError(f"normalised cutoff wn = {wn!r} must lie in (0, 1) (1 is the Nyquist frequency)")
    m = np.arange(-order + 1, order, 2, dtype=np.float64)
    p = -np.exp(1j * np.pi * m / (2 * order))  # analog prototype, cutoff 1 rad/s
    z = np.asarray([], dtype=np.float64)
    fs = 2.0
    warped = float(2 * fs * np.tan(np.pi * np.float64(wn) / fs))
    z, p, k = warped * z, warped * p, 1.0 * warped ** (len(p) - len(z))  # low-pass to the warped cutoff
    fs2 = 2.0 * fs  # bilinear transform; zeros at infinity go to Nyquist
    degree = len(p) - len(z)
    z_z = np.concatenate(((fs2 + z) / (fs2 - z), -np.ones(degree)))
    p_z = (fs2 + p) / (fs2 - p)
    k_z = k * np.real(np.prod(fs2 - z) / np.prod(fs2 - p))
    return _zpk_to_sos(z_z, p_z, k_z)


def sosfilt_zi(sos: np.ndarray) -> np.ndarray:
    """Initial state of each section for the steady state of a unit step (SciPy's ``sosfilt_zi``).

    Returns
    -------
    ndarray, shape (n_sections, 2)
    """
    zi = np.empty((sos.shape[0], 2))
    scale = 1.0
    for section, (b, a) in enumerate(zip(sos[:, :3], sos[:, 3:])):
        companion = np.zeros((2, 2))
        companion[0, :] = -a[1:] / a[0]
        companion[1, 0] = 1.0
        zi[section] = scale * np.linalg.solve(np.eye(2) - companion.T, b[1:] - a[1:] * b[0])
        scale *= np.sum(b) / np.sum(a)
    return zi


def _sosfilt_columns(sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """Filter each column of ``x`` (n, c) in transposed direct form II from the states ``zi`` (s, c, 2)."""
    coeffs = sos.tolist()
    out = np.empty_like(x)
    for c in range(x.shape[1]):
        state = zi[:, c, :].tolist()
        column = x[:, c].tolist()
        for n, x_cur in enumerate(column):
            for (b0, b1, b2, _, a1, a2), s in zip(coeffs, state):
                x_new = b0 * x_cur + s[0]
                s[0] = b1 * x_cur - a1 * x_new + s[1]
                s[1] = b2 * x_cur - a2 * x_new
                x_cur = x_new
            column[n] = x_cur
        out[:, c] = column
    return out


def sosfiltfilt(sos: np.ndarray, x: np.ndarray, padlen: int) -> np.ndarray:
    """Forward-backward filter along axis 0 with odd padding (SciPy's ``sosfiltfilt``, ``padtype="odd"``).

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
    x : ndarray, shape (n, ...)
    padlen : int
        Samples of odd extension at each end, in [0, n - 1].

    Returns
    -------
    ndarray, same shape as ``x``.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if not 0 <= padlen < n:
        raise ValueError(f"padlen = {padlen} must lie in [0, {n - 1}] for {n} samples")
    shape = x.shape
    x = x.reshape(n, -1)
    if padlen > 0:
        x = np.concatenate((2 * x[:1] - x[padlen:0:-1], x, 2 * x[-1:] - x[-2:-(padlen + 2):-1]))
    zi = sosfilt_zi(sos)[:, None, :]
    y = _sosfilt_columns(sos, x, zi * x[0][None, :, None])
    y = _sosfilt_columns(sos, y[::-1], zi * y[-1][None, :, None])[::-1]
    if padlen > 0:
        y = y[padlen:-padlen]
    return np.ascontiguousarray(y).reshape(shape)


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
    sos = butter_lowpass_sos(order, wn)
    padlen = min(3 * (2 * len(sos) + 1), len(y) - 1)
    return sosfiltfilt(sos, y, padlen)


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
