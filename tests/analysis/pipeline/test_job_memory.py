"""The model jobs' memory estimates: they bound a measured fit and prediction, and refuse an oversized config."""

import copy
import tracemalloc

import numpy as np
import pytest

from analysis.pipeline.config import ConfigError, full_box, load_config_files, resolve_runs
from analysis.pipeline.config.checks import _longest_cycle_h
from analysis.features.extract import write_features
from analysis.pipeline.config.memory import BASE_GIB, model_job_memory_gib
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective
from analysis.pipeline.steps.fit import fit_iteration

GIB = 1024.0 ** 3
SWIMMER = ["config/config.yaml", "config/swimmer.yaml"]


def _run(overrides: dict | None = None) -> dict:
    config = load_config_files(SWIMMER)
    for section, values in (overrides or {}).items():
        config.setdefault(section, {}).update(values)
    return resolve_runs(config)["main"]


def _peak(call) -> float:
    """Traced peak of ``call()``, bytes (a first call warms imports and caches)."""
    call()
    tracemalloc.start()
    try:
        call()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_fit_estimate_bounds_a_measured_fit(swimmer_dataset, tmp_path):
    """The swimmer's iteration-0 budget (10 + 2 simulations of 11 cycles): measured fit under the estimate."""
    run = _run()
    paths = {}
    for f in swimmer_dataset["train"] + swimmer_dataset["test"]:
        paths[f.sim_id] = str(tmp_path / f"{f.sim_id}.h5")
        write_features(paths[f.sim_id], f)
    train = [p for s, p in paths.items() if s.startswith("train")]
    test = [p for s, p in paths.items() if s.startswith("test")]
    measured = _peak(lambda: fit_iteration(train, test, run["model"], tmp_path / "m.h5", tmp_path / "m.json"))
    samples = sum(len(f.time_s) for f in swimmer_dataset["train"] + swimmer_dataset["test"])
    per_cycle = samples / (12 * 11)  # the estimate takes the longest cycle instead: an upper bound
    estimate = (model_job_memory_gib(run, per_cycle)["fit"][0] - BASE_GIB) * GIB
    assert measured <= estimate <= 3 * measured, (measured, estimate)


def test_the_prediction_estimate_bounds_a_measured_optimiser_call(fitted_model):
    """Nine candidates (symmetric: the point and a central difference per parameter) of 4 x 1200 steps."""
    run = _run({"model": {"steps_per_cycle": 1200}})
    model = copy.deepcopy(fitted_model).set_params(steps_per_cycle=1200)  # the fixture is shared: leave it as it is
    objective = CycleObjective(model, Objective(0.05, "symmetric"), prediction_cycles=4,
                               initial_temperature_C=50.0)
    candidates = np.tile([30.5, 55.0, 5.0, 0.5], (9, 1))
    measured = _peak(lambda: objective(candidates))
    estimate = (model_job_memory_gib(run, 150.0)["prediction"][0] - BASE_GIB) * GIB
    assert measured <= estimate <= 2 * measured, (measured, estimate)


@pytest.mark.parametrize("overrides, job", [
    ({"sampling": {"train_simulations": 100, "cycles_per_simulation": 100}}, "fit"),
    ({"model": {"steps_per_cycle": 100000}, "optimisation": {"prediction_cycles": 100}}, "prediction"),
])
def test_a_config_too_large_for_the_model_jobs_is_refused_unless_the_limit_allows(overrides, job):
    with pytest.raises(ConfigError) as err:
        _run(overrides)
    message = str(err.value)
    assert f"the {job} job would need about" in message and "'limits.max_memory_gib' = 1.5 GiB" in message
    gib = float(message.split("would need about ")[1].split(" GiB")[0])
    run = _run({**overrides, "limits": {"max_memory_gib": min(256.0, 2 * gib)}})
    points = _longest_cycle_h(full_box(run["waveform"])) * 3600.0 / run["swimmer"]["output_dt_s"]
    assert model_job_memory_gib(run, points)[job][0] == pytest.approx(gib, rel=1e-2)


def test_the_main_jobs_fit_within_the_default_limit():
    for files in (["config/config.yaml"], SWIMMER):
        run = resolve_runs(load_config_files(files))["main"]
        dt = run[run["plant"]]["output_dt_s"]
        estimates = model_job_memory_gib(run, _longest_cycle_h(full_box(run["waveform"])) * 3600.0 / dt)
        assert all(gib < run["limits"]["max_memory_gib"] / 2 for gib, _ in estimates.values()), estimates
