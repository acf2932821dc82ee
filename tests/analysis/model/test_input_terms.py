"""The actuator model's input terms: exponents, and exact recovery of rate- and power-dependent actuators."""

import numpy as np
import pytest

from analysis.model.chained import ChainedModel, input_rate, phase_grid
from analysis.model.input_terms import input_exponents, monomials
from analysis.model.io import load_model, save_model
from analysis.model.local import ActuatorModel, LocomotionModel
from analysis.model.data import PhaseSamples


def test_exponents_and_monomials():
    assert input_exponents(1, False) == [(1, 0)]
    assert input_exponents(2, True) == [(1, 0), (0, 1), (2, 0), (1, 1)]  # the rate enters linearly
    assert input_exponents(3, False) == [(1, 0), (2, 0), (3, 0)]
    assert input_exponents(3, True) == [(1, 0), (0, 1), (2, 0), (1, 1), (3, 0), (2, 1)]
    u, v = np.array([2.0, -1.0]), np.array([3.0, 0.5])
    np.testing.assert_array_equal(monomials(u, v, [(1, 0), (1, 1), (0, 2)]),
                                  [[2.0, 6.0, 9.0], [-1.0, -0.5, 0.25]])
    with pytest.raises(ValueError, match="an input-rate term needs the input rate u_dot"):
        monomials(u, None, [(0, 1)])


