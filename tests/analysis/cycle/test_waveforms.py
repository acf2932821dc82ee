import numpy as np
import pytest

from analysis.cycle.waveforms import (SIX, WaveformError, build_schedule, cycle_bounds, cycle_time_h, input_phase,
                                max_cycles, to_six, validate_params)

H = 3600.0


def test_six_parameter_cycle_breakpoints():
    # T_low, t_cool, eta_cool, T_high, t_heat, eta_heat
    s = build_schedule([[25.0, 4.0, 0.25, 60.0, 2.0, 0.5]], "six", 50.0)
    np.testing.assert_allclose(s.time_s / H, [0, 1, 4, 5, 6])
    np.testing.assert_allclose(s.temperature_C, [50, 25, 25, 60, 60])
    assert s.param_names == SIX
    np.testing.assert_allclose(s.cycle_start_s, [0])


def test_consecutive_cycles_start_from_previous_temperature():
    s = build_schedule([[25.0, 4.0, 0.25, 60.0, 2.0, 0.5], [30.0, 2.0, 0.5, 50.0, 1.0, 1.0]], "six", 50.0)
    np.testing.assert_allclose(s.cycle_start_s / H, [0, 6])
    # second cycle: ramp 60 -> 30 over 1 h, hold to 8 h, ramp to 50 over the whole 1 h heating half
    np.testing.assert_allclose(s.time_s[4:] / H, [6, 7, 8, 9])
    np.testing.assert_allclose(s.temperature_C[4:], [60, 30, 30, 50])
    np.testing.assert_allclose(s.temperature_at(np.array([6.5, 8.5]) * H), [45, 40])


def test_full_ramp_adds_no_zero_length_hold():
    s = build_schedule([[30.0, 55.0, 4.0, 1.0]], "symmetric", 50.0)
    np.testing.assert_allclose(s.time_s / H, [0, 2, 4])
    assert np.all(np.diff(s.time_s) > 0)


def test_symmetric_equals_six_parameter_case():
    sym = np.array([[30.0, 55.0, 5.0, 0.5], [22.0, 60.0, 3.0, 1 / 32]])
    six = to_six(sym, "symmetric")
    np.testing.assert_allclose(six, [[30, 2.5, 0.5, 55, 2.5, 0.5], [22, 1.5, 1 / 32, 60, 1.5, 1 / 32]])
    a, b = build_schedule(sym, "symmetric", 50.0), build_schedule(six, "six", 50.0)
    np.testing.assert_allclose(a.time_s, b.time_s)
    np.testing.assert_allclose(a.temperature_C, b.temperature_C)
    np.testing.assert_allclose(cycle_time_h(sym, "symmetric"), [5.0, 3.0])


def test_phase_is_monotone_and_hits_pi_at_the_cooling_end():
    params = [[25.0, 4.0, 0.25, 60.0, 2.0, 0.5], [30.0, 2.0, 0.5, 50.0, 1.0, 1.0]]
    s = build_schedule(params, "six", 50.0)
    t = np.linspace(0, s.time_s[-1], 2001)
    phase, cycle = input_phase(t, s)
    assert np.all((phase >= 0) & (phase < 2 * np.pi))
    for k in (0, 1):
        inside = cycle == k
        assert np.all(np.diff(phase[inside]) > 0)
    start, cool_end, end = cycle_bounds(s)
    np.testing.assert_allclose(cool_end / H, [4, 8])
    np.testing.assert_allclose(end / H, [6, 9])
    ph, cyc = input_phase(np.array([0.0, 2 * H, 4 * H, 5 * H, 6 * H, 8 * H, 9 * H]), s)
    np.testing.assert_allclose(ph, [0, np.pi / 2, np.pi, 1.5 * np.pi, 0, np.pi, 0])
    np.testing.assert_array_equal(cyc, [0, 0, 0, 0, 1, 1, 2])  # the end belongs to "after the last cycle"


@pytest.mark.parametrize(
    "params, message",
    [
        ([[30, 55, 5, 0.01]], r"cycle 0: eta_ramp = 0.01 is invalid; expected a ramp fraction in \[1/32, 1\]"),
        ([[30, 55, 5, 0.5], [30, 55, 5, 1.5]], "cycle 1: eta_ramp = 1.5 is invalid"),
        ([[30, 55, -5, 0.5]], r"t_cycle = -5.0 is invalid; expected a duration in \[0.05, 200\] h"),
        ([[30, 55, 0.01, 0.5]], r"t_cycle = 0.01 is invalid; expected a duration in \[0.05, 200\] h"),
        ([[np.nan, 55, 5, 0.5]], "T_low = nan is invalid"),
        ([[-300, 55, 5, 0.5]], r"T_low = -300.0 is invalid; expected a temperature in the liquid bath, \[0, 100\]"),
        ([[30, 1e300, 5, 0.5]], r"T_high = 1e\+300 is invalid; expected a temperature in the liquid bath"),
        ([[60, 30, 5, 0.5]], "cycle 0: T_low = 60.0 is not below T_high = 30.0 degC"),
        ([[40, 40, 5, 0.5]], "cycle 0: T_low = 40.0 is not below T_high = 40.0 degC"),
        ([[30, 55, 5]], r"symmetric cycle parameters need 4 columns"),
    ],
)
def test_bad_parameters_are_named(params, message):
    with pytest.raises(WaveformError, match=message):
        validate_params(params, "symmetric")


def test_unknown_parameterisation():
    with pytest.raises(WaveformError, match="unknown parameterisation 'five'"):
        build_schedule([[1, 2, 3, 4, 5]], "five", 50.0)


def test_max_cycles_is_set_by_the_duration_or_the_breakpoints():
    """A 5 h cycle is bounded by the 1e7 s duration, a 36 s one (shorter than validate_params allows) by the
    million breakpoints."""
    assert max_cycles(5.0) == int(1.0e7 // (5 * 3600.0)) == 555
    assert max_cycles(0.05) == 55_555
    assert max_cycles(0.01) == (1_000_000 - 1) // 4 == 249_999
    assert max_cycles(1e6) == 0


def test_too_many_cycles_are_refused_before_the_breakpoints_are_built():
    with pytest.raises(WaveformError, match="250000 cycles need up to 1000001 breakpoints; a schedule holds at most"):
        build_schedule(np.tile([30.0, 55.0, 0.05, 0.5], (250_000, 1)), "symmetric", 50.0)


def test_an_initial_temperature_outside_the_bath_is_refused():
    with pytest.raises(WaveformError, match="initial temperature 1000.0 degC is outside the liquid bath"):
        build_schedule([[30, 55, 5, 0.5]], "symmetric", 1000.0)
