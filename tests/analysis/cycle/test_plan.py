import numpy as np
import pytest

from analysis.cycle.box import Box
from analysis.cycle.plan import plan_iteration, schedule_from_samples, simulation_ids, write_plan
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES, WaveformError

BOX = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
KW = dict(parameterisation="symmetric", seed=5, iteration=0, cycles=4, warmup_cycles=1,
          initial_temperature_C=50.0)


def test_ids():
    assert simulation_ids(2, 1) == ["train00", "train01", "test00"]


def test_plan_is_seeded_and_stable_under_more_tests():
    a = plan_iteration(BOX, n_train=3, n_test=1, **KW)
    b = plan_iteration(BOX, n_train=3, n_test=4, **KW)
    c = plan_iteration(BOX, n_train=3, n_test=1, **{**KW, "iteration": 1})
    for pa, pb in zip(a[:3], b[:3]):
        np.testing.assert_array_equal(pa.params, pb.params)
    assert not np.allclose(a[0].params[1:], c[0].params[1:])
    assert not np.allclose(a[0].params[1:], a[1].params[1:])
    for p in a:
        assert p.params.shape == (5, 4)
        np.testing.assert_allclose(p.params[0], BOX.centre)  # warm-up at the centre
        assert BOX.contains(p.params).all()


def test_samples_file_rebuilds_the_same_schedules(tmp_path):
    import json

    plans = plan_iteration(BOX, n_train=2, n_test=1, **KW)
    write_plan(plans, BOX, tmp_path / "samples.json", parameterisation="symmetric", initial_temperature_C=50.0)
    doc = json.loads((tmp_path / "samples.json").read_text())
    for p in plans:
        s = schedule_from_samples(doc, p.sim_id)
        np.testing.assert_array_equal(s.time_s, p.schedule.time_s)
        np.testing.assert_array_equal(s.temperature_C, p.schedule.temperature_C)
    import pytest

    with pytest.raises(WaveformError, match="simulation 'train07' is not in the samples"):
        schedule_from_samples(doc, "train07")


@pytest.mark.parametrize("doc, message", [
    ([1, 2], "holds a JSON object, got list"),
    ({"simulations": []}, "not a samples file: key(s) ['parameterisation', 'initial_temperature_C'] missing"),
    ({"simulations": {"train00": 1}, "parameterisation": "six", "initial_temperature_C": 50},
     "'simulations' must be a list of objects"),
    ({"simulations": [{"id": "train00", "cycle_params": [["30"]]}], "parameterisation": "symmetric",
      "initial_temperature_C": 50}, "simulation 'train00': 'cycle_params' must be a non-empty list"),
    ({"simulations": [{"id": "train00", "cycle_params": [[30, 55, 5, 0.5]]}], "parameterisation": "symmetric",
      "initial_temperature_C": 1000.0}, "simulation 'train00': initial temperature 1000.0 degC is outside the liquid bath"),
])
def test_a_malformed_samples_document_is_named_with_its_source(doc, message):
    with pytest.raises(WaveformError) as info:
        schedule_from_samples(doc, "train00", source="my/samples.json")
    assert str(info.value).startswith("my/samples.json: ") and message in str(info.value)
