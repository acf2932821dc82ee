"""analysis.report.convergence: Richardson extrapolation against power laws written here."""

import math

import pytest

from analysis.report.convergence import richardson


@pytest.mark.parametrize("order", [1.0, 1.5, 2.0])
def test_richardson_recovers_a_power_law_exactly(order):
    # f(h) = f0 + C h^p on h, h/2, h/4: the observed order is p and the extrapolation f0
    f0, C, h = 1.09, -0.3, 0.1
    values = [f0 + C * (h / 2**k) ** order for k in range(3)]
    estimate = richardson(values)
    assert estimate["order"] == pytest.approx(order, rel=1e-10)
    assert estimate["extrapolated"] == pytest.approx(f0, rel=1e-12)


def test_richardson_gives_no_estimate_without_monotone_convergence():
    assert math.isnan(richardson([1.0, 1.1, 1.0])["extrapolated"])  # oscillating
    assert math.isnan(richardson([1.0, 1.1, 1.3])["order"])  # diverging




def test_richardson_needs_three_values_and_a_ratio_above_one():
    with pytest.raises(ValueError, match=r"needs 3 values and a ratio > 1; got 2 values and ratio 2.0"):
        richardson([1.0, 2.0], 2.0)
    with pytest.raises(ValueError, match=r"got 3 values and ratio 1"):
        richardson([1.0, 2.0, 3.0], 1)
