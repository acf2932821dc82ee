"""The per-iteration choice of the actuator's input order by cross-validation over whole simulations."""

import dataclasses
import json

import numpy as np
import pytest

from analysis.cycle.box import Box
from analysis.model.chained import chained_model_from_config
from analysis.pipeline.config import ConfigError, resolve_runs
from analysis.features.extract import extract_features, write_features
from analysis.model.io import load_model
from analysis.model.order_selection import InputOrderSearch, OrderScore, choose_order, simulation_folds
from analysis.cycle.plan import plan_iteration
from analysis.pipeline.steps.fit import fit_iteration
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES
from fea.core.schedule import Schedule
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer

LOW, SPAN = 20.0, 45.0  # the warp maps [20, 65] C onto itself


def warp(T):
    """The temperature the swimmer's joints see: convex in the bath temperature (quadratic)."""
    return LOW + SPAN * ((np.asarray(T) - LOW) / SPAN) ** 2


def unwarp(T):
    return LOW + SPAN * np.sqrt(np.clip((np.asarray(T) - LOW) / SPAN, 0.0, None))


@pytest.fixture(scope="module")
def quadratic_actuator_features():
    """Swimmer simulations whose joints respond to a quadratic function of the input.

    The swimmer is driven by the warped breakpoints; its input is read back through the inverse
    warp, so ``r_dot = c (g (warp(u) - ref) - r)``: quadratic in ``u``, which an order-2 actuator
    model explains and an order-1 model does not.
    """
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    plans = plan_iteration(box, parameterisation="symmetric", seed=7, iteration=0, n_train=6, n_test=2,
                           cycles=6, warmup_cycles=1, initial_temperature_C=50.0)
    settings = dataclasses.replace(SwimmerSettings(), gain_rad_per_C=(0.03, -0.03))
    feats = []
    for p in plans:
        s = p.schedule
        warped = Schedule(s.time_s, warp(s.temperature_C), s.cycle_start_s, s.cycle_params, s.param_names)
        f = extract_features(simulate_swimmer(warped, settings), sim_id=p.sim_id, warmup_cycles=1)
        feats.append(dataclasses.replace(f, u=unwarp(f.u)))
    return [f for f in feats if f.sim_id.startswith("train")], [f for f in feats if f.sim_id.startswith("test")]


@pytest.fixture
def model_config(swimmer_run):
    """The swimmer job's model section, smaller: 24 windows, coefficient order 8, 5 folds."""
    return {**swimmer_run()["model"], "n_windows": 24, "coefficient_order": 8, "cv_folds": 5}


def test_folds_are_whole_simulations_in_order():
    folds = simulation_folds(10, 4)
    assert [f.tolist() for f in folds] == [[0, 1, 2], [3, 4, 5], [6, 7], [8, 9]]
    with pytest.raises(ValueError, match=r"folds must be an integer in \[2, 3\].*got 4"):
        simulation_folds(3, 4)


def score(order, r_dot, xi):
    return OrderScore(order, np.array([r_dot]), np.array([xi]))


def test_criterion_on_the_crawler_main_job_tables():
    # the fold means of docs/model.md (benchmarks/studies/actuator_terms.py, 48 windows, width 4, order 23, with the rate)
    iter0 = [score(2, 0.632, 0.429), score(3, 0.672, 0.451), score(4, 0.739, 0.512)]
    iter1 = [score(2, 0.631, 0.492), score(3, 0.576, 0.462), score(4, 0.429, 0.329)]
    assert choose_order(iter0).order == 4
    assert choose_order(iter1).order == 2
    # the binding Gamma decides, not the sum: order 3 has the larger sum but the smaller minimum
    assert choose_order([score(2, 0.60, 0.50), score(3, 0.90, 0.45)]).order == 2
    # a tie goes to the lower order whatever the listing order
    assert choose_order([score(3, 0.7, 0.5), score(2, 0.8, 0.5)]).order == 2
    with pytest.raises(ValueError, match="no candidate orders"):
        choose_order([])


