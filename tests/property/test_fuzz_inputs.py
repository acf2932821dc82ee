"""Property-based tests: fuzzed configs, schedules and plant settings are accepted and run, or rejected
with a named ConfigError/SettingsError/ScheduleError/WaveformError; never any other exception.

The default profile ``ci`` runs 30 derandomised examples per test; ``benchmarks/fuzz_inputs.py`` runs the
same checks with 1,000+ examples each.
"""

import pytest
from hypothesis import given

from fuzz_cases import (CASES, check_config, check_hydrogel_settings, check_schedule, check_schedule_file,
                        check_swimmer_settings, config_inputs, hydrogel_settings_inputs, names_a_key,
                        schedule_file_inputs, schedule_inputs, swimmer_settings_inputs)


@given(config_inputs())
def test_fuzzed_configs_run_or_are_rejected_with_a_named_error(cfg):
    check_config(cfg)


@given(schedule_inputs())
def test_fuzzed_schedules_run_or_are_rejected_with_a_named_error(case):
    check_schedule(case)


@given(schedule_file_inputs())
def test_fuzzed_schedule_files_load_or_are_rejected_with_a_named_error(content):
    check_schedule_file(content)


@given(swimmer_settings_inputs())
def test_fuzzed_swimmer_settings_run_or_are_rejected_with_a_named_error(mapping):
    check_swimmer_settings(mapping)


@given(hydrogel_settings_inputs())
def test_fuzzed_hydrogel_settings_validate_or_are_rejected_with_a_named_error(mapping):
    check_hydrogel_settings(mapping)


def test_the_checks_reject_an_unexpected_exception_and_an_unnamed_message():
    """The harness itself can fail: a TypeError propagates, a message without a key fails the check."""
    from fuzz_cases import _expect

    with pytest.raises(TypeError):
        _expect(TypeError("boom"), {"drag_ratio"})
    from fea.core.errors import SettingsError

    with pytest.raises(AssertionError, match="names no key"):
        _expect(SettingsError("something is wrong"), {"drag_ratio"})
    assert names_a_key("swimmer setting 'drag_ratio' = 0.1", {"drag_ratio"})
    assert set(CASES) == {"config", "schedule", "swimmer_settings", "hydrogel_settings", "schedule_file"}


def test_known_bad_inputs_are_rejected_by_the_checks():
    """Hand-picked bad inputs from issue 14 go through the same checks and come out rejected."""
    assert check_config({"optimisation": {"lambda_percent_per_h": float("nan")}}) == "rejected"
    assert check_config({"waveform": {"full_ranges": {"T_low": [30, 30]}}}) == "rejected"
    assert check_config({"swimmer": {"output_dt_s": 7200}}) == "rejected"
    assert check_config({}) == "accepted"
    assert check_schedule(({"time_s": [0, 3600], "temperature_C": ["30", 40]}, 60.0)) == "rejected"
    assert check_schedule(({"time_s": [0, 1e11], "temperature_C": [30, 40]}, 60.0)) == "rejected"
    assert check_schedule(({"time_s": [0, 3.6e5], "temperature_C": [30, 40]}, 0.001)) == "rejected"
    assert check_schedule(({"time_s": [0, 3600], "temperature_C": [30, 40]}, 60.0)) == "accepted"
    assert check_swimmer_settings({"drag_ratio": "1.0e6"}) == "rejected"
    assert check_hydrogel_settings({"problem": "nope"}) == "rejected"
    assert check_hydrogel_settings({"nx": 10**6}) == "rejected"
    assert check_hydrogel_settings({"nx": 32, "problem": "bilayer"}) == "accepted"
    assert check_schedule_file(b"\x00\x01binary") == "rejected"
