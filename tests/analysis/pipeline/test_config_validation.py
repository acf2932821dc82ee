"""Semantic config validation: every bad input is rejected before any job, naming key, value, range."""

import json
import logging

import pytest
import yaml

from analysis.pipeline.cli import main as analysis_main
from analysis.pipeline.config import ConfigError, load_config_files, resolve_runs


@pytest.mark.parametrize(
    "config, pieces",
    [
        ({"optimisation": {"lambda_percent_per_h": float("nan")}},
         ["'optimisation.lambda_percent_per_h' = nan is not finite", "[0, 100]"]),
        ({"optimisation": {"lambda_percent_per_h": float("inf")}},
         ["'optimisation.lambda_percent_per_h' = inf is not finite", "[0, 100]"]),
        ({"runs": {"hot": {"swimmer": {"gain_rad_per_C": [0.02, float("-inf")]}}}},
         ["'runs.hot.swimmer.gain_rad_per_C.1' = -inf is not finite", "[-1, 1]"]),
        ({"waveform": {"full_ranges": {"T_low": [30, 30]}}},
         ["'waveform.full_ranges.T_low' = [30.0, 30.0] has zero width", "low < high"]),
        ({"waveform": {"initial_box": {"T_low": [30, 30]}}},
         ["'waveform.initial_box.T_low' = [30.0, 30.0] has zero width"]),
        ({"waveform": {"parameterisation": "six", "full_ranges": {"t_heat": [1, 1]}}},
         ["'waveform.full_ranges.t_heat' = [1.0, 1.0] has zero width"]),
        ({"swimmer": {"output_dt_s": 7200}},
         ["'swimmer.output_dt_s' = 7200 s", "model.limit_cycle_order = 10", "21 samples per cycle",
          "waveform.full_ranges.t_cycle", "<= 342.9 s"]),
        ({"features": {"phase": "phaser", "phaser_order": 40}},
         ["'swimmer.output_dt_s' = 120 s", "features.phaser_order = 40", "81 samples per cycle"]),
        ({"waveform": {"parameterisation": "six", "full_ranges": {"t_cool": [0.1, 8], "t_heat": [0.1, 3]}}},
         ["t_cool low + t_heat low", "model.limit_cycle_order"]),
        ({"waveform": {"full_ranges": {"T_low": [20, 50]}}},
         ["'waveform.full_ranges.T_low' = [20.0, 50.0] overlaps 'waveform.full_ranges.T_high' = [45.0, 65.0]",
          "must lie below"]),
        ({"waveform": {"initial_temperature_C": 1000}},
         ["'waveform.initial_temperature_C': 1000 is greater than the maximum of 100", "in [0, 100]"]),
        ({"waveform": {"full_ranges": {"T_high": [45, 5000]}}},
         ["'waveform.full_ranges.T_high.1': 5000 is greater than the maximum of 100", "in [0, 100]"]),
        ({"waveform": {"initial_box": {"T_low": [-5, 30]}}},
         ["'waveform.initial_box.T_low.0': -5 is less than the minimum of 0"]),
        ({"swimmer": {"output_dt_s": 0.001}},
         ["'swimmer.output_dt_s' = 0.001 s", "output points", "at most 200000", ">= 1.584 s"]),
        ({"waveform": {"full_ranges": {"t_cycle": [2, 200]}}, "sampling": {"cycles_per_simulation": 20}},
         ["longest simulation", "sampling.warmup_cycles", "optimisation.verify_cycles", "(0, 1e+07] s"]),
        ({"sampling": {"train_simulations": 10**9}},
         ["'sampling.train_simulations': 1000000000 is greater than the maximum of 1000", "[1, 1000]"]),
        ({"swimmer": {"substeps": 64, "output_dt_s": 10}}, ["'swimmer.substeps' = 64", "pose steps"]),
        ({"fine_check": {"levels": [{"substeps": 8}, {"substep": 16}]}},
         ["runs.main: fine_check.levels.1: swimmer: unknown swimmer setting(s) ['substep']", "'substeps'"]),
        ({"fine_check": {"levels": [{"substeps": 0}]}}, ["fine_check.levels.0", "substeps", "0"]),
        ({"fine_check": {"levels": [{"output_dt_s": 0.001}]}},
         ["runs.main: fine_check.levels.0", "'swimmer.output_dt_s' = 0.001 s", "output points"]),
        ({"fine_check": {"refinement_ratio": 1}}, ["'fine_check.refinement_ratio'", "1"]),
    ],
)
def test_semantic_errors_name_key_value_and_range(config, pieces, swimmer_run):
    with pytest.raises(ConfigError) as info:
        swimmer_run(config)
    message = str(info.value)
    assert "\n" not in message
    for piece in pieces:
        assert piece in message


