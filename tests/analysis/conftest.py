import pytest

from analysis.cycle.box import Box
from analysis.features.extract import extract_features
from analysis.cycle.plan import plan_iteration
from analysis.model.data import PhaseSamples
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer


@pytest.fixture(scope="session")
def swimmer_dataset():
    """The default iteration-0 budget on the default swimmer: 10 x 10 training cycles, 2 test simulations."""
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    plans = plan_iteration(box, parameterisation="symmetric", seed=20261214, iteration=0, n_train=10, n_test=2,
                           cycles=10, warmup_cycles=1, initial_temperature_C=50.0)
    settings = SwimmerSettings()
    feats = [extract_features(simulate_swimmer(p.schedule, settings), sim_id=p.sim_id, warmup_cycles=1)
             for p in plans]
    train = [f for f in feats if f.sim_id.startswith("train")]
    test = [f for f in feats if f.sim_id.startswith("test")]
    return {"box": box, "settings": settings, "train": train, "test": test,
            "train_samples": PhaseSamples.from_features(train), "test_samples": PhaseSamples.from_features(test)}


SWIMMER_MODEL = {"window_width": 2.0, "coefficient_order": 16}
"""The swimmer job's window settings (config/swimmer.yaml), which the estimators' defaults (the crawler's) are not."""


@pytest.fixture(scope="session")
def fitted_model(swimmer_dataset):
    from analysis.model.chained import ChainedModel
    from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel

    return ChainedModel(LimitCycle(), ActuatorModel(**SWIMMER_MODEL, input_rate=False),
                        LocomotionModel(**SWIMMER_MODEL)).fit(swimmer_dataset["train_samples"])
