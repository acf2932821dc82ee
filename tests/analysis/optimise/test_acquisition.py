"""Expected improvement and the Gaussian process of the verified F (analysis.optimise.acquisition)."""

import numpy as np
import pytest

from analysis.optimise.acquisition import ResidualGP, expected_improvement, propose


def test_expected_improvement_closed_form_and_monte_carlo():
    # at mean == best it is sd * phi(0); with sd 0 it is the plain improvement
    assert expected_improvement(np.array([1.0]), np.array([0.2]), 1.0)[0] == pytest.approx(0.2 / np.sqrt(2 * np.pi))
    assert expected_improvement(np.array([1.3, 0.7]), np.array([0.0, 0.0]), 1.0) == pytest.approx([0.3, 0.0])
    rng = np.random.default_rng(0)
    for mean, sd, best in [(0.4, 0.3, 0.5), (0.9, 0.05, 0.5), (0.0, 2.0, 1.0)]:
        y = rng.normal(mean, sd, 400_000)
        mc = np.maximum(y - best, 0).mean()
        assert expected_improvement(np.array([mean]), np.array([sd]), best)[0] == pytest.approx(mc, rel=0.02, abs=1e-4)


def test_a_prior_equal_to_the_truth_leaves_nothing_to_learn():
    truth = lambda z: 1.0 - np.sum((np.atleast_2d(z) - 0.3) ** 2, axis=1)  # noqa: E731
    z = np.random.default_rng(1).uniform(size=(8, 2))
    gp = ResidualGP(truth).fit(z, truth(z))
    test = np.random.default_rng(2).uniform(size=(20, 2))
    mean, sd = gp.predict(test)
    assert mean == pytest.approx(truth(test), abs=1e-6)
    assert gp.offset_ == pytest.approx(0.0, abs=1e-12)


def test_the_process_corrects_a_biased_prior_where_it_has_data():
    truth = lambda z: np.sin(3 * np.atleast_2d(z)[:, 0]) + 0.5 * np.atleast_2d(z)[:, 1]  # noqa: E731
    biased = lambda z: truth(z) + 0.3 * np.atleast_2d(z)[:, 0]  # noqa: E731  # a smooth, systematic error
    z = np.random.default_rng(3).uniform(size=(30, 2))
    gp = ResidualGP(biased, seed=0).fit(z, truth(z))
    test = np.random.default_rng(4).uniform(0.1, 0.9, size=(50, 2))
    mean, sd = gp.predict(test)
    assert np.max(np.abs(mean - truth(test))) < 0.02 < np.max(np.abs(biased(test) - truth(test)))
    # at the data the posterior is sure; far from it (another corner, no data) it is not
    assert gp.predict(z[:1])[1][0] < 0.01


def test_propose_finds_the_maximum_of_a_well_sampled_function():
    f = lambda z: -np.sum((np.atleast_2d(z) - np.array([0.7, 0.2])) ** 2, axis=1)  # noqa: E731
    z = np.random.default_rng(5).uniform(size=(25, 2))
    gp = ResidualGP().fit(z, f(z))
    prop = propose(gp, best=float(f(z).max()), seed=0)
    assert np.linalg.norm(prop.z - [0.7, 0.2]) < 0.08
    assert prop.expected_improvement >= 0 and prop.best == pytest.approx(f(z).max())
    assert 0 <= prop.z.min() and prop.z.max() <= 1
    # the same inputs give the same proposal
    again = propose(ResidualGP().fit(z, f(z)), best=float(f(z).max()), seed=0)
    assert np.array_equal(again.z, prop.z)


