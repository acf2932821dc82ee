import logging

import numpy as np
import pytest

from analysis.box import Box
from analysis.optimise import CycleObjective, optimise_cycle, shrink_box
from analysis.waveforms import DEFAULT_FULL_RANGES

FULL = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")


def test_shrink_is_exact_centred_and_inside():
    rng = np.random.default_rng(0)
    box = FULL
    for _ in range(6):
        centre = box.low + rng.random(4) * box.width
        new = shrink_box(box, centre, 0.65, FULL)
        np.testing.assert_allclose(new.width, 0.65 * box.width, rtol=1e-12)
        new.check_inside(FULL)
        inner = (centre - new.width / 2 >= FULL.low) & (centre + new.width / 2 <= FULL.high)
        np.testing.assert_allclose(new.centre[inner], centre[inner], rtol=1e-12)  # centred when possible
        box = new
    corner = shrink_box(FULL, FULL.low, 0.5, FULL)  # an optimum on the bound: shifted, not squeezed
    np.testing.assert_allclose(corner.low, FULL.low)
    np.testing.assert_allclose(corner.width, 0.5 * FULL.width)


@pytest.mark.parametrize("factor", [0.0, 1.0, 1.5, -0.2, True, "0.5"])
def test_bad_shrink_factor(factor):
    with pytest.raises(ValueError, match=r"shrink factor must be a number in \(0, 1\)"):
        shrink_box(FULL, FULL.centre, factor, FULL)


class Quadratic:
    """A stand-in for the model: dx is a known concave quadratic of the parameters."""

    def __init__(self, peak, scale):
        self.peak, self.scale = np.asarray(peak), np.asarray(scale)

    def displacement(self, params):
        z = (np.atleast_2d(params) - self.peak) / self.scale
        return 1.0 - (z**2).sum(1)


def quadratic_objective(peak, lam=0.0):
    obj = CycleObjective.__new__(CycleObjective)
    quad = Quadratic(peak, FULL.width)
    obj.parameterisation, obj.lam, obj.evaluations = "symmetric", lam, 0
    obj.displacement = quad.displacement
    return obj


def test_finds_a_known_interior_optimum():
    peak = np.array([27.0, 58.0, 4.5, 0.4])
    res = optimise_cycle(quadratic_objective(peak), FULL, random_starts=2, seed=1)
    np.testing.assert_allclose(res.x, peak, atol=1e-3 * FULL.width.max())
    assert res.F == pytest.approx(1.0, abs=1e-6)
    assert len(res.starts) == 3 and all(s.success for s in res.starts)


def test_respects_the_bounds_and_the_lambda_penalty():
    # peak far outside the box: the optimum sits on the bound; lambda pulls t_cycle to its lower bound
    peak = np.array([10.0, 80.0, 20.0, 2.0])
    box = Box(FULL.names, np.array([22.0, 50.0, 3.0, 0.1]), np.array([30.0, 60.0, 6.0, 0.8]))
    res = optimise_cycle(quadratic_objective(peak), box, random_starts=3, seed=2)
    assert box.contains(res.x[None])[0]
    np.testing.assert_allclose(res.x, [22.0, 60.0, 6.0, 0.8], atol=1e-9)
    penalised = optimise_cycle(quadratic_objective(np.array([26.0, 55.0, 4.5, 0.4]), lam=10.0), box,
                               random_starts=0)
    assert penalised.x[2] == pytest.approx(3.0)
    for s in res.starts:
        assert box.contains(s.x[None])[0]


def test_failed_start_is_warned(caplog):
    peak = np.array([27.0, 58.0, 4.5, 0.4])
    with caplog.at_level(logging.WARNING, logger="analysis.optimise"):
        res = optimise_cycle(quadratic_objective(peak), FULL, random_starts=1, maxiter=1)
    assert any(not s.success for s in res.starts)
    assert "did not converge" in caplog.text


@pytest.mark.parametrize("lam", [-0.1, "0.1", float("nan"), True])
def test_bad_lambda(lam, fitted_model):
    with pytest.raises(ValueError, match="lambda must be a finite number >= 0"):
        CycleObjective(fitted_model, "symmetric", lam)


def test_model_objective_is_deterministic(fitted_model):
    obj = CycleObjective(fitted_model, "symmetric", 0.05)
    a = optimise_cycle(obj, FULL, random_starts=2, seed=5)
    b = optimise_cycle(CycleObjective(fitted_model, "symmetric", 0.05), FULL, random_starts=2, seed=5)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.F == b.F
    # the swimmer's optimum: the coldest and hottest targets with fast ramps
    np.testing.assert_allclose(a.x[[0, 1]], [20.0, 65.0], atol=1e-6)
    assert a.x[3] < 0.1 and 4.0 < a.x[2] < 8.0
