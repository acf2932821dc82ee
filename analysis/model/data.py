"""Pooled, phase-labelled samples for model fitting and scoring."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.features.extract import Features
from analysis.features.fourier import fit_series

__all__ = ["PhaseSamples", "XI_NAMES", "nominal_rate_series", "resample_cycles"]

XI_NAMES = ("x", "y", "theta")


def _check(name: str, arr: np.ndarray, n: int, ndim: int) -> np.ndarray:
    arr = np.asarray(arr, dtype=float)
    if arr.ndim != ndim:
        raise ValueError(f"samples field {name!r} must be {ndim}-D, got shape {arr.shape}")
    if arr.shape[0] != n:
        raise ValueError(f"samples field {name!r} has {arr.shape[0]} rows but 'phase' has {n}")
    bad = np.flatnonzero(~np.isfinite(arr.reshape(n, int(np.prod(arr.shape[1:])))).all(axis=1))
    if bad.size:
        raise ValueError(f"samples field {name!r} has a non-finite value in row {int(bad[0])} "
                         f"({bad.size} rows in all)")
    return arr


@dataclass(frozen=True)
class PhaseSamples:
    """Samples from the cycles used for fitting or scoring.

    Parameters
    ----------
    phase : ndarray, shape (n,)
        Phase in ``[0, 2 pi)``.
    r, r_dot : ndarray, shape (n, d)
        Shape and shape velocity (shape units, per s).
    u : ndarray, shape (n,)
        Input, degC.
    xi : ndarray, shape (n, 3)
        Body velocity ``(v_x, v_y, omega)`` in the body frame (m/s, m/s, rad/s).
    group : ndarray of int, shape (n,)
        Cycle label; cross-validation never splits a group.
    body_length_m : float
        Body length of the simulated body, m (> 0): the unit of the displacement in % body length.
    u_dot : ndarray, shape (n,), optional
        Input rate, K/s (the derivative of the smoothed input); needed only by an actuator model
        with ``input_rate=True``.
    """

    phase: np.ndarray
    r: np.ndarray
    r_dot: np.ndarray
    u: np.ndarray
    xi: np.ndarray
    group: np.ndarray
    body_length_m: float = 1.0
    u_dot: np.ndarray | None = None

    def __post_init__(self) -> None:
        phase = np.asarray(self.phase, dtype=float)
        if phase.ndim != 1:
            raise ValueError(f"samples field 'phase' must be 1-D, got shape {phase.shape}")
        n = len(phase)
        _check("phase", phase, n, 1)
        if n and (phase.min() < 0 or phase.max() >= 2 * np.pi):
            raise ValueError(f"phase must lie in [0, 2 pi), got [{phase.min()}, {phase.max()}]")
        r = _check("r", self.r, n, 2)
        r_dot = _check("r_dot", self.r_dot, n, 2)
        if r_dot.shape != r.shape:
            raise ValueError(f"'r_dot' has shape {r_dot.shape} but 'r' has {r.shape}")
        fields = {"phase": phase, "r": r, "r_dot": r_dot, "u": _check("u", self.u, n, 1),
                  "xi": _check("xi", self.xi, n, 2), "group": np.asarray(self.group, dtype=np.int64)}
        if fields["group"].shape != (n,):
            raise ValueError(f"'group' must have shape ({n},), got {fields['group'].shape}")
        length = self.body_length_m
        if isinstance(length, bool) or not isinstance(length, (int, float)) or not np.isfinite(length) or length <= 0:
            raise ValueError(f"samples 'body_length_m' must be a finite length > 0 (m), got {length!r}")
        fields["body_length_m"] = float(length)
        if self.u_dot is not None:
            fields["u_dot"] = _check("u_dot", self.u_dot, n, 1)
        for key, value in fields.items():
            object.__setattr__(self, key, value)

    @property
    def n(self) -> int:
        return len(self.phase)

    @property
    def dim(self) -> int:
        return self.r.shape[1]

    def subset(self, mask: np.ndarray) -> "PhaseSamples":
        """The samples where ``mask`` holds."""
        return PhaseSamples(self.phase[mask], self.r[mask], self.r_dot[mask], self.u[mask], self.xi[mask],
                            self.group[mask], self.body_length_m,
                            None if self.u_dot is None else self.u_dot[mask])

    @classmethod
    def from_features(cls, features: list[Features]) -> "PhaseSamples":
        """Pool every sample inside a cycle after the warm-up; each (simulation, cycle) is a group.

        Raises
        ------
        ValueError
            For no simulations, or simulations of bodies of different lengths.
        """
        if not features:
            raise ValueError("no simulations to pool")
        lengths = sorted({float(f.body_length_m) for f in features})
        if len(lengths) > 1:
            raise ValueError(f"the simulations have different body lengths {lengths} m; pool one body's only")
        parts = []
        for s, f in enumerate(features):
            k = f.cycle_params.shape[0]
            keep = (f.cycle >= f.warmup_cycles) & (f.cycle < k)
            group = s * 100_000 + f.cycle[keep]
            parts.append((f.phase[keep], f.r[keep], f.r_dot[keep], f.u[keep], f.xi[keep], group, f.u_dot[keep]))
        *fields, u_dot = (np.concatenate(p) for p in zip(*parts))
        return cls(*fields, body_length_m=lengths[0], u_dot=u_dot)


def nominal_rate_series(samples: PhaseSamples, order: int) -> np.ndarray:
    """Phase average of the shape rate, ``theta_rdot(phi)``, as a Fourier series (2 order + 1, d)."""
    return fit_series(samples.phase, samples.r_dot, order)


def resample_cycles(samples: PhaseSamples, n: int) -> PhaseSamples:
    """Each cycle (group) of ``samples`` resampled at the phases ``2 pi (j + 1/2) / n``, in stream order.

    Every field (shape, shape rate, input, body velocity) is interpolated linearly in phase between the
    cycle's own samples; a grid phase before the cycle's first sample or after its last takes that
    sample's values (at most one output step of the record). Grid phases farther than the cycle's
    largest sample spacing from its samples are left out, so a partial cycle gives only the grid points
    it covers. A cycle of fewer than two samples is passed on unchanged. The result depends on each
    cycle's samples only, so streaming cycle by cycle or all at once gives the same stream.
    """
    if samples.n == 0:
        return samples
    _, first = np.unique(samples.group, return_index=True)
    grid = 2 * np.pi * (np.arange(n) + 0.5) / n
    parts = []
    for g in samples.group[np.sort(first)]:
        idx = np.flatnonzero(samples.group == g)
        idx = idx[np.argsort(samples.phase[idx], kind="stable")]
        ph = samples.phase[idx]
        if len(idx) < 2:
            parts.append((ph, samples.r[idx], samples.r_dot[idx], samples.u[idx], samples.xi[idx],
                          samples.group[idx]))
            continue
        h = float(np.max(np.diff(ph)))
        at = grid[(grid >= ph[0] - h) & (grid <= ph[-1] + h)]

        def interp(a: np.ndarray) -> np.ndarray:
            return np.column_stack([np.interp(at, ph, a[idx, j]) for j in range(a.shape[1])])

        parts.append((at, interp(samples.r), interp(samples.r_dot), np.interp(at, ph, samples.u[idx]),
                      interp(samples.xi), np.full(len(at), g, dtype=np.int64)))
    return PhaseSamples(*(np.concatenate(f) for f in zip(*parts)), samples.body_length_m)
