import numpy as np
import pytest

from sklearn.base import clone

from analysis.model.chained import ChainedModel, chained_model_from_config, phase_grid
from analysis.features.extract import extract_features
from analysis.model.forms import FreeForm, KinematicForm
from analysis.model.metrics import evaluate_model, one_step_gammas
from analysis.model.io import build, describe, load_model, save_model
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel
from analysis.cycle.waveforms import build_schedule
from analysis.pipeline.config import resolve_runs
from fea.plants.swimmer import simulate_swimmer

PARAMS = np.array([[30.0, 55.0, 5.0, 0.5], [22.0, 60.0, 3.0, 0.1], [35.0, 50.0, 7.0, 1.0]])


def test_phase_grid_matches_the_schedule():
    t, phase, u = phase_grid(PARAMS[None], "symmetric", 50.0, 8)
    schedule = build_schedule(PARAMS, "symmetric", 50.0)
    np.testing.assert_allclose(u[0], schedule.temperature_at(t[0]), atol=1e-12)
    assert t.shape == (1, 3 * 16 + 1)
    np.testing.assert_allclose(t[0, ::16], np.append(schedule.cycle_start_s, schedule.time_s[-1]))
    assert np.all((phase >= 0) & (phase < 2 * np.pi))


def test_batch_equals_single_runs(fitted_model):
    batch = np.stack([PARAMS, PARAMS[::-1]])
    both = fitted_model.simulate(batch, "symmetric", 50.0)
    for b in range(2):
        one = fitted_model.simulate(batch[b], "symmetric", 50.0)
        np.testing.assert_allclose(both.pose[b], one.pose[0], atol=1e-15)


def test_prediction_converges_with_steps(fitted_model):
    values = []
    for steps in (30, 60, 120, 960):
        m = clone(fitted_model).set_params(steps_per_cycle=steps)
        m.__dict__.update({k: v for k, v in fitted_model.__dict__.items() if k.endswith("_")})
        values.append(m.simulate(PARAMS, "symmetric", 50.0).dx_percent[0])
    errors = np.abs(np.array(values[:3]) - values[3])
    assert errors[2] < errors[0] / 8  # at least second order overall
    assert errors[2] < 1e-2 * abs(values[3])


def test_nominal_and_perturbed_displacement(fitted_model, swimmer_dataset):
    nominal = np.tile(swimmer_dataset["box"].centre, (4, 1))
    truth = extract_features(simulate_swimmer(build_schedule(nominal, "symmetric", 50.0),
                                              swimmer_dataset["settings"]), warmup_cycles=1)
    true_dx = truth.dx_percent[1:].mean()
    pred_dx = fitted_model.simulate(nominal, "symmetric", 50.0).dx_percent[0]
    assert true_dx > 0
    assert abs(pred_dx / true_dx - 1) <= 0.05, (pred_dx, true_dx)
    metrics = evaluate_model(fitted_model, swimmer_dataset["test"])
    assert metrics["free_run"]["rel_error"] <= 0.15, metrics["free_run"]
    assert len(metrics["per_phase"]["xi_model"]) == 24
    assert np.nanmean(metrics["per_phase"]["xi_model"]) < np.nanmean(metrics["per_phase"]["xi_baseline"])


def test_saved_model_predicts_bit_for_bit(tmp_path, fitted_model, swimmer_dataset):
    save_model(fitted_model, tmp_path / "model.h5")
    loaded = load_model(tmp_path / "model.h5")
    assert describe(loaded) == describe(fitted_model)
    a = fitted_model.simulate(PARAMS, "symmetric", 50.0)
    b = loaded.simulate(PARAMS, "symmetric", 50.0)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(fitted_model.predict(swimmer_dataset["test_samples"]),
                                  loaded.predict(swimmer_dataset["test_samples"]))
    (tmp_path / "junk.h5").write_bytes(b"junk")
    with pytest.raises(ValueError, match="cannot read model file"):
        load_model(tmp_path / "junk.h5")


def test_bad_model_inputs(swimmer_dataset, swimmer_model_config):
    with pytest.raises(ValueError, match="steps_per_cycle must be an even integer >= 4, got 7"):
        ChainedModel(steps_per_cycle=7).fit(swimmer_dataset["train_samples"])
    with pytest.raises(ValueError, match=r"locomotion model form must be one of \['free', 'kinematic'\], got 'magic'"):
        chained_model_from_config({**swimmer_model_config, "locomotion_form": "magic"})
    with pytest.raises(ValueError, match=r"locomotion model: form must be a LocomotionForm .* got 'free'"):
        ChainedModel(locomotion=LocomotionModel(form="free")).fit(swimmer_dataset["train_samples"])
    with pytest.raises(ValueError, match=r"actuator model: n_windows must be an integer >= 3, got 2"):
        ChainedModel(actuator=ActuatorModel(n_windows=2)).fit(swimmer_dataset["train_samples"])


SWIMMER_MODEL = {"window_width": 2.0, "coefficient_order": 16}  # config/swimmer.yaml's windows


@pytest.fixture
def swimmer_model_config(swimmer_run):
    """The swimmer job's model section (config/swimmer.yaml on the defaults)."""
    return swimmer_run()["model"]


def test_config_builds_the_configured_model(fitted_model, swimmer_dataset, swimmer_model_config):
    model = chained_model_from_config(swimmer_model_config)
    assert describe(model) == describe(ChainedModel(LimitCycle(), ActuatorModel(**SWIMMER_MODEL, input_rate=False),
                                                    LocomotionModel(**SWIMMER_MODEL)))
    assert describe(chained_model_from_config(resolve_runs({})["main"]["model"], input_order=2)) == describe(
        ChainedModel(LimitCycle(), ActuatorModel(input_order=2), LocomotionModel()))  # the defaults are the schema's
    assert describe(model) == describe(build(describe(model)))
    free = chained_model_from_config({**swimmer_model_config, "locomotion_form": "free", "n_windows": 24})
    assert isinstance(free.locomotion.form, FreeForm) and free.get_params()["actuator__n_windows"] == 24
    assert isinstance(model.locomotion.form, KinematicForm)
    # the config's model is the fixture's model: the same fit, bit for bit
    fitted = model.fit(swimmer_dataset["train_samples"])
    np.testing.assert_array_equal(fitted.locomotion_.coef_series_, fitted_model.locomotion_.coef_series_)


def test_clone_and_a_search_over_n_windows(fitted_model, swimmer_dataset):
    copy = clone(fitted_model)
    assert not hasattr(copy, "actuator_") and describe(copy) == describe(fitted_model)
    assert copy.actuator is not fitted_model.actuator  # the parts are cloned too
    train, test = swimmer_dataset["train_samples"], swimmer_dataset["test_samples"]
    scores = {}
    for m in (12, 24, 48):
        model = clone(fitted_model).set_params(actuator__n_windows=m, actuator__coefficient_order=m // 3,
                                               locomotion__n_windows=m, locomotion__coefficient_order=m // 3)
        assert model.fit(train).actuator_.window_coef_.shape[0] == m
        scores[m] = model.score(test)
        assert isinstance(scores[m], float)
        assert scores[m] == one_step_gammas(model, test)["gamma_xi"]
    assert scores[48] == pytest.approx(fitted_model.score(test), abs=0)  # 48 windows, order 16: the default
    assert all(0.99 < s <= 1.0 for s in scores.values()), scores  # measured: 0.99406, 0.99405, 0.99418
    assert len(set(scores.values())) == 3, scores  # each setting is a different fit
