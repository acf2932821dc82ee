"""The optimiser's trust region: distance to the sampled cycles, and SLSQP kept inside it."""

import json

import numpy as np
import pytest

from analysis.cycle.box import Box
from analysis.pipeline.config import ConfigError, resolve_runs
from analysis.features.extract import write_features
from analysis.model.io import save_model
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective, OptimisationWarning, optimise_cycle
from analysis.pipeline.steps.optimise import write_optimum
from analysis.optimise.trust import DataDistance
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES

FULL = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")


def test_distance_by_hand_and_gradient_by_finite_differences():
    d = DataDistance(np.array([[0.0, 0.0], [1.0, 0.0]]), bandwidth=0.5)
    # r^2 = 0 and 1, 2 h^2 = 0.5: d^2 = -0.5 log((1 + e^-2) / 2)
    assert d(np.array([0.0, 0.0])) == pytest.approx(np.sqrt(-0.5 * np.log((1 + np.exp(-2)) / 2)))
    assert d(np.array([0.5, 0.0])) == pytest.approx(0.5)  # both at 0.5
    np.testing.assert_allclose(d(np.array([[0.5, 0.0], [0.5, 2.0]])), [0.5, np.sqrt(4.25)])
    np.testing.assert_allclose(d.leave_one_out(), [1.0, 1.0])  # one other point: its distance
    # identical points: the exact distance; a small bandwidth: the nearest one (plus 2 h^2 log n in d^2)
    same = DataDistance(np.zeros((3, 2)), bandwidth=0.3)
    assert same(np.array([0.3, 0.4])) == pytest.approx(0.5)
    sharp = DataDistance(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0]]), bandwidth=0.01)
    assert sharp(np.array([0.9, 0.2])) == pytest.approx(np.sqrt(0.1**2 + 0.2**2 + 2 * 0.01**2 * np.log(3)), rel=1e-9)
    rng = np.random.default_rng(3)
    pts = DataDistance(rng.random((30, 4)), bandwidth=0.2)
    assert pts.radius(2.0) == pytest.approx(2 * np.median(pts.leave_one_out()))
    for z in rng.random((5, 4)):
        h = 1e-6
        fd = [(pts(z + h * e) - pts(z - h * e)) / (2 * h) for e in np.eye(4)]
        np.testing.assert_allclose(pts.gradient(z), fd, atol=1e-6)


@pytest.mark.parametrize("points, h, message", [
    (np.zeros((1, 2)), 0.2, r"n >= 2"),
    (np.zeros((3, 2)), 0.0, r"bandwidth must be a finite number > 0, got 0.0"),
    (np.zeros((3, 2)), float("inf"), r"bandwidth must be a finite number > 0, got inf"),
    (np.full((3, 2), np.nan), 0.2, "finite"),
])
def test_bad_distance_arguments(points, h, message):
    with pytest.raises(ValueError, match=message):
        DataDistance(points, h)


@pytest.mark.parametrize("factor", [0, -1.0, float("nan"), True])
def test_bad_radius_factor(factor):
    with pytest.raises(ValueError, match="radius factor must be a finite number > 0"):
        DataDistance(np.random.default_rng(0).random((5, 2)), 0.2).radius(factor)


class QuadraticObjective(CycleObjective):
    """dx = 1 - |z - z_peak|^2 in box-normalised coordinates of FULL (isotropic)."""

    def __init__(self, peak_z):
        super().__init__(None, Objective(0.0, "symmetric"))
        self.peak = FULL.low + np.asarray(peak_z) * FULL.width

    def displacement(self, params):
        self.evaluations += len(np.atleast_2d(params))
        z = (np.atleast_2d(params) - self.peak) / FULL.width
        return 1.0 - (z**2).sum(1)


def test_constrained_optimum_is_the_ball_point_towards_the_peak():
    centre = np.full(4, 0.5)
    peak = np.array([0.95, 0.1, 0.8, 0.5])
    distance = DataDistance(np.vstack([centre, centre]), 0.2)  # the ball of radius R about the centre
    free = optimise_cycle(QuadraticObjective(peak), FULL, random_starts=2, seed=1)
    np.testing.assert_allclose((free.x - FULL.low) / FULL.width, peak, atol=1e-4)
    R = 0.2
    res = optimise_cycle(QuadraticObjective(peak), FULL, random_starts=2, seed=1, trust=(distance, R))
    expected = centre + R * (peak - centre) / np.linalg.norm(peak - centre)
    np.testing.assert_allclose((res.x - FULL.low) / FULL.width, expected, atol=1e-4)
    assert res.fun == pytest.approx(1 - (np.linalg.norm(peak - centre) - R) ** 2, abs=1e-6)
    assert res.fun < free.fun - 0.1


