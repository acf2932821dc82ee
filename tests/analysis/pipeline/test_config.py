from pathlib import Path

import pytest

from analysis.pipeline.config import ConfigError, deep_merge, initial_box, load_config_files, resolve_runs

REPO = Path(__file__).resolve().parents[3]


def test_defaults_fill_every_key():
    runs = resolve_runs({})
    run = runs["main"]
    assert run["plant"] == "crawler"
    assert run["sampling"] == {"train_simulations": 10, "test_simulations": 2, "cycles_per_simulation": 10,
                               "warmup_cycles": 1, "stop_at_gamma": None, "gate_min_cycles": 5}
    assert run["swimmer"]["joint_rate_per_h"] == [4.0, 1.0]
    assert run["crawler"]["element_length_m"] == 1e-4 and run["limits"]["max_dofs"] == 25000
    assert run["cache_dir"] == "cache" and run["run"] == "main"
    box = initial_box(run["waveform"])
    assert box.names == ("T_low", "t_cool", "eta_cool", "T_high", "t_heat", "eta_heat")
    assert (box.low.tolist(), box.high.tolist()) == ([20.0, 2.0, 0.03125, 45.0, 0.5, 0.03125],
                                                     [41.0, 8.0, 1.0, 65.0, 3.0, 1.0])


def test_the_swimmer_job_is_an_overlay(swimmer_run):
    run = swimmer_run()
    assert run["plant"] == "swimmer" and run["waveform"]["parameterisation"] == "symmetric"
    assert initial_box(run["waveform"]).names == ("T_low", "T_high", "t_cycle", "eta_ramp")
    assert {k: run["model"][k] for k in ("window_width", "coefficient_order", "actuator_input_order",
                                         "actuator_input_rate", "pool_iterations")} == {
        "window_width": 2.0, "coefficient_order": 16, "actuator_input_order": 1, "actuator_input_rate": False,
        "pool_iterations": False}
    assert run["optimisation"]["trust_radius"] is None
    assert swimmer_run({"seed": 3})["seed"] == 3


def test_runs_deep_merge_their_overrides():
    runs = resolve_runs({"seed": 3, "runs": {"a": {}, "b": {"sampling": {"train_simulations": 6}}}})
    assert runs["a"]["sampling"]["train_simulations"] == 10
    assert runs["b"]["sampling"]["train_simulations"] == 6
    assert runs["b"]["sampling"]["test_simulations"] == 2 and runs["b"]["seed"] == 3
    assert list(resolve_runs({"runs": {"a": {}, "b": None}, "active_runs": ["b"]})) == ["b"]


@pytest.mark.parametrize(
    "config, message",
    [
        ({"sampling": {"trian_simulations": 3}}, "unknown config key 'sampling.trian_simulations'"),
        ({"colour": "red"}, "unknown config key 'colour'"),
        ({"seed": "x"}, "config key 'seed': 'x' is not of type 'integer'"),
        ({"sampling": {"cycles_per_simulation": 2.5}}, "config key 'sampling.cycles_per_simulation': 2.5 is not of type"),
        ({"waveform": {"initial_box": {"T_low": [10, 30]}}},
         r"initial_box for T_low is \[10.0, 30.0\], outside the full range \[20.0, 41.0\]"),
        ({"waveform": {"parameterisation": "symmetric", "initial_box": {"t_cool": [2, 3]}}},
         r"sets \['t_cool'\], which the symmetric"),
        ({"waveform": {"full_ranges": {"eta_ramp": [0.01, 1]}}},
         r"'waveform.full_ranges.eta_ramp.0': 0.01 is less than the minimum of 0.03125; expected a finite number in "
         r"\[0.03125, 1\]"),
        ({"waveform": {"full_ranges": {"T_low": [41, 20]}}}, "low 41.0 above high 20.0"),
        ({"runs": {"x": {"swimmer": {"drag_ratio": 0.2}}}}, "config key 'runs.x.swimmer.drag_ratio': 0.2 is less"),
        ({"runs": {"x": {"cache_dir": "elsewhere"}}}, r"runs.x may not override the global key\(s\) \['cache_dir'\]"),
        ({"runs": {"bad name": {}}}, "config key 'runs'"),
        ({"active_runs": ["nope"]}, r"'active_runs' names unknown run\(s\) \['nope'\]"),
        ({"runs": {}}, "'runs' is empty"),
    ],
)
def test_bad_configs_name_the_key(config, message):
    with pytest.raises(ConfigError, match=message):
        resolve_runs(config)


def test_deep_merge_does_not_touch_inputs():
    base = {"a": {"b": 1, "c": [1]}}
    out = deep_merge(base, {"a": {"b": 2}})
    assert out == {"a": {"b": 2, "c": [1]}} and base == {"a": {"b": 1, "c": [1]}}


def test_the_fine_check_defaults_to_the_plants_converged_settings():
    from fea.plants.registry import CRAWLER_FINE_LEVELS

    crawler = resolve_runs(load_config_files([REPO / "config/config.yaml"]))["main"]
    assert crawler["fine_check"]["levels"] == list(CRAWLER_FINE_LEVELS)  # null: the plant's own
    swimmer = resolve_runs(load_config_files([REPO / "config/config.yaml", REPO / "config/swimmer.yaml"]))["main"]
    assert swimmer["fine_check"]["levels"] == []  # the analytic swimmer has none
    off = load_config_files([REPO / "config/config.yaml"])
    off["fine_check"] = {"levels": []}
    assert resolve_runs(off)["main"]["fine_check"]["levels"] == []