def test_yaml_numeric_strings_are_explained():
    config = yaml.safe_load("features:\n  cutoff_harmonics: 1.0e2\n")
    assert config["features"]["cutoff_harmonics"] == "1.0e2"  # YAML 1.1
    with pytest.raises(ConfigError, match=r"'features.cutoff_harmonics': '1.0e2' is not of type 'number'; "
                                          r"'1.0e2' is a string in YAML 1.1; write 1.0e\+2; "
                                          r"expected a finite number in \[1, 1000\]"):
        resolve_runs(config)
    assert resolve_runs(yaml.safe_load("features:\n  cutoff_harmonics: 1.0e+2\n"))


def test_shipped_configs_still_resolve():
    assert list(resolve_runs(load_config_files(["config/config.yaml"]))) == ["main"]
    assert resolve_runs(load_config_files(["config/config.yaml", "config/test.yaml"]))
    assert resolve_runs(load_config_files(["config/config.yaml", "config/sweep.example.yaml"]))


@pytest.fixture
def config_files(tmp_path):
    files = {
        "empty": tmp_path / "empty.yaml",
        "missing": tmp_path / "missing.yaml",
        "binary": tmp_path / "binary.yaml",
        "folder": tmp_path / "folder.yaml",
        "invalid": tmp_path / "invalid.yaml",
        "list": tmp_path / "list.yaml",
        "nan": tmp_path / "nan.yaml",
    }
    files["empty"].write_text("")
    files["binary"].write_bytes(b"\x7fELF\x02\x01\x01\x00\x00\xff\xfe")
    files["folder"].mkdir()
    files["invalid"].write_text("sampling: [1,\n")
    files["list"].write_text("- 1\n- 2\n")
    files["nan"].write_text("optimisation:\n  lambda_percent_per_h: .nan\n")
    return files


@pytest.mark.parametrize(
    "which, message",
    [
        ("empty", "config file {path} is empty"),
        ("missing", "config file not found: {path}"),
        ("binary", "config file {path} is binary, not a YAML text file"),
        ("folder", "config file {path} is a folder"),
        ("invalid", "config file {path} is not valid YAML at line 2"),
        ("list", "config file {path} must hold a mapping of config keys, got list"),
        ("nan", "config key 'optimisation.lambda_percent_per_h' = nan is not finite"),
    ],
)
def test_check_config_file_problems_exit_2_on_one_line(config_files, which, message, caplog, capsys):
    path = config_files[which]
    with caplog.at_level(logging.ERROR, logger="analysis"):
        assert analysis_main(["check-config", str(path)]) == 2
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1 and "\n" not in errors[0]
    assert message.format(path=path) in errors[0]
    assert capsys.readouterr().out == ""