def test_an_empty_trust_region_is_warned():
    # the points are 0.8 apart, so at most one lies within 0.4 and d_h >= sqrt(0.08 log(3 / (1 + 2 e^-2))) = 0.26
    centre, e = np.full(4, 0.5), np.eye(4)[0]
    distance = DataDistance(np.vstack([centre, centre + 0.8 * e, centre - 0.8 * e]), 0.2)
    with pytest.warns(OptimisationWarning, match="no SLSQP start ended inside the trust region"):
        optimise_cycle(QuadraticObjective(np.array([1.0, 0.0, 1.0, 0.0])), FULL, random_starts=0,
                       trust=(distance, 0.1))


def test_an_end_point_outside_is_pulled_back_inside():
    # one SLSQP iteration leaves the end point outside the ball; it is pulled back onto the sphere
    centre = np.full(4, 0.5)
    distance = DataDistance(np.vstack([centre, centre]), 0.2)
    with pytest.warns(OptimisationWarning, match="did not converge"):
        res = optimise_cycle(QuadraticObjective(np.array([1.0, 0.0, 1.0, 0.0])), FULL, random_starts=0,
                             trust=(distance, 0.2), maxiter=1)
    assert distance((res.x - FULL.low) / FULL.width) <= 0.2 + 1e-9
    assert any("pulled back inside" in s.message for s in res.starts) or \
        distance((res.starts[0].x - FULL.low) / FULL.width) <= 0.2


def test_write_optimum_records_the_trust_region(swimmer_dataset, fitted_model, tmp_path, swimmer_run):
    train = []
    for f in swimmer_dataset["train"][:4]:
        train.append(str(tmp_path / f"{f.sim_id}.h5"))
        write_features(train[-1], f)
    save_model(fitted_model, tmp_path / "model.h5")
    swimmer_dataset["box"].to_json(tmp_path / "box.json")
    opt = {**swimmer_run()["optimisation"], "random_starts": 1}
    args = (str(tmp_path / "model.h5"), str(tmp_path / "box.json"), train, [], None, Objective(0.05, "symmetric"),
            50.0, 1, 0)
    free = write_optimum(*args[:4], opt, *args[5:], tmp_path / "free.json")
    assert free.trust_region is None and "trust_region" not in json.loads((tmp_path / "free.json").read_text())
    doc = write_optimum(*args[:4], {**opt, "trust_radius": 0.8, "trust_bandwidth": 0.15}, *args[5:],
                        tmp_path / "trust.json")
    tr = json.loads((tmp_path / "trust.json").read_text())["trust_region"]
    assert tr == doc.trust_region and tr["bandwidth"] == 0.15
    assert tr["radius"] == pytest.approx(0.8 * tr["median_loo_distance"])
    assert tr["distance_optimum"] <= tr["radius"] + 1e-6
    box = swimmer_dataset["box"]
    points = np.vstack([(f.cycle_params[1:] - box.low) / box.width for f in swimmer_dataset["train"][:4]])
    assert DataDistance(points, 0.15)((np.array(doc.x) - box.low) / box.width) == pytest.approx(tr["distance_optimum"])


@pytest.mark.parametrize("override, message", [
    ({"optimisation": {"trust_radius": 0}},
     "config key 'optimisation.trust_radius': 0 is less than or equal to the minimum of 0"),
    ({"optimisation": {"trust_radius": "1.0e0"}}, "config key 'optimisation.trust_radius': '1.0e0' is not of type"),
    ({"optimisation": {"trust_bandwidth": 0}},
     "config key 'optimisation.trust_bandwidth': 0 is less than the minimum of 0.001; expected a finite number in [0.001, 10]"),
])
def test_bad_trust_keys_are_named(override, message):
    with pytest.raises(ConfigError) as err:
        resolve_runs(override)
    assert message in str(err.value)


def test_the_trust_region_is_on_by_default_and_off_for_the_swimmer(swimmer_run):
    opt = resolve_runs({})["main"]["optimisation"]
    assert opt["trust_radius"] == 1.0 and opt["trust_bandwidth"] == 0.2
    assert swimmer_run()["optimisation"]["trust_radius"] is None
