"""The one objective F = dx - lambda t_cycle (analysis/optimise/objective.py)."""

import numpy as np
import pytest

from analysis.optimise.objective import Objective


def test_F_in_both_parameterisations():
    six = np.array([[25.0, 3.0, 0.5, 60.0, 1.5, 0.25], [30.0, 6.0, 1.0, 50.0, 0.5, 1.0]])
    np.testing.assert_allclose(Objective(0.1, "six")([1.0, 2.0], six), [1.0 - 0.1 * 4.5, 2.0 - 0.1 * 6.5])
    symmetric = np.array([30.0, 55.0, 5.0, 0.5])  # one cycle of 5 h
    assert Objective(0.05, "symmetric")(0.5, symmetric)[0] == pytest.approx(0.25, abs=1e-15)
    assert Objective(0.0, "symmetric")(0.5, symmetric)[0] == 0.5
    np.testing.assert_array_equal(Objective(0.05, "symmetric").t_cycle_h(symmetric), [5.0])


def test_from_config_and_mapping_round_trip():
    run = {"optimisation": {"lambda_percent_per_h": 0.2, "iterations": 4}, "waveform": {"parameterisation": "six"}}
    obj = Objective.from_config(run)
    assert obj == Objective(0.2, "six")
    assert obj.to_mapping() == {"lambda_percent_per_h": 0.2, "parameterisation": "six"}
    assert Objective.from_mapping(obj.to_mapping()) == obj


@pytest.mark.parametrize("lam", [-0.1, "0.1", float("nan"), float("inf"), True, None])
def test_bad_lambda_is_named(lam):
    with pytest.raises(ValueError, match=r"lambda must be a finite number >= 0 \(% body length per hour\), got"):
        Objective(lam, "symmetric")


def test_bad_parameterisation_is_named():
    with pytest.raises(ValueError, match=r"parameterisation must be one of \['six', 'symmetric'\], got 'four'"):
        Objective(0.05, "four")
