"""The estimators' and functions' keyword defaults are the schema's: one default per fact.

Each row maps a parameter of a constructor or function to the config key it is set from; a default that
differs from the schema's (the main job's) fails here. ``ActuatorModel.input_order`` is not a row: one
model has one order, while the schema's default is a list of candidates for the cross-validated choice.
"""

import inspect

import pytest

from analysis.features.extract import extract_features
from analysis.model.adaptive import AdaptiveActuatorModel, AdaptiveLocomotionModel
from analysis.model.chained import ChainedModel
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel
from analysis.model.metrics import evaluate_model
from analysis.model.order_selection import InputOrderSearch
from analysis.optimise.slsqp import CycleObjective, optimise_cycle
from analysis.optimise.trust import DataDistance
from analysis.pipeline.config import resolve_runs

WINDOWS = {"n_windows": "model.n_windows", "window_width": "model.window_width",
           "coefficient_order": "model.coefficient_order"}
RIDGE = {**WINDOWS, "alphas": "model.alphas", "cv_folds": "model.cv_folds"}
RLS = {**WINDOWS, "lambda_rls": "model.lambda_rls", "lambda_gamma": "model.lambda_gamma",
       "initial_covariance": "model.initial_covariance", "samples_per_cycle": "model.rls_samples_per_cycle"}
ROWS = [
    (ActuatorModel, {**RIDGE, "input_rate": "model.actuator_input_rate"}),
    (LocomotionModel, RIDGE),
    (AdaptiveActuatorModel, RLS),
    (AdaptiveLocomotionModel, RLS),
    (LimitCycle, {"order": "model.limit_cycle_order"}),
    (ChainedModel, {"steps_per_cycle": "model.steps_per_cycle"}),
    (InputOrderSearch, {"orders": "model.actuator_input_order", "folds": "model.input_order_folds",
                        "n_jobs": "model.order_search_jobs"}),
    (evaluate_model, {"n_bins": "model.phase_bins"}),
    (CycleObjective, {"prediction_cycles": "optimisation.prediction_cycles",
                      "initial_temperature_C": "waveform.initial_temperature_C"}),
    (optimise_cycle, {"random_starts": "optimisation.random_starts", "fd_step": "optimisation.fd_step",
                      "maxiter": "optimisation.maxiter", "ftol": "optimisation.ftol",
                      "workers": "optimisation.parallel_starts"}),
    (DataDistance, {"bandwidth": "optimisation.trust_bandwidth"}),
    (extract_features, {"cutoff_harmonics": "features.cutoff_harmonics", "filter_order": "features.filter_order",
                        "phase": "features.phase", "phaser_order": "features.phaser_order"}),
]


def _config_value(run: dict, dotted: str):
    value = run
    for key in dotted.split("."):
        value = value[key]
    return list(value) if isinstance(value, (list, tuple)) else value


def _default(obj, name: str):
    value = inspect.signature(obj).parameters[name].default
    assert value is not inspect.Parameter.empty, f"{obj.__name__}({name}) has no default"
    return list(value) if isinstance(value, (list, tuple)) else value


@pytest.mark.parametrize("obj, keys", ROWS, ids=[row[0].__name__ for row in ROWS])
def test_keyword_defaults_are_the_schema_defaults(obj, keys):
    run = resolve_runs({})["main"]
    differing = {name: (_default(obj, name), _config_value(run, key)) for name, key in keys.items()
                 if _default(obj, name) != _config_value(run, key)}
    assert differing == {}, f"{obj.__name__}: (its default, the schema's) {differing}"
