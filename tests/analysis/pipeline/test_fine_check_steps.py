"""analysis.pipeline.steps.fine_check: the levels extrapolated, the run's error against the limit."""

import pytest

from analysis.pipeline.steps.fine_check import fine_cycle
from analysis.report.results import MeasuredCycle


def _measured(dx):
    return MeasuredCycle(dx_verified_percent=dx, dx_verified_per_cycle=[dx], F_verified=dx - 0.3, t_cycle_h=6.0)


def test_two_levels_are_extrapolated_and_the_runs_error_taken_against_the_limit():
    # dx(h) = 1 + 0.12 h on h = 1, 1/2, 1/4 (first order): the limit is 1 and the run's error +12 %
    cycle = fine_cycle("final answer", {}, _measured(1.12), [_measured(1.06), _measured(1.03)], 2.0)
    assert cycle.order == pytest.approx(1.0, rel=1e-10)
    assert cycle.dx_extrapolated_percent == pytest.approx(1.0, rel=1e-12)
    assert cycle.discretisation_error == pytest.approx(0.12, rel=1e-10)
    assert cycle.F_levels == [pytest.approx(0.76), pytest.approx(0.73)]


def test_without_monotone_convergence_the_finest_level_is_the_reference():
    cycle = fine_cycle("final answer", {}, _measured(1.12), [_measured(1.00), _measured(1.05)], 2.0)
    assert cycle.dx_extrapolated_percent is None and cycle.order is None
    assert cycle.discretisation_error == pytest.approx(1.12 / 1.05 - 1, rel=1e-12)
    one = fine_cycle("final answer", {}, _measured(1.12), [_measured(1.06)], 2.0)
    assert one.dx_extrapolated_percent is None and one.discretisation_error == pytest.approx(1.12 / 1.06 - 1)
    with pytest.raises(ValueError, match="the fine check of the final answer needs at least one finer level"):
        fine_cycle("final answer", {}, _measured(1.12), [], 2.0)
