"""Property-based tests: fuzzed configs, schedules, plant settings and command lines are accepted and run,
or rejected with a named ConfigError/SettingsError/ScheduleError/WaveformError (a command line: exit 2 with
one error line); never any other exception, and never more than 1 GiB of traced memory per example.

The default profile ``ci`` runs 100 derandomised examples per test; ``python -m benchmarks.tools.fuzz_inputs``
runs these tests with profile ``benchmark``, 1,000+ examples each.
"""

import pytest
from hypothesis import event, given

from fuzz_cases import (CASES, check_config, check_hydrogel_settings, check_schedule, check_schedule_file,
                        check_swimmer_settings, names_a_key)
from fuzz_cli import (ALL_CASES, MEMORY_BOUND_BYTES, check_samples_file, check_schedule_cli, check_simulate_cli,
                      within_memory)


def _fuzz(name):
    """The hypothesis test of one fuzzed input kind of :data:`fuzz_cli.ALL_CASES`."""
    strategy, check = ALL_CASES[name]

    @given(strategy())
    def test(value):
        event(check(value))  # "accepted" or "rejected": counted by --hypothesis-show-statistics

    return test


test_fuzzed_configs_run_or_are_rejected_with_a_named_error = _fuzz("config")
test_fuzzed_config_keys_run_or_are_rejected_with_a_named_error = _fuzz("config_keys")
test_fuzzed_schedules_run_or_are_rejected_with_a_named_error = _fuzz("schedule")
test_fuzzed_schedule_files_load_or_are_rejected_with_a_named_error = _fuzz("schedule_file")
test_fuzzed_swimmer_settings_run_or_are_rejected_with_a_named_error = _fuzz("swimmer_settings")
test_fuzzed_hydrogel_settings_validate_or_are_rejected_with_a_named_error = _fuzz("hydrogel_settings")
test_fuzzed_simulate_command_lines_exit_0_or_2_with_one_line = _fuzz("simulate_cli")
test_fuzzed_schedule_command_lines_exit_0_or_2_with_one_line = _fuzz("schedule_cli")
test_fuzzed_samples_files_exit_0_or_2_with_one_line = _fuzz("samples_file")


def test_the_checks_reject_an_unexpected_exception_and_an_unnamed_message():
    """The harness itself can fail: a TypeError propagates, a message without a key fails the check."""
    from fuzz_cases import _expect

    with pytest.raises(TypeError):
        _expect(TypeError("boom"), {"drag_ratio"})
    from fea.core.errors import SettingsError

    with pytest.raises(AssertionError, match="names no key"):
        _expect(SettingsError("something is wrong"), {"drag_ratio"})
    assert names_a_key("swimmer setting 'drag_ratio' = 0.1", {"drag_ratio"})
    assert set(CASES) == {"config", "config_keys", "schedule", "swimmer_settings", "hydrogel_settings",
                          "schedule_file"}


def test_known_bad_inputs_are_rejected_by_the_checks():
    """Hand-picked bad inputs go through the same checks and come out rejected."""
    assert check_config({"optimisation": {"lambda_percent_per_h": float("nan")}}) == "rejected"
    assert check_config({"waveform": {"full_ranges": {"T_low": [30, 30]}}}) == "rejected"
    assert check_config({"plant": "swimmer", "swimmer": {"output_dt_s": 7200}}) == "rejected"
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


def test_the_cli_checks_accept_good_input_and_catch_a_traceback_and_a_second_line(monkeypatch):
    """The command-line checks can fail: a crash out of main, and an exit 1, are caught."""
    assert check_schedule_cli(["schedule", "--cycle", "30", "55", "5", "0.5"]) == "accepted"
    assert check_schedule_cli(["schedule", "--cycle", "-300", "55", "5", "0.5"]) == "rejected"
    assert check_schedule_cli(["schedule", "--cycle", "30", "55", "5", "0.5", "--cycles", "2.0"]) == "rejected"
    assert check_schedule_cli(["schedule", "--cycle", "60", "30", "5", "0.5"]) == "rejected"
    assert check_schedule_cli(["schedule", "--cycle", "30", "55", "0.0001", "0.5", "--cycles", "20000000"]) == \
        "rejected"
    assert check_samples_file((b"[1, 2]", "train00")) == "rejected"
    assert check_samples_file((b"[" * 100_000 + b"]" * 100_000, "train00")) == "rejected"
    assert check_samples_file((b'{"simulations": []}', "nope")) == "rejected"
    import analysis.pipeline.cli

    monkeypatch.setattr(analysis.pipeline.cli, "build_schedule", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        check_schedule_cli(["schedule", "--cycle", "30", "55", "5", "0.5"])
    monkeypatch.setattr(analysis.pipeline.cli, "_run", lambda args: 1)
    with pytest.raises(AssertionError, match="exit 1 for"):
        check_schedule_cli(["schedule", "--cycle", "30", "55", "5", "0.5"])


def test_the_simulate_check_stops_the_fe_plants_before_the_solver():
    """A valid crawler case is accepted without simulating; a schedule at -300 C is rejected with one line."""
    good = b'{"time_s": [0, 3600], "temperature_C": [50, 30]}'
    assert check_simulate_cli(("crawler", "{}", good)) == "accepted"
    assert check_simulate_cli(("swimmer", "{drag_ratio: 2.0}", good)) == "accepted"
    assert check_simulate_cli(("crawler", "{}", good.replace(b"30]", b"-300]"))) == "rejected"
    assert check_simulate_cli(("hydrogel", "{nx: 16.5}", good)) == "rejected"


def test_the_memory_bound_catches_a_large_allocation():
    import numpy as np

    big = within_memory(lambda n: np.ones(n).sum())
    assert big(1000) == 1000
    with pytest.raises(AssertionError, match="example peaked at"):
        big(MEMORY_BOUND_BYTES // 8 + 1000)
