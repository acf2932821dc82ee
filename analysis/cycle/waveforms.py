"""The parameterised temperature cycle (docs/design.md, section 4).

Six parameters per cycle, in the units users think in:

=========  ==============================================  ========  ============
name       meaning                                         unit      full range
=========  ==============================================  ========  ============
T_low      cooling target                                  degC      20 to 41
t_cool     cooling half-cycle duration                     h         2 to 8
eta_cool   fraction of t_cool spent ramping (then hold)    1         1/32 to 1
T_high     heating target                                  degC      45 to 65
t_heat     heating half-cycle duration                     h         0.5 to 3
eta_heat   fraction of t_heat spent ramping (then hold)    1         1/32 to 1
=========  ==============================================  ========  ============

A cycle starts at the previous temperature, ramps linearly to ``T_low`` over
``eta_cool * t_cool``, holds until ``t_cool``, ramps to ``T_high`` over
``eta_heat * t_heat`` and holds until ``t_heat``. The symmetric
four-parameter case (``T_low, T_high, t_cycle, eta_ramp``) has
``t_cool = t_heat = t_cycle / 2`` and ``eta_cool = eta_heat = eta_ramp``.

The input-timing phase maps the cooling half of each cycle linearly onto
``[0, pi)`` and the heating half onto ``[pi, 2 pi)``.
"""

from __future__ import annotations

import numpy as np

from fea.core.schedule import BATH_RANGE_C, MAX_BREAKPOINTS, MAX_DURATION_S, Schedule

__all__ = [
    "SIX",
    "SYMMETRIC",
    "UNITS",
    "ETA_MIN",
    "HALF_CYCLE_RANGE_H",
    "BREAKPOINTS_PER_CYCLE",
    "max_cycles",
    "DEFAULT_FULL_RANGES",
    "WaveformError",
    "parameter_names",
    "parameterisation_of",
    "to_six",
    "validate_params",
    "cycle_time_h",
    "build_schedule",
    "cycle_bounds",
    "input_phase",
]

SIX = ("T_low", "t_cool", "eta_cool", "T_high", "t_heat", "eta_heat")
SYMMETRIC = ("T_low", "T_high", "t_cycle", "eta_ramp")
PARAMETERISATIONS = {"six": SIX, "symmetric": SYMMETRIC}
UNITS = {"T_low": "degC", "t_cool": "h", "eta_cool": "1", "T_high": "degC", "t_heat": "h",
         "eta_heat": "1", "t_cycle": "h", "eta_ramp": "1"}
ETA_MIN = 1.0 / 32.0
ETA_NAMES = ("eta_cool", "eta_heat", "eta_ramp")
DURATION_NAMES = ("t_cool", "t_heat", "t_cycle")
HALF_CYCLE_RANGE_H = (0.025, 100.0)
"""Shortest and longest half-cycle (cooling or heating), h: a stirred bath follows a set-point change no
faster than about a minute, so a half-cycle under 90 s is not a temperature the body sees; the longest
bounds one cycle at 200 h, beyond every gel's swelling time."""
BREAKPOINTS_PER_CYCLE = 4
"""Most breakpoints one cycle adds to a schedule (ramp and hold, twice)."""
DEFAULT_FULL_RANGES = {
    "T_low": (20.0, 41.0),
    "t_cool": (2.0, 8.0),
    "eta_cool": (ETA_MIN, 1.0),
    "T_high": (45.0, 65.0),
    "t_heat": (0.5, 3.0),
    "eta_heat": (ETA_MIN, 1.0),
    "t_cycle": (2.0, 8.0),
    "eta_ramp": (ETA_MIN, 1.0),
}
_HOUR = 3600.0


class WaveformError(ValueError):
    """Waveform parameters, a parameterisation or a box is invalid."""


def parameter_names(parameterisation: str) -> tuple[str, ...]:
    """Parameter names of ``"six"`` or ``"symmetric"``."""
    if not isinstance(parameterisation, str) or parameterisation not in PARAMETERISATIONS:
        raise WaveformError(
            f"unknown parameterisation {parameterisation!r:.40}; expected one of {sorted(PARAMETERISATIONS)}"
        )
    return PARAMETERISATIONS[parameterisation]


