"""Schedule bounds and number types: named errors before anything large is allocated."""

import time
import tracemalloc

import numpy as np
import pytest

from fea.core.errors import ScheduleError, SettingsError
from fea.core.schedule import MAX_BREAKPOINTS, MAX_DURATION_S, MAX_OUTPUT_POINTS, Schedule
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer


@pytest.mark.parametrize(
    "time_s, temperature_C, message",
    [
        ([0, 10], ["30", 40], r"'temperature_C\[0\]' = '30' is a string; expected a number"),
        ([0, 10], [30, True], r"'temperature_C\[1\]' = True is a bool"),
        ([0, 10], [30, None], r"'temperature_C\[1\]' = None is a NoneType"),
        (np.array(["0", "10"]), [30, 40], r"'time_s\[0\]' = '0' is a string"),
        ([0, 1e11], [30, 40], r"spans 1e\+11 s .*allowed duration is \(0, 1e\+07\] s"),
        ([-1e308, 1e308], [30, 40], r"spans inf s"),
    ],
)
def test_schedule_values_must_be_numbers_within_bounds(time_s, temperature_C, message):
    with pytest.raises(ScheduleError, match=message):
        Schedule(time_s=time_s, temperature_C=temperature_C)


def test_breakpoint_count_is_bounded():
    n = MAX_BREAKPOINTS + 1
    with pytest.raises(ScheduleError, match=f"'time_s' has {n} breakpoints; at most {MAX_BREAKPOINTS}"):
        Schedule(time_s=np.arange(n, dtype=float), temperature_C=np.full(n, 30.0))


def test_output_grid_is_bounded_before_allocating():
    schedule = Schedule(time_s=[0.0, MAX_DURATION_S], temperature_C=[30.0, 40.0])
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(ScheduleError, match=r"output_dt_s = 0.001 s over a schedule of 1e\+07 s gives about "
                                            rf"1e\+10 output points; at most {MAX_OUTPUT_POINTS} are allowed"):
        schedule.output_grid(0.001)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1e6 and time.perf_counter() - start < 1.0
    with pytest.raises(ScheduleError, match=r"dt = nan s; expected a finite value in \(0, inf\) s"):
        schedule.output_grid(float("nan"), key="dt")
    with pytest.raises(ScheduleError, match="output_dt_s must be a number of seconds, got '60'"):
        schedule.output_grid("60")
    assert len(schedule.output_grid(MAX_DURATION_S / (MAX_OUTPUT_POINTS - 2))) <= MAX_OUTPUT_POINTS


@pytest.mark.parametrize("time_s, dt", [([-5e-324, 1.5e-195], 8633.0), ([0.0, 10.0], 10.0 - 1e-12),
                                        ([0.0, 10.0], 3.0), ([1e6, 1e6 + 1e-3], 1.0)])
def test_output_grid_always_spans_the_schedule(time_s, dt):
    grid = Schedule(time_s=time_s, temperature_C=[30.0, 40.0]).output_grid(dt)
    assert grid[0] == time_s[0] and grid[-1] == time_s[-1] and len(grid) >= 2
    assert np.all(np.diff(grid) > 0)


def test_swimmer_pose_steps_are_bounded():
    schedule = Schedule(time_s=[0.0, 1e5], temperature_C=[30.0, 40.0])
    with pytest.raises(SettingsError, match=r"'output_dt_s' = 1.0 s and 'substeps' = 64 give 100000 intervals x 64"):
        simulate_swimmer(schedule, SwimmerSettings(output_dt_s=1.0, substeps=64))


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"drag_ratio": "1.0e6"}, r"'drag_ratio' must be a number, got '1.0e6'; '1.0e6' is a string in YAML 1.1; "
                                  r"write 1.0e\+6"),
        ({"joint_rate_per_h": [1e-300, 1.0]}, r"'joint_rate_per_h\[0\]' = 1e-300 is out of range; expected a value "
                                              r"in \[0.001, 3600.0\]"),
        ({"gain_rad_per_C": [1e300, 0.0]}, r"'gain_rad_per_C\[0\]' = 1e\+300 is out of range"),
        ({"substeps": 1000}, r"'substeps' = 1000 is out of range; expected a value in \[1, 64\]"),
    ],
)
def test_swimmer_settings_bounds(mapping, message):
    with pytest.raises(SettingsError, match=message):
        SwimmerSettings.from_mapping(mapping)
