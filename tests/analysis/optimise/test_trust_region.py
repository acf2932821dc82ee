"""The acquisitions' trust region (analysis.optimise.trust_region): the edge rule and the rectangle."""

import numpy as np
import pytest

from analysis.optimise.trust_region import TrustRule, trust_bounds, trust_length


def test_the_edge_starts_at_its_initial_length():
    assert trust_length([1.0], p=6) == 0.8


def test_three_successes_double_the_edge_up_to_its_cap():
    assert trust_length([1.0, 1.1, 1.2, 1.3], p=6) == pytest.approx(1.6)
    assert trust_length([1.0, 1.1, 1.2], p=6) == pytest.approx(0.8)  # two are not enough
    assert trust_length(np.arange(1.0, 20.0), p=6) == pytest.approx(1.6)  # capped
    # a failure between successes restarts the count
    assert trust_length([1.0, 1.1, 1.2, 0.0, 1.3], p=6) == pytest.approx(0.8)


def test_failures_halve_the_edge_after_max_4_p_of_them():
    assert trust_length([1.0] + [0.5] * 6, p=6) == pytest.approx(0.4)
    assert trust_length([1.0] + [0.5] * 5, p=6) == pytest.approx(0.8)
    assert trust_length([1.0] + [0.5] * 8, p=2) == pytest.approx(0.2)  # 4 failures per halving for p < 4
    # an improvement within the tolerance (1e-3 of |F|) is a failure
    assert trust_length([1.0] + [1.0005] * 6, p=6) == pytest.approx(0.4)
    assert trust_length([1.0] + [0.5] * 4, p=6, rule=TrustRule(failures=2)) == pytest.approx(0.2)


def test_the_region_restarts_when_it_has_shrunk_below_its_smallest_edge():
    # 0.8 / 2**6 = 0.0125 > 2**-7; one more halving (0.00625) is below it, so the edge restarts at 0.8
    assert trust_length([1.0] + [0.0] * 24, p=4) == pytest.approx(0.8 / 64)
    assert trust_length([1.0] + [0.0] * 28, p=4) == pytest.approx(0.8)


def test_bad_F_is_named():
    with pytest.raises(ValueError, match=r"need at least one finite verified F, got \[\]"):
        trust_length([], p=3)
    with pytest.raises(ValueError, match=r"got \[1.0, nan\]"):
        trust_length([1.0, float("nan")], p=3)


def test_the_rectangle_has_the_cube_s_volume_and_follows_the_length_scales():
    low, high = trust_bounds(np.array([0.5, 0.5]), 0.4)
    assert low == pytest.approx([0.3, 0.3]) and high == pytest.approx([0.7, 0.7])
    # length scales 1 and 4: edges 0.2 and 0.8, the same area 0.16
    low, high = trust_bounds(np.array([0.5, 0.5]), 0.4, np.array([1.0, 4.0]))
    assert high - low == pytest.approx([0.2, 0.8])
    # clipped to the unit cube at a corner
    low, high = trust_bounds(np.array([0.0, 0.95]), 0.4)
    assert low == pytest.approx([0.0, 0.75]) and high == pytest.approx([0.2, 1.0])


def test_a_fixed_parameter_stays_put_and_does_not_weigh_in():
    low, high = trust_bounds(np.array([0.5, 0.0, 0.5]), 0.4, np.array([1.0, 20.0, 4.0]),
                             free=np.array([True, False, True]))
    assert high - low == pytest.approx([0.2, 0.0, 0.8])
    assert low[1] == high[1] == 0.0