def parameterisation_of(names) -> str:
    """The parameterisation whose names are exactly ``names`` (in order)."""
    names = tuple(names)
    for key, value in PARAMETERISATIONS.items():
        if names == value:
            return key
    raise WaveformError(f"parameter names {list(names)} match no parameterisation ({SIX} or {SYMMETRIC})")


def _as_params(params, parameterisation: str) -> np.ndarray:
    names = parameter_names(parameterisation)
    arr = np.atleast_2d(np.asarray(params, dtype=float))
    if arr.ndim != 2 or arr.shape[1] != len(names):
        raise WaveformError(
            f"{parameterisation} cycle parameters need {len(names)} columns {names}, got shape {arr.shape}"
        )
    return arr


def validate_params(params, parameterisation: str) -> np.ndarray:
    """Check cycle parameters and return them as an array of shape (k, p).

    Ramp fractions must lie in ``[1/32, 1]``, durations must be positive and
    every value finite; the error names the cycle, the parameter and the value.
    """
    arr = _as_params(params, parameterisation)
    names = parameter_names(parameterisation)
    for j, name in enumerate(names):
        col = arr[:, j]
        bad = ~np.isfinite(col)
        if name in ETA_NAMES:
            bad |= (col < ETA_MIN - 1e-12) | (col > 1.0 + 1e-12)
            expected = "a ramp fraction in [1/32, 1]"
        elif name in DURATION_NAMES:
            halves = 2.0 if name == "t_cycle" else 1.0
            low, high = (halves * h for h in HALF_CYCLE_RANGE_H)
            bad |= (col < low) | (col > high)
            expected = f"a duration in [{low:g}, {high:g}] h"
        else:
            bad |= (col < BATH_RANGE_C[0]) | (col > BATH_RANGE_C[1])
            expected = f"a temperature in the liquid bath, [{BATH_RANGE_C[0]:g}, {BATH_RANGE_C[1]:g}] degC"
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise WaveformError(f"cycle {i}: {name} = {float(col[i])!r} is invalid; expected {expected}")
    T_low, T_high = arr[:, names.index("T_low")], arr[:, names.index("T_high")]
    inverted = np.flatnonzero(~(T_low < T_high))
    if inverted.size:
        i = int(inverted[0])
        raise WaveformError(f"cycle {i}: T_low = {float(T_low[i])!r} is not below T_high = {float(T_high[i])!r} "
                            f"degC; expected T_low < T_high (the cycle cools, then heats)")
    return arr