def test_few_points_keep_the_initial_hyperparameters():
    z = np.array([[0.5, 0.5], [0.2, 0.9]])
    gp = ResidualGP(length_scale=0.3).fit(z, np.array([1.0, 2.0]))
    assert "length_scale=0.3," in str(gp.gp_.kernel_)
    mean, _ = gp.predict(z)
    assert mean == pytest.approx([1.0, 2.0], abs=1e-3)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match=r"points of shape \(3, 2\) and 2 values"):
        ResidualGP().fit(np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        ResidualGP().fit(np.zeros((2, 2)), np.array([1.0, np.nan]))


def test_a_scaled_prior_recovers_a_model_of_the_wrong_size():
    """A model that predicts 3 F + 5 has the right shape: scaled, it is the truth, and nothing is left to learn."""
    truth = lambda z: np.cos(2 * np.atleast_2d(z)[:, 0]) - np.atleast_2d(z)[:, 1] ** 2  # noqa: E731
    model = lambda z: 3 * truth(z) + 5  # noqa: E731
    z = np.random.default_rng(6).uniform(size=(6, 2))
    gp = ResidualGP(model, scale_prior=True).fit(z, truth(z))
    assert (gp.prior_scale_, gp.prior_shift_) == (pytest.approx(1 / 3), pytest.approx(-5 / 3))
    test = np.random.default_rng(7).uniform(size=(20, 2))
    assert gp.predict(test)[0] == pytest.approx(truth(test), abs=1e-6)
    # a model that ranks the cycles backwards keeps only its level; with 2 points it is taken as it is
    backwards = ResidualGP(lambda z: -model(z), scale_prior=True).fit(z, truth(z))
    assert backwards.prior_scale_ == 0.0 and backwards.prior_shift_ == pytest.approx(truth(z).mean())
    two = ResidualGP(model, scale_prior=True).fit(z[:2], truth(z[:2]))
    assert (two.prior_scale_, two.prior_shift_) == (1.0, 0.0)


def test_propose_stays_in_its_rectangle_and_finds_the_maximum_there():
    # the maximum (0.7, 0.2) lies outside the rectangle: the best point inside is its nearest corner
    f = lambda z: -np.sum((np.atleast_2d(z) - np.array([0.7, 0.2])) ** 2, axis=1)  # noqa: E731
    z = np.random.default_rng(5).uniform(size=(25, 2))
    gp = ResidualGP().fit(z, f(z))
    low, high = np.array([0.1, 0.4]), np.array([0.5, 0.8])
    inside = np.all((z >= low) & (z <= high), axis=1)
    prop = propose(gp, best=float(f(z[inside]).max()), seed=0, low=low, high=high)
    assert np.all(prop.z >= low) and np.all(prop.z <= high)
    assert np.linalg.norm(prop.z - [0.5, 0.4]) < 0.05
    with pytest.raises(ValueError, match=r"need 0 <= low <= high <= 1 of shape \(2,\), got low \[0.6, 0.0\]"):
        propose(gp, best=0.0, low=np.array([0.6, 0.0]), high=np.array([0.5, 1.0]))


def test_the_length_scales_and_the_prior_mean_are_public():
    z = np.random.default_rng(6).uniform(size=(12, 2))
    F = np.sin(4 * z[:, 0])  # no dependence on the second parameter
    gp = ResidualGP(lambda zz: 2.0 * np.atleast_2d(zz)[:, 0], isotropic_below=1).fit(z, F)
    assert gp.length_scales_.shape == (2,) and gp.length_scales_[1] > 3 * gp.length_scales_[0]
    assert gp.prior_mean(np.array([[0.25, 0.9]])) == pytest.approx([0.5])


def test_below_ten_points_per_parameter_the_length_scale_is_shared():
    rng = np.random.default_rng(7)
    f = lambda z: np.sin(4 * z[:, 0])  # noqa: E731
    z = rng.uniform(size=(19, 2))
    shared = ResidualGP().fit(z, f(z)).length_scales_
    assert shared.shape == (2,) and shared[0] == shared[1]
    z = rng.uniform(size=(20, 2))  # 10 per parameter: one length scale each, the flat one long
    own = ResidualGP().fit(z, f(z)).length_scales_
    assert own[1] > 3 * own[0]


def _bowl(z):
    return 1.0 - np.sum((np.atleast_2d(z) - np.array([0.7, 0.3])) ** 2, axis=1)


def test_faithful_sampled_cycles_sharpen_the_process_and_get_a_small_variance():
    rng = np.random.default_rng(11)
    z, zs = rng.uniform(size=(3, 2)), rng.uniform(size=(40, 2))
    test = rng.uniform(size=(200, 2))
    alone = ResidualGP(seed=0).fit(z, _bowl(z))
    both = ResidualGP(seed=0).fit(z, _bowl(z), zs, _bowl(zs) + rng.normal(0, 0.01, 40))
    error = lambda gp: float(np.sqrt(np.mean((gp.predict(test)[0] - _bowl(test)) ** 2)))  # noqa: E731
    # three verified points cannot place the bowl's top; forty good samples can
    assert error(both) < 0.2 * error(alone)
    # the smallest candidate variance: 0.01 of the spread of all F
    assert both.sampled_noise_ == pytest.approx(0.01 * np.var(np.concatenate([_bowl(z), both.F_sampled_])))
    # the verified cycles are still the process's own points: the incumbent is theirs
    assert both.z_.shape == (3, 2) and both.z_sampled_.shape == (40, 2) and alone.sampled_noise_ is None


def test_sampled_cycles_unrelated_to_F_are_left_out():
    rng = np.random.default_rng(12)
    z, zs = rng.uniform(size=(12, 2)), rng.uniform(size=(40, 2))
    test = rng.uniform(size=(200, 2))
    alone = ResidualGP(seed=0).fit(z, _bowl(z))
    noise = rng.normal(0.8, 0.3, 40)  # a measurement of something else
    both = ResidualGP(seed=0).fit(z, _bowl(z), zs, noise)
    # with them the left-out verified cycles are predicted worse, so the process is the verified one's
    assert both.sampled_noise_ is None
    assert both.predict(test)[0] == pytest.approx(alone.predict(test)[0], abs=1e-12)
    assert both.z_sampled_.shape == (40, 2)


def test_bad_sampled_input_is_named():
    with pytest.raises(ValueError, match=r"sampled points of shape \(m, 2\) and m values, got points of shape "
                                         r"\(4, 2\) and 3 values"):
        ResidualGP().fit(np.zeros((2, 2)), np.zeros(2), np.zeros((4, 2)), np.zeros(3))
    with pytest.raises(ValueError, match="sampled points and F must be finite"):
        ResidualGP().fit(np.zeros((2, 2)), np.zeros(2), np.zeros((1, 2)), np.array([np.inf]))