def synthetic_samples(rate_law, n=6000, groups=40, seed=0) -> PhaseSamples:
    """Independent draws of (phase, r, u, u_dot) with r_dot from ``rate_law(r, u, u_dot)`` (2 shape variables)."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, n)
    r = rng.normal(size=(n, 2)) * [0.3, 0.2] + [1.0, -0.5]
    u = rng.uniform(20.0, 65.0, n)
    u_dot = rng.normal(size=n) * 5e-3
    return PhaseSamples(phase, r, rate_law(r, u, u_dot), u, np.zeros((n, 3)), rng.integers(0, groups, n),
                        u_dot=u_dot)


C = np.array([2e-4, 5e-5])  # 1/s


def slaved(r, u, u_dot):
    # a fast and a slow actuator: r_dot = k u_dot + c (g u - r), exact in the first-order model with the rate
    return np.column_stack([0.02 * u_dot, -0.01 * u_dot]) + C * (np.column_stack([0.01 * u, -0.02 * u]) - r)


def curved(r, u, u_dot):
    # a cubic equilibrium: exact at input order 3, not below
    g = np.column_stack([1e-4 * (u - 40) ** 3 + 1e-3 * (u - 40) ** 2, 0.01 * u])
    return C * (g - r)


def test_the_input_rate_term_recovers_a_slaved_actuator():
    train, test = synthetic_samples(slaved), synthetic_samples(slaved, seed=1)
    kw = dict(n_windows=12, coefficient_order=3)
    with_rate = ActuatorModel(**kw, input_rate=True).fit(train)
    without = ActuatorModel(**kw, input_rate=False).fit(train)
    assert with_rate.score(test) > 0.999
    assert without.score(test) < 0.9
    # d r_dot / d u_dot = (0.02, -0.01) at any phase and state
    phase, u, v = np.array([0.3, 4.0]), np.array([25.0, 60.0]), np.array([0.0, 0.0])
    a0, E0 = with_rate.affine_terms(phase, u, v)
    a1, E1 = with_rate.affine_terms(phase, u, v + 1e-3)
    np.testing.assert_allclose((a1 - a0) / 1e-3, [[0.02, -0.01]] * 2, rtol=1e-6)
    np.testing.assert_allclose(E0, np.broadcast_to(-np.diag(C), (2, 2, 2)), rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("order, floor", [(1, None), (2, None), (3, 0.999)])
def test_input_order_recovers_a_curved_actuator(order, floor):
    train, test = synthetic_samples(curved), synthetic_samples(curved, seed=1)
    score = ActuatorModel(n_windows=12, coefficient_order=3, input_order=order).fit(train).score(test)
    if floor is None:
        assert score < 0.99  # the curvature is not in the span of the lower orders
    else:
        assert score > floor


def test_bad_input_settings_are_named():
    s = synthetic_samples(slaved, n=600)
    for bad in (0, 5, 1.5, True):
        with pytest.raises(ValueError, match=rf"actuator model: input_order must be an integer in \[1, 4\], got {bad!r}"):
            ActuatorModel(n_windows=12, coefficient_order=3, input_order=bad).fit(s)
    with pytest.raises(ValueError, match="actuator model: input_rate must be true or false, got 'yes'"):
        ActuatorModel(n_windows=12, coefficient_order=3, input_rate="yes").fit(s)
    no_rate = PhaseSamples(s.phase, s.r, s.r_dot, s.u, s.xi, s.group)
    with pytest.raises(ValueError, match="has input_rate=True, but the samples carry no input rate u_dot"):
        ActuatorModel(n_windows=12, coefficient_order=3, input_rate=True).fit(no_rate)
    model = ActuatorModel(n_windows=12, coefficient_order=3, input_rate=True).fit(s)
    with pytest.raises(ValueError, match="has input_rate=True, so it needs the input rate u_dot"):
        model.affine_terms(np.zeros(2), np.full(2, 30.0))
    with pytest.raises(ValueError, match="has input_rate=True, so it needs the input rate u_dot"):
        model.predict(no_rate)


def test_input_rate_on_the_grid_is_the_ramp_rate():
    # one cycle: cool 50 -> 30 C over a quarter of 4 h, heat 30 -> 60 C over half of 2 h
    params = np.array([[[30.0, 4.0, 0.25, 60.0, 2.0, 0.5]]])
    t, phase, u = phase_grid(params, "six", 50.0, 16)
    rate = input_rate(t, u)
    cooling = (phase > 0) & (phase < np.pi * 0.25) & (np.abs(phase - np.pi * 0.25) > np.pi / 16)
    heating = (phase > np.pi) & (phase < np.pi * 1.5) & (np.abs(phase - np.pi * 1.5) > np.pi / 16)
    cooling[0, 1] = False  # the first interior node is one grid step from the start
    np.testing.assert_allclose(rate[cooling], -20.0 / 3600.0, rtol=1e-12)
    np.testing.assert_allclose(rate[heating], 30.0 / 3600.0, rtol=1e-12)
    holds = (np.abs(phase - np.pi * 0.625) < np.pi / 8) | (np.abs(phase - np.pi * 1.75) < np.pi / 8)
    np.testing.assert_allclose(rate[holds], 0.0, atol=1e-15)


def test_a_slaved_actuator_is_followed_in_the_free_run_and_survives_saving(tmp_path):
    # r = k u exactly (r_dot = k u_dot): the chained prediction must follow k u(t) on the grid
    k = np.array([0.02, -0.01])
    train = synthetic_samples(lambda r, u, u_dot: k * u_dot[:, None])
    xi = np.column_stack([train.r_dot[:, 0], np.zeros((train.n, 2))])  # any kinematic body velocity
    train = PhaseSamples(train.phase, train.r, train.r_dot, train.u, xi, train.group, u_dot=train.u_dot)
    model = ChainedModel(actuator=ActuatorModel(n_windows=12, coefficient_order=3, input_rate=True),
                         locomotion=LocomotionModel(n_windows=12, coefficient_order=3), steps_per_cycle=240).fit(train)
    params = np.array([[30.0, 4.0, 0.5, 60.0, 2.0, 0.5]] * 2)
    pred = model.simulate(params, "six", 50.0)
    expected = model.limit_cycle_.predict(np.zeros(1))[0][0] + k * (pred.u[0] - pred.u[0, 0])[:, None]
    scale = np.ptp(expected, axis=0)
    err = np.abs(pred.r[0] - expected).max(0) / scale
    assert np.all(err < 0.01), err  # the ramp ends are smoothed over two grid intervals
    save_model(model, tmp_path / "m.h5")
    np.testing.assert_array_equal(load_model(tmp_path / "m.h5").simulate(params, "six", 50.0).r, pred.r)