def test_cv_picks_the_order_of_a_quadratic_actuator(quadratic_actuator_features, model_config):
    train, _ = quadratic_actuator_features
    template = chained_model_from_config(model_config, input_order=1)
    search = InputOrderSearch(template, orders=(1, 2), folds=3).fit(train)
    assert search is not None and search.order_ == 2
    by_order = {s.order: s for s in search.scores_}
    assert by_order[2].gamma_r_dot.shape == (3,)
    assert by_order[2].gamma_r_dot.mean() > 0.95
    assert by_order[2].score > by_order[1].score + 0.05
    assert search.best_model_.actuator_.input_order == 2
    assert template.actuator.input_order == 1  # the template is cloned, not changed
    # deterministic: the same data give the same table
    again = InputOrderSearch(template, orders=(1, 2), folds=3).fit(train)
    assert again.cv_table() == search.cv_table()
    # the folds fitted in two processes: the same scores to the last bit
    parallel = InputOrderSearch(template, orders=(1, 2), folds=3, n_jobs=2).fit(train)
    assert parallel.cv_table() == search.cv_table()
    with pytest.raises(ValueError, match="n_jobs must be an integer >= 1, got 0"):
        InputOrderSearch(template, orders=(1, 2), folds=3, n_jobs=0).fit(train)


def test_fit_step_records_the_cv_table_and_fits_the_choice(quadratic_actuator_features, tmp_path, model_config):
    train, test = quadratic_actuator_features
    paths = {}
    for f in train + test:
        paths[f.sim_id] = tmp_path / f"{f.sim_id}.h5"
        write_features(paths[f.sim_id], f)
    config = {**model_config, "actuator_input_order": [2, 1], "input_order_folds": 3}
    metrics = fit_iteration([str(paths[f.sim_id]) for f in train], [str(paths[f.sim_id]) for f in test], config,
                            tmp_path / "model.h5", tmp_path / "metrics.json")
    table = json.loads((tmp_path / "metrics.json").read_text())["input_order_selection"]
    assert table == metrics.input_order_selection
    assert table["chosen"] == 2 and table["candidates"] == [2, 1] and table["folds"] == 3
    assert [row["order"] for row in table["table"]] == [2, 1]
    assert table["table"][0]["score"] == pytest.approx(min(table["table"][0]["cv_gamma_r_dot"],
                                                           table["table"][0]["cv_gamma_xi"]))
    assert load_model(tmp_path / "model.h5").actuator_.input_order == 2
    assert metrics.gamma_r_dot > 0.95  # held out: the quadratic actuator is explained


def test_a_list_needs_the_search(model_config):
    with pytest.raises(ValueError, match=r"model.actuator_input_order = \[2, 3\] lists candidate orders"):
        chained_model_from_config({**model_config, "actuator_input_order": [2, 3]})


@pytest.mark.parametrize("override, message", [
    ({"model": {"actuator_input_order": [2, 2]}},
     "config key 'model.actuator_input_order': [2, 2] has non-unique elements"),
    ({"model": {"actuator_input_order": [3]}}, "config key 'model.actuator_input_order': [3] is too short"),
    ({"model": {"actuator_input_order": [2, 5]}},
     "config key 'model.actuator_input_order.1': 5 is greater than the maximum of 4"),
    ({"model": {"actuator_input_order": [2, 2.5]}}, "config key 'model.actuator_input_order.1': 2.5 is not of type"),
    ({"model": {"actuator_input_order": "auto"}}, "config key 'model.actuator_input_order': 'auto' is not of type"),
    ({"model": {"actuator_input_order": [2, 3], "input_order_folds": 11}},
     "runs.main: config key 'model.input_order_folds' = 11 folds of whole training simulations need at least as "
     "many, but 'sampling.train_simulations' = 10; expected an integer in [2, 10]"),
    ({"model": {"input_order_folds": 1}}, "config key 'model.input_order_folds': 1 is less than the minimum of 2"),
    ({"model": {"estimator": "rls", "actuator_input_order": [1, 2]}},
     "config keys 'model.actuator_input_order' = [1, 2] and 'model.actuator_input_rate' = False need "
     "model.estimator: batch"),
])
def test_bad_candidate_orders_are_named(override, message, swimmer_run):
    with pytest.raises(ConfigError) as err:
        swimmer_run(override)
    assert message in str(err.value)


def test_the_default_searches_orders_and_the_swimmer_keeps_a_fixed_one(swimmer_run):
    model = resolve_runs({})["main"]["model"]
    assert model["actuator_input_order"] == [2, 3, 4] and model["input_order_folds"] == 5
    assert swimmer_run()["model"]["actuator_input_order"] == 1
    assert resolve_runs({"model": {"actuator_input_order": 3}})["main"]["model"]["actuator_input_order"] == 3
