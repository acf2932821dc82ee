"""Temperature schedules: piecewise-linear breakpoints, the input of every plant.

A schedule file (``W.json``) is a JSON object::

    {
      "time_s":        [t0, t1, ...],        # strictly increasing, seconds
      "temperature_C": [T0, T1, ...],        # bath temperature at each breakpoint
      "cycle_start_s": [s0, s1, ...],        # optional metadata: start of each cycle
      "cycle_params":  [[...], [...], ...],  # optional metadata: one row per cycle
      "param_names":   ["T_low", ...]        # names of the cycle_params columns
    }

Between breakpoints the temperature is linear; the simulation runs from the
first to the last breakpoint. The cycle metadata is passed through to the
record untouched; simulators never interpret it.

Every value must be a JSON number (a string such as ``"30"`` is rejected, not
converted). Schedules are bounded so that a typo fails with a named error
before anything large is allocated: at most :data:`MAX_BREAKPOINTS`
breakpoints, a duration of at most :data:`MAX_DURATION_S` and an output grid
of at most :data:`MAX_OUTPUT_POINTS` points (:meth:`Schedule.output_grid`).
Every temperature lies in the liquid water bath, :data:`BATH_RANGE_C`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fea.core.errors import ScheduleError
from fea.core.paths import read_text_input

__all__ = ["Schedule", "load_schedule", "BATH_RANGE_C", "MAX_BREAKPOINTS", "MAX_DURATION_S", "MAX_OUTPUT_POINTS"]

BATH_RANGE_C = (0.0, 100.0)
"""The liquid water bath, degC: every temperature of a schedule (and of a cycle) lies inside it."""

MAX_BREAKPOINTS = 1_000_000
"""Most breakpoints a schedule may have."""
MAX_DURATION_S = 1.0e7
"""Longest schedule, s (about 116 days; a main-job simulation is under 100 h)."""
MAX_OUTPUT_POINTS = 200_000
"""Most points of an output grid (a 100 h simulation at the default 120 s has 3,001)."""


def _first_non_number(values, name: str, index: tuple[int, ...] = ()) -> str | None:
    """A message naming the first string, bool or other non-number in nested lists, else None."""
    if isinstance(values, np.ndarray):
        if values.dtype.kind in "biuf":
            return None if values.dtype.kind != "b" else f"schedule field {name!r} must hold numbers, got booleans"
        values = values.tolist()
    if isinstance(values, (list, tuple)):
        for i, v in enumerate(values):
            msg = _first_non_number(v, name, index + (i,))
            if msg is not None:
                return msg
        return None
    if isinstance(values, bool) or not isinstance(values, (int, float, np.integer, np.floating)):
        where = name + "".join(f"[{i}]" for i in index)
        kind = "a string" if isinstance(values, str) else f"a {type(values).__name__}"
        return f"schedule field {where!r} = {values!r:.40} is {kind}; expected a number (write 30.0, not \"30.0\")"
    return None


def _as_float_array(values, name: str, ndim: int) -> np.ndarray:
    msg = _first_non_number(values, name)
    if msg is not None:
        raise ScheduleError(msg)
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ScheduleError(f"schedule field {name!r} must be numeric, got {values!r:.80}") from exc
    if arr.ndim != ndim and not (ndim == 2 and arr.size == 0):
        raise ScheduleError(f"schedule field {name!r} must be {ndim}-D, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr.ravel()))
    if bad.size:
        raise ScheduleError(
            f"schedule field {name!r} has a non-finite value at flat index {int(bad[0])}: "
            f"{float(arr.ravel()[bad[0]])!r}"
        )
    return arr


@dataclass(frozen=True)
class Schedule:
    """A piecewise-linear bath-temperature schedule plus pass-through cycle metadata.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Breakpoint times in seconds, strictly increasing, n >= 2.
    temperature_C : ndarray, shape (n,)
        Bath temperature at each breakpoint, degrees Celsius (the swimmer reads
        it as its input in the same unit).
    cycle_start_s : ndarray, shape (k,)
        Start time of each cycle in seconds (metadata; may be empty).
    cycle_params : ndarray, shape (k, p)
        Waveform parameters of each cycle (metadata; may be empty).
    param_names : tuple of str, length p
        Column names of ``cycle_params``.
    """

    time_s: np.ndarray
    temperature_C: np.ndarray
    cycle_start_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cycle_params: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    param_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        t = _as_float_array(self.time_s, "time_s", 1)
        T = _as_float_array(self.temperature_C, "temperature_C", 1)
        if t.shape != T.shape:
            raise ScheduleError(
                f"schedule 'time_s' has {t.size} breakpoints but 'temperature_C' has {T.size}"
            )
        if t.size < 2:
            raise ScheduleError(f"schedule needs at least 2 breakpoints, got {t.size}")
        outside = np.flatnonzero((T < BATH_RANGE_C[0]) | (T > BATH_RANGE_C[1]))
        if outside.size:
            i = int(outside[0])
            raise ScheduleError(
                f"schedule 'temperature_C[{i}]' = {float(T[i])!r} degC is outside the liquid water bath; "
                f"expected a temperature in [{BATH_RANGE_C[0]:g}, {BATH_RANGE_C[1]:g}] degC"
            )
        if t.size > MAX_BREAKPOINTS:
            raise ScheduleError(
                f"schedule 'time_s' has {t.size} breakpoints; at most {MAX_BREAKPOINTS} are allowed"
            )
        span = float(t[-1]) - float(t[0])  # Python floats: inf on overflow, no warning
        if span > MAX_DURATION_S:
            raise ScheduleError(
                f"schedule 'time_s' spans {span:.6g} s (from {float(t[0])!r} to {float(t[-1])!r}); "
                f"the allowed duration is (0, {MAX_DURATION_S:g}] s"
            )
        steps = np.diff(t)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise ScheduleError(
                "schedule 'time_s' must be strictly increasing; "
                f"time_s[{i}] = {float(t[i])!r} is followed by time_s[{i + 1}] = {float(t[i + 1])!r}"
            )
        starts = _as_float_array(self.cycle_start_s, "cycle_start_s", 1)
        params = _as_float_array(self.cycle_params, "cycle_params", 2)
        names = tuple(str(n) for n in self.param_names)
        if params.size == 0:
            params = np.zeros((starts.size, len(names)))
        if params.shape != (starts.size, len(names)):
            raise ScheduleError(
                f"schedule 'cycle_params' has shape {params.shape}, expected "
                f"({starts.size} cycles, {len(names)} param_names)"
            )
        if starts.size and (np.any(np.diff(starts) <= 0) or starts[0] < t[0] or starts[-1] >= t[-1]):
            raise ScheduleError(
                f"schedule 'cycle_start_s' must increase strictly inside [{t[0]}, {t[-1]}), "
                f"got {starts.tolist()}"
            )
        for name, value in (("time_s", t), ("temperature_C", T), ("cycle_start_s", starts), ("cycle_params", params)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "param_names", names)

    @property
    def duration_s(self) -> float:
        """Total simulated time in seconds."""
        return float(self.time_s[-1] - self.time_s[0])

    def temperature_at(self, t: np.ndarray) -> np.ndarray:
        """Bath temperature at times ``t`` (s), linear between breakpoints.

        Parameters
        ----------
        t : array_like, shape (m,)
            Query times in seconds inside ``[time_s[0], time_s[-1]]``.

        Returns
        -------
        ndarray, shape (m,)
            Temperature in degrees Celsius.
        """
        t = np.asarray(t, dtype=float)
        lo, hi = self.time_s[0], self.time_s[-1]
        tol = 1e-9 * max(1.0, abs(hi))
        if np.any(t < lo - tol) or np.any(t > hi + tol):
            raise ScheduleError(f"query times must lie in [{lo}, {hi}] s, got [{t.min()}, {t.max()}]")
        return np.interp(t, self.time_s, self.temperature_C)

    def output_grid(self, dt_s: float, key: str = "output_dt_s") -> np.ndarray:
        """Uniform output times from the first breakpoint, spacing ``dt_s``, ending at the last.

        The last point is the schedule end even when the duration is not a
        multiple of ``dt_s`` (it is then closer than ``dt_s`` to its neighbour),
        and the grid always has at least the two end points.

        Parameters
        ----------
        dt_s : float
            Output spacing, s.
        key : str
            Name of the setting ``dt_s`` came from, for the error message.

        Raises
        ------
        ScheduleError
            If ``dt_s`` is not positive and finite, or the grid would have more
            than :data:`MAX_OUTPUT_POINTS` points (checked before allocating).
        """
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float, np.integer, np.floating)):
            raise ScheduleError(f"{key} must be a number of seconds, got {dt_s!r}")
        if not (dt_s > 0 and math.isfinite(dt_s)):
            raise ScheduleError(f"{key} = {dt_s!r} s; expected a finite value in (0, inf) s")
        points = self.duration_s / dt_s + 2
        if points > MAX_OUTPUT_POINTS:
            raise ScheduleError(
                f"{key} = {dt_s!r} s over a schedule of {self.duration_s:.6g} s gives about {points:.3g} output "
                f"points; at most {MAX_OUTPUT_POINTS} are allowed, so {key} must be >= "
                f"{self.duration_s / (MAX_OUTPUT_POINTS - 2):.4g} s for this schedule"
            )
        n = int(math.floor(self.duration_s / dt_s + 1e-9))
        grid = self.time_s[0] + dt_s * np.arange(n + 1)
        if n == 0 or self.time_s[-1] - grid[-1] > 1e-9 * dt_s:
            grid = np.append(grid, self.time_s[-1])
        else:
            grid[-1] = self.time_s[-1]  # within rounding of the end: end exactly there
        return grid

    def to_json_dict(self) -> dict:
        """The schedule as the JSON-ready mapping documented in the module docstring."""
        return {
            "time_s": self.time_s.tolist(),
            "temperature_C": self.temperature_C.tolist(),
            "cycle_start_s": self.cycle_start_s.tolist(),
            "cycle_params": self.cycle_params.tolist(),
            "param_names": list(self.param_names),
        }

    @classmethod
    def from_json_dict(cls, data: dict, source: str = "<schedule>") -> "Schedule":
        """Build a schedule from the documented mapping; unknown or missing keys are errors."""
        if not isinstance(data, dict):
            raise ScheduleError(f"{source}: a schedule must be a JSON object, got {type(data).__name__}")
        known = {"time_s", "temperature_C", "cycle_start_s", "cycle_params", "param_names"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ScheduleError(f"{source}: unknown schedule key(s) {unknown}; expected some of {sorted(known)}")
        missing = [k for k in ("time_s", "temperature_C") if k not in data]
        if missing:
            raise ScheduleError(f"{source}: schedule is missing required key(s) {missing}")
        try:
            return cls(
                time_s=data["time_s"],
                temperature_C=data["temperature_C"],
                cycle_start_s=data.get("cycle_start_s", []),
                cycle_params=data.get("cycle_params", []),
                param_names=tuple(data.get("param_names", [])),
            )
        except ScheduleError as exc:
            raise ScheduleError(f"{source}: {exc}") from None


def load_schedule(path: str | Path) -> Schedule:
    """Read a ``W.json`` schedule file, with errors that name the file."""
    path = Path(path)
    text = read_text_input(path, "schedule file", "JSON", ScheduleError)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScheduleError(f"schedule file {path} is not valid JSON: {exc}") from None
    except RecursionError:
        raise ScheduleError(f"schedule file {path} nests its JSON too deeply; a schedule is a flat "
                            f"object of number lists") from None
    return Schedule.from_json_dict(data, source=str(path))