def max_cycles(cycle_h: float) -> int:
    """Most cycles of ``cycle_h`` hours one schedule may hold (its duration and breakpoint bounds).

    Parameters
    ----------
    cycle_h : float
        Duration of one cycle, h (> 0).

    Returns
    -------
    int
        ``min(MAX_DURATION_S // cycle, (MAX_BREAKPOINTS - 1) // BREAKPOINTS_PER_CYCLE)``; 0 when one
        cycle is already too long.
    """
    return int(min(MAX_DURATION_S // (cycle_h * _HOUR), (MAX_BREAKPOINTS - 1) // BREAKPOINTS_PER_CYCLE))


def to_six(params, parameterisation: str) -> np.ndarray:
    """Convert cycle parameters to the six-parameter form, shape (k, 6)."""
    arr = validate_params(params, parameterisation)
    if parameterisation == "six":
        return arr
    T_low, T_high, t_cycle, eta = arr.T
    return np.column_stack([T_low, t_cycle / 2, eta, T_high, t_cycle / 2, eta])


def cycle_time_h(params, parameterisation: str) -> np.ndarray:
    """Cycle time ``t_cool + t_heat`` in hours, shape (k,)."""
    six = to_six(params, parameterisation)
    return six[:, 1] + six[:, 4]


def build_schedule(params, parameterisation: str, initial_temperature_C: float,
                   start_s: float = 0.0) -> Schedule:
    """Breakpoints of consecutive cycles, with the cycle metadata attached.

    Parameters
    ----------
    params : array_like, shape (k, p)
        One row per cycle, in the order of :func:`parameter_names`.
    parameterisation : {"six", "symmetric"}
    initial_temperature_C : float
        Temperature at ``start_s``; the first cycle ramps from it.
    start_s : float
        Start time in seconds.

    Returns
    -------
    Schedule
        Breakpoints in s and degC; a hold of zero length (ramp fraction 1)
        adds no breakpoint, so times stay strictly increasing.
    """
    arr = validate_params(params, parameterisation)
    if len(arr) * BREAKPOINTS_PER_CYCLE + 1 > MAX_BREAKPOINTS:
        raise WaveformError(f"{len(arr)} cycles need up to {len(arr) * BREAKPOINTS_PER_CYCLE + 1} breakpoints; a "
                            f"schedule holds at most {MAX_BREAKPOINTS}")
    if not BATH_RANGE_C[0] <= initial_temperature_C <= BATH_RANGE_C[1]:
        raise WaveformError(f"initial temperature {initial_temperature_C!r} degC is outside the liquid bath; expected "
                            f"a temperature in [{BATH_RANGE_C[0]:g}, {BATH_RANGE_C[1]:g}] degC")
    six = to_six(arr, parameterisation)
    duration_s = float(np.sum(six[:, 1] + six[:, 4])) * _HOUR
    if duration_s > MAX_DURATION_S:
        raise WaveformError(
            f"{len(six)} cycles last {duration_s:.6g} s in total (sum of t_cool + t_heat); "
            f"the allowed schedule duration is (0, {MAX_DURATION_S:g}] s"
        )
    times, temps, starts = [start_s], [float(initial_temperature_C)], []
    t = start_s
    for T_low, t_cool, eta_cool, T_high, t_heat, eta_heat in six:
        starts.append(t)
        for target, half, eta in ((T_low, t_cool, eta_cool), (T_high, t_heat, eta_heat)):
            ramp_end, half_end = t + eta * half * _HOUR, t + half * _HOUR
            times.append(ramp_end)
            temps.append(target)
            if half_end - ramp_end > 1e-9 * _HOUR:
                times.append(half_end)
                temps.append(target)
            else:
                times[-1] = half_end
            t = half_end
    return Schedule(time_s=np.array(times), temperature_C=np.array(temps),
                    cycle_start_s=np.array(starts), cycle_params=arr,
                    param_names=parameter_names(parameterisation))


def cycle_bounds(schedule: Schedule) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, cooling-end and end times (s) of each cycle of a schedule from :func:`build_schedule`.

    Returns
    -------
    start, cool_end, end : ndarray, shape (k,)
    """
    if schedule.cycle_params.shape[0] == 0:
        raise WaveformError("schedule carries no cycle metadata (cycle_start_s / cycle_params)")
    six = to_six(schedule.cycle_params, parameterisation_of(schedule.param_names))
    start = np.asarray(schedule.cycle_start_s, dtype=float)
    cool_end = start + six[:, 1] * _HOUR
    end = start + (six[:, 1] + six[:, 4]) * _HOUR
    return start, cool_end, end


def input_phase(t: np.ndarray, schedule: Schedule) -> tuple[np.ndarray, np.ndarray]:
    """Input-timing phase and cycle index of each time.

    Parameters
    ----------
    t : ndarray, shape (m,)
        Times in s.
    schedule : Schedule
        With cycle metadata (from :func:`build_schedule`).

    Returns
    -------
    phase : ndarray, shape (m,)
        In ``[0, 2 pi)``: cooling maps linearly onto ``[0, pi)``, heating onto
        ``[pi, 2 pi)``. Times before the first cycle get phase 0 and index -1;
        times at or after the last cycle's end get phase 0 and index ``k``.
    cycle : ndarray of int, shape (m,)
    """
    t = np.asarray(t, dtype=float)
    start, cool_end, end = cycle_bounds(schedule)
    k = len(start)
    cycle = np.searchsorted(start, t, side="right") - 1
    cycle[(cycle == k - 1) & (t >= end[-1])] = k
    inside = (cycle >= 0) & (cycle < k)
    phase = np.zeros_like(t)
    c = cycle[inside]
    ti = t[inside]
    cooling = ti < cool_end[c]
    ph = np.where(
        cooling,
        np.pi * (ti - start[c]) / (cool_end[c] - start[c]),
        np.pi + np.pi * (ti - cool_end[c]) / (end[c] - cool_end[c]),
    )
    phase[inside] = np.clip(ph, 0.0, np.nextafter(2 * np.pi, 0))
    return phase, cycle
