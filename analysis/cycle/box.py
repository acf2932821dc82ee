"""Search boxes over waveform parameters and seeded uniform sampling inside them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fea.core.atomic import read_json, write_json_atomic
from analysis.cycle.waveforms import ETA_MIN, ETA_NAMES, DURATION_NAMES, WaveformError, parameter_names

__all__ = ["Box", "sample_cycles"]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box over named waveform parameters.

    Parameters
    ----------
    names : tuple of str, length p
    low, high : ndarray, shape (p,)
        Bounds in each parameter's unit (see :mod:`analysis.cycle.waveforms`).
    """

    names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray

    def __post_init__(self) -> None:
        low = np.asarray(self.low, dtype=float).copy()
        high = np.asarray(self.high, dtype=float).copy()
        names = tuple(self.names)
        if low.shape != (len(names),) or high.shape != (len(names),):
            raise WaveformError(f"box bounds need {len(names)} values each, got {low.shape} and {high.shape}")
        for i, name in enumerate(names):
            if not (np.isfinite(low[i]) and np.isfinite(high[i])):
                raise WaveformError(f"box bound for {name} must be finite, got [{low[i]}, {high[i]}]")
            if low[i] > high[i]:
                raise WaveformError(f"box for {name} has low {float(low[i])!r} above high {float(high[i])!r}")
            if name in ETA_NAMES and (low[i] < ETA_MIN - 1e-12 or high[i] > 1 + 1e-12):
                raise WaveformError(
                    f"box for ramp fraction {name} is [{float(low[i])!r}, {float(high[i])!r}]; expected inside [1/32, 1]"
                )
            if name in DURATION_NAMES and low[i] <= 0:
                raise WaveformError(f"box for duration {name} starts at {float(low[i])!r} h; expected > 0")
        low.setflags(write=False)
        high.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    @classmethod
    def from_mapping(cls, ranges: dict, parameterisation: str) -> "Box":
        """Build from ``{name: [low, high]}`` for the parameterisation's names (extra names ignored)."""
        names = parameter_names(parameterisation)
        missing = [n for n in names if n not in ranges]
        if missing:
            raise WaveformError(f"ranges for {parameterisation} parameters are missing {missing}")
        pairs = []
        for n in names:
            pair = ranges[n]
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                raise WaveformError(f"range for {n} must be [low, high], got {pair!r}")
            pairs.append(pair)
        arr = np.asarray(pairs, dtype=float)
        return cls(names, arr[:, 0], arr[:, 1])

    def to_mapping(self) -> dict:
        """``{name: [low, high]}`` in parameter order."""
        return {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.low, self.high)}

    @property
    def centre(self) -> np.ndarray:
        """Box centre, shape (p,)."""
        return 0.5 * (self.low + self.high)

    @property
    def width(self) -> np.ndarray:
        """Box widths, shape (p,)."""
        return self.high - self.low

    def check_inside(self, outer: "Box", what: str = "box") -> None:
        """Raise :class:`WaveformError` naming the parameter if this box leaves ``outer``."""
        if self.names != outer.names:
            raise WaveformError(f"{what} parameters {self.names} differ from {outer.names}")
        tol = 1e-12 * np.maximum(1.0, np.abs(outer.width))
        for i, name in enumerate(self.names):
            if self.low[i] < outer.low[i] - tol[i] or self.high[i] > outer.high[i] + tol[i]:
                raise WaveformError(
                    f"{what} for {name} is [{float(self.low[i])!r}, {float(self.high[i])!r}], outside the full range "
                    f"[{float(outer.low[i])!r}, {float(outer.high[i])!r}]"
                )

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point of shape (m, p) lies in the box (bool, shape (m,))."""
        points = np.atleast_2d(points)
        return np.all((points >= self.low) & (points <= self.high), axis=1)

    def to_json(self, path: str | Path) -> None:
        """Write ``{names, low, high}`` to ``path`` atomically."""
        write_json_atomic(path, {"names": list(self.names), "low": self.low.tolist(), "high": self.high.tolist()},
                          sort_keys=False)

    @classmethod
    def from_json(cls, path: str | Path) -> "Box":
        """Read a box written by :meth:`to_json`."""
        data = read_json(path)
        return cls(tuple(data["names"]), np.array(data["low"]), np.array(data["high"]))


def sample_cycles(box: Box, n_cycles: int, rng: np.random.Generator) -> np.ndarray:
    """Draw ``n_cycles`` parameter vectors uniformly in ``box``.

    Returns
    -------
    ndarray, shape (n_cycles, p)
    """
    if int(n_cycles) != n_cycles or n_cycles < 0:
        raise WaveformError(f"number of cycles must be a non-negative integer, got {n_cycles!r}")
    u = rng.random((int(n_cycles), len(box.names)))
    return box.low + u * box.width
