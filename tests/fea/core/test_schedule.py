import json

import numpy as np
import pytest

from fea.core.errors import ScheduleError
from fea.core.schedule import Schedule, load_schedule


def test_interpolation_and_grid():
    s = Schedule([0.0, 100.0, 300.0], [50.0, 30.0, 40.0])
    np.testing.assert_allclose(s.temperature_at([0, 50, 100, 200, 300]), [50, 40, 30, 35, 40])
    np.testing.assert_allclose(s.output_grid(100.0), [0, 100, 200, 300])
    grid = s.output_grid(120.0)
    np.testing.assert_allclose(grid, [0, 120, 240, 300])


@pytest.mark.parametrize(
    "times, temps, message",
    [
        ([0, 10, 10], [1, 2, 3], r"strictly increasing; time_s\[1\] = 10.0 is followed by time_s\[2\] = 10.0"),
        ([0, 10, 5], [1, 2, 3], r"time_s\[1\] = 10.0 is followed by time_s\[2\] = 5.0"),
        ([0, 10], [1, 2, 3], "has 2 breakpoints but 'temperature_C' has 3"),
        ([0, np.nan], [1, 2], "non-finite value at flat index 1"),
        ([0], [1], "at least 2 breakpoints"),
        ([0, 10], [50, -300], r"'temperature_C\[1\]' = -300.0 degC is outside the liquid water bath; expected a "
                              r"temperature in \[0, 100\] degC"),
        ([0, 10], [1000, 50], r"'temperature_C\[0\]' = 1000.0 degC is outside the liquid water bath"),
        ([0, 10], [50, 1e300], r"'temperature_C\[1\]' = 1e\+300 degC is outside"),
    ],
)
def test_bad_breakpoints_are_named(times, temps, message):
    with pytest.raises(ScheduleError, match=message):
        Schedule(times, temps)


def test_cycle_metadata_checked():
    with pytest.raises(ScheduleError, match=r"'cycle_params' has shape \(1, 2\), expected \(2 cycles, 2"):
        Schedule([0, 10, 20], [1, 2, 3], cycle_start_s=[0, 10], cycle_params=[[1, 2]], param_names=("a", "b"))
    with pytest.raises(ScheduleError, match="cycle_start_s"):
        Schedule([0, 10, 20], [1, 2, 3], cycle_start_s=[10, 0], cycle_params=[[1], [2]], param_names=("a",))


def test_query_outside_schedule():
    s = Schedule([0.0, 10.0], [1.0, 2.0])
    with pytest.raises(ScheduleError, match=r"query times must lie in \[0.0, 10.0\] s"):
        s.temperature_at([11.0])


def test_json_round_trip_and_file_errors(tmp_path):
    s = Schedule([0, 5, 9], [50, 30, 30], cycle_start_s=[0], cycle_params=[[30, 1, 0.5]],
                 param_names=("T", "t", "eta"))
    path = tmp_path / "W.json"
    path.write_text(json.dumps(s.to_json_dict()))
    back = load_schedule(path)
    np.testing.assert_array_equal(back.time_s, s.time_s)
    np.testing.assert_array_equal(back.cycle_params, s.cycle_params)
    assert back.param_names == s.param_names
    path.write_text(json.dumps({"time_s": [0, 1], "temperature_C": [1, 2], "tempo": 3}))
    with pytest.raises(ScheduleError, match=r"unknown schedule key\(s\) \['tempo'\]"):
        load_schedule(path)
    path.write_text("{not json")
    with pytest.raises(ScheduleError, match="is not valid JSON"):
        load_schedule(path)
    with pytest.raises(ScheduleError, match="schedule file not found"):
        load_schedule(tmp_path / "missing.json")


def test_a_deeply_nested_or_oversized_schedule_file_is_one_named_error(tmp_path):
    """A parser's recursion limit and a file too large to read are input errors, not tracebacks."""
    from fea.core.paths import MAX_INPUT_BYTES

    path = tmp_path / "W.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ScheduleError, match=f"schedule file {path} nests its JSON too deeply"):
        load_schedule(path)
    with open(path, "wb") as fh:  # a sparse file: MAX_INPUT_BYTES + 1 bytes without writing them
        fh.truncate(MAX_INPUT_BYTES + 1)
    with pytest.raises(ScheduleError, match=f"schedule file {path} holds {MAX_INPUT_BYTES + 1} bytes; input files of "
                                            f"at most {MAX_INPUT_BYTES} bytes"):
        load_schedule(path)