def test_check_config_prints_strict_json(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text("seed: 3\n")
    assert analysis_main(["check-config", "config/config.yaml", str(path)]) == 0
    text = capsys.readouterr().out
    runs = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert runs["main"]["seed"] == 3


@pytest.mark.parametrize("override, message", [
    ({"model": {"estimator": "kalman"}}, "config key 'model.estimator': 'kalman' is not one of ['batch', 'rls']"),
    ({"model": {"lambda_rls": 1.5}},
     "config key 'model.lambda_rls': 1.5 is greater than the maximum of 1; expected a finite number in (0, 1]"),
    ({"model": {"lambda_rls": 0}},
     "config key 'model.lambda_rls': 0 is less than or equal to the minimum of 0; expected a finite number in (0, 1]"),
    ({"model": {"lambda_gamma": 1.01}}, "config key 'model.lambda_gamma': 1.01 is greater than the maximum of 1"),
    ({"model": {"initial_covariance": 0}}, "config key 'model.initial_covariance': 0 is less than or equal to the "
                                           "minimum of 0; expected a finite number in (0, 1000000000000.0]"),
    ({"model": {"rebase": "first"}}, "config key 'model.rebase': 'first' is not one of ['exact', 'zeroth', 'none']"),
    ({"sampling": {"stop_at_gamma": 1.5}, "model": {"estimator": "rls"}},
     "config key 'sampling.stop_at_gamma': 1.5 is greater than the maximum of 1; expected null or a finite number"),
    ({"sampling": {"stop_at_gamma": 0.5}},
     "config key 'sampling.stop_at_gamma' = 0.5 gates sampling on the online Gamma of the adaptive models, but "
     "'model.estimator' = 'batch'; expected model.estimator: rls"),
    ({"runs": {"fast": {"model": {"lambda_rls": -0.5}}}}, "config key 'runs.fast.model.lambda_rls': -0.5"),
    ({"model": {"rls_samples_per_cycle": 0}},
     "config key 'model.rls_samples_per_cycle': 0 is less than the minimum of 1; expected null or an integer"),
    ({"model": {"rls_samples_per_cycle": 100_001}},
     "config key 'model.rls_samples_per_cycle': 100001 is greater than the maximum of 100000"),
    ({"model": {"rls_samples_per_cycle": 96.5}}, "config key 'model.rls_samples_per_cycle': 96.5 is not of type"),
    ({"model": {"actuator_input_order": 5}},
     "config key 'model.actuator_input_order': 5 is greater than the maximum of 4"),
    ({"model": {"actuator_input_rate": "yes"}}, "config key 'model.actuator_input_rate': 'yes' is not of type"),
    ({"model": {"estimator": "rls", "actuator_input_order": 3}},
     "runs.main: config keys 'model.actuator_input_order' = 3 and 'model.actuator_input_rate' = False need "
     "model.estimator: batch"),
    ({"model": {"estimator": "rls", "pool_iterations": True}},
     "runs.main: config key 'model.pool_iterations' = True refits on the pooled simulations, but 'model.estimator' "
     "= 'rls' carries one adaptive model across the iterations; expected false with estimator rls"),
    ({"model": {"pool_iterations": "yes"}}, "config key 'model.pool_iterations': 'yes' is not of type"),
    ({"model": {"estimator": "rls", "rls_samples_per_cycle": 24}},
     "runs.main: config key 'model.rls_samples_per_cycle' = 24 would leave phase windows without an update in a "
     "cycle; expected null or an integer in [model.n_windows = 48, 100000]"),
])
def test_adaptive_model_keys_out_of_range_are_named(override, message, swimmer_run):
    with pytest.raises(ConfigError) as err:
        swimmer_run(override)
    assert message in str(err.value)


def test_adaptive_model_keys_have_defaults_and_build_the_rls_models(swimmer_run):
    from analysis.model.adaptive import AdaptiveActuatorModel, AdaptiveLocomotionModel
    from analysis.model.chained import chained_model_from_config

    run = resolve_runs({})["main"]
    assert run["model"]["estimator"] == "batch" and run["sampling"]["stop_at_gamma"] is None
    with pytest.raises(ConfigError, match=r"'model.actuator_input_order' = \[2, 3, 4\] and 'model.actuator_input_rate' "
                                          r"= True need model.estimator: batch"):
        resolve_runs({"model": {"estimator": "rls"}})  # the main job's actuator terms are the batch model's
    run = swimmer_run({"model": {"estimator": "rls", "lambda_rls": 0.7}})
    model = chained_model_from_config(run["model"])
    assert isinstance(model.actuator, AdaptiveActuatorModel) and isinstance(model.locomotion, AdaptiveLocomotionModel)
    assert model.locomotion.lambda_rls == 0.7 and model.actuator.initial_covariance == 100.0


def test_rls_samples_per_cycle_reaches_both_adaptive_models(swimmer_run):
    from analysis.model.chained import chained_model_from_config

    run = swimmer_run({"model": {"estimator": "rls", "rls_samples_per_cycle": 96}})
    model = chained_model_from_config(run["model"])
    assert model.actuator.samples_per_cycle == model.locomotion.samples_per_cycle == 96
    run = swimmer_run({"model": {"estimator": "rls", "rls_samples_per_cycle": None}})
    assert chained_model_from_config(run["model"]).locomotion.samples_per_cycle is None
