"""Strict integers, a bound on every number, and resource limits: all rejected by resolve_runs, before any job."""

import copy

import pytest
import yaml

import fea.plants.crawler_geometry
import fea.plants.hydrogel
from analysis.cycle import waveforms
from analysis.pipeline.config import ConfigError, load_config_files, load_schema, resolve_runs
from fea.core.resources import DEFAULT_MAX_DOFS, DEFAULT_MAX_MEMORY_GIB, MAX_DOFS_RANGE, MAX_MEMORY_GIB_RANGE


@pytest.mark.parametrize("config, pieces", [
    # each of these passed the schema before and then failed every job (or silently misled the optimiser)
    ({"features": {"cutoff_harmonics": 1e-9}},
     ["'features.cutoff_harmonics': 1e-09 is less than the minimum of 1", "[1, 1000]"]),
    ({"optimisation": {"trust_bandwidth": 1e300}},
     ["'optimisation.trust_bandwidth': 1e+300 is greater than the maximum of 10", "[0.001, 10]"]),
    ({"plant": "crawler", "crawler": {"diffusivity_hot_m2_s": 1e300}},
     ["'crawler.diffusivity_hot_m2_s': 1e+300 is greater than the maximum of 1e-07", "[1e-13, 1e-07]"]),
    ({"optimisation": {"ftol": 1e300}}, ["'optimisation.ftol': 1e+300 is greater than the maximum of 0.01"]),
    ({"optimisation": {"fd_step": 1e-300}}, ["'optimisation.fd_step': 1e-300 is less than the minimum of 1e-08"]),
    ({"model": {"alphas": [1.0, 1e300]}}, ["'model.alphas.1': 1e+300 is greater than the maximum of 1000000000000.0"]),
    ({"waveform": {"full_ranges": {"t_cycle": [2.0, 1.0e6]}}},
     ["'waveform.full_ranges.t_cycle.1': 1000000.0 is greater than the maximum of 200"]),
    ({"waveform": {"parameterisation": "six", "full_ranges": {"t_heat": [0.001, 3.0]}}},
     ["'waveform.full_ranges.t_heat.0': 0.001 is less than the minimum of 0.025"]),
    ({"limits": {"max_memory_gib": 1e6}}, ["'limits.max_memory_gib': 1000000.0 is greater than the maximum of 256"]),
    # integers given as floats: JSON Schema's integer accepts 2.0, the project does not
    ({"sampling": {"train_simulations": 2.0}},
     ["'sampling.train_simulations': 2.0 is not of type 'integer'", "write 2", "expected an integer in [1, 1000]"]),
    ({"optimisation": {"iterations": 2.0}}, ["'optimisation.iterations': 2.0", "expected an integer in [1, 100]"]),
    ({"model": {"n_windows": 8.0}}, ["'model.n_windows': 8.0", "expected an integer in [3, 10000]"]),
    ({"optimisation": {"random_starts": 1.0}}, ["'optimisation.random_starts': 1.0", "expected an integer in [0, 1000]"]),
    ({"seed": 5.0}, ["'seed': 5.0 is not of type 'integer'", "expected an integer in [0, 9007199254740991]"]),
    (yaml.safe_load("seed: 5.0\n"), ["'seed': 5.0 is not of type 'integer'"]),
    ({"model": {"actuator_input_order": [2.0, 3]}}, ["'model.actuator_input_order.0': 2.0 is not of type 'integer'"]),
    ({"limits": {"max_dofs": 3.0e4}}, ["'limits.max_dofs': 30000.0 is not of type 'integer'"]),
    ({"plant": "hydrogel", "hydrogel": {"nx": 16.0}},
     ["'hydrogel.nx': 16.0 is not of type 'integer'", "expected an integer in [1, 4096]"]),
    ({"plant": "crawler", "crawler": {"elements_per_layer": 1.0}},
     ["'crawler.elements_per_layer': 1.0 is not of type 'integer'", "expected an integer in [1, 64]"]),
    ({"runs": {"big": {"sampling": {"test_simulations": 1.0}}}}, ["'runs.big.sampling.test_simulations': 1.0"]),
    ({"sampling": {"warmup_cycles": True}}, ["'sampling.warmup_cycles': True is not of type 'integer'"]),
])
def test_bad_numbers_are_rejected_naming_the_key(config, pieces):
    with pytest.raises(ConfigError) as info:
        resolve_runs(config)
    message = str(info.value)
    assert "\n" not in message
    for piece in pieces:
        assert piece in message, message


@pytest.fixture
def no_meshing(monkeypatch):
    """Any mesh building fails the test: the limits are checked on an estimate from the settings alone."""
    def refuse(*args, **kwargs):
        raise AssertionError("a mesh was built")

    monkeypatch.setattr(fea.plants.crawler_geometry, "block_mesh", refuse)
    monkeypatch.setattr(fea.plants.hydrogel, "layered_rectangle", refuse)


@pytest.mark.parametrize("config, pieces", [
    ({"plant": "crawler", "crawler": {"element_length_m": 1e-9}},
     ["runs.main: crawler: crawler settings 'element_length_m' = 1e-09", "estimated 119,800,044 DOF",
      "over limits.max_dofs = 25,000 and limits.max_memory_gib = 1.5 GiB"]),
    ({"plant": "crawler", "crawler": {"elements_per_layer": 64}},
     ["'elements_per_layer' = 64", "estimated 41,191 DOF", "over limits.max_dofs = 25,000"]),
    ({"plant": "hydrogel", "hydrogel": {"nx": 4096}},
     ["hydrogel settings 'nx' = 4096, 'ny_active' = 4 (problem 'free_block')", "estimated 167,960 DOF",
      "GiB of peak memory per simulation", "limits.max_memory_gib = 1.5 GiB"]),
    ({"plant": "crawler", "crawler": {"elements_per_layer": 64}, "runs": {"main": {"limits": {"max_dofs": 30_000}}}},
     ["estimated 41,191 DOF", "over limits.max_dofs = 30,000"]),
])
def test_huge_meshes_are_rejected_before_any_mesh_is_built(no_meshing, config, pieces):
    with pytest.raises(ConfigError) as info:
        resolve_runs(config)
    message = str(info.value)
    for piece in pieces:
        assert piece in message, message


def test_raised_limits_accept_a_larger_mesh_and_reach_the_run(no_meshing):
    config = {"plant": "crawler", "crawler": {"elements_per_layer": 64}, "limits": {"max_dofs": 60_000}}
    run = resolve_runs(config)["main"]
    assert run["limits"] == {"max_dofs": 60_000, "max_memory_gib": DEFAULT_MAX_MEMORY_GIB}
    with pytest.raises(ConfigError, match=r"GiB of peak memory per simulation .*over limits.max_memory_gib = 0.5"):
        resolve_runs({**config, "limits": {"max_dofs": 60_000, "max_memory_gib": 0.5}})


def test_the_default_meshes_and_shipped_configs_are_accepted():
    for plant in ("crawler", "hydrogel", "swimmer"):
        assert resolve_runs({"plant": plant})["main"]["limits"] == {"max_dofs": DEFAULT_MAX_DOFS,
                                                                    "max_memory_gib": DEFAULT_MAX_MEMORY_GIB}
    for extra in ([], ["config/swimmer.yaml"], ["config/test.yaml"], ["config/test.yaml", "config/test_crawler.yaml"],
                  ["config/test.yaml", "config/test_hydrogel.yaml"], ["config/sweep.example.yaml"]):
        assert resolve_runs(load_config_files(["config/config.yaml", *extra]))


def _unbounded_numbers(node, path=()):
    """Paths of every number or integer node of a schema without both a lower and an upper bound."""
    found = []
    if isinstance(node, dict):
        kinds = node.get("type") if isinstance(node.get("type"), list) else [node.get("type")]
        if {"number", "integer"} & set(kinds):
            low = "minimum" in node or "exclusiveMinimum" in node
            high = "maximum" in node or "exclusiveMaximum" in node
            if not (low and high):
                found.append(".".join(map(str, path)))
        for key, value in node.items():
            found += _unbounded_numbers(value, path + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            found += _unbounded_numbers(value, path + (i,))
    return found


def test_every_number_of_the_schema_has_both_bounds():
    schema = load_schema()
    assert _unbounded_numbers(schema) == []
    # the check sees items, $defs and the generated sections: an unbounded key anywhere fails it
    broken = copy.deepcopy(schema)
    broken["$defs"]["fraction_range"]["items"].pop("maximum")
    broken["properties"]["crawler"]["properties"]["net_density_kg_m3"].pop("minimum")
    broken["properties"]["model"]["properties"]["alphas"]["items"].pop("maximum")
    assert _unbounded_numbers(broken) == ["properties.model.properties.alphas.items",
                                          "properties.crawler.properties.net_density_kg_m3",
                                          "$defs.fraction_range.items"]


def test_the_schema_bounds_agree_with_the_code_that_checks_the_same_values():
    schema = load_schema()
    defs, limits = schema["$defs"], schema["properties"]["limits"]["properties"]
    half, cycle, eta = (defs[k]["items"] for k in ("half_cycle_range", "cycle_range", "fraction_range"))
    assert (half["minimum"], half["maximum"]) == waveforms.HALF_CYCLE_RANGE_H
    assert (cycle["minimum"], cycle["maximum"]) == tuple(2 * h for h in waveforms.HALF_CYCLE_RANGE_H)
    assert (eta["minimum"], eta["maximum"]) == (waveforms.ETA_MIN, 1.0)
    assert (limits["max_dofs"]["minimum"], limits["max_dofs"]["maximum"]) == MAX_DOFS_RANGE
    assert (limits["max_memory_gib"]["minimum"], limits["max_memory_gib"]["maximum"]) == MAX_MEMORY_GIB_RANGE
    assert limits["max_dofs"]["default"] == DEFAULT_MAX_DOFS
    for sub in schema["properties"].values():
        for key, node in sub.get("properties", {}).items():
            if node.get("type") in ("number", "integer"):
                assert node.get("description"), key


def test_the_schema_file_may_not_define_the_limits(tmp_path):
    from analysis.pipeline.config.schema import DEFAULT_SCHEMA

    raw = yaml.safe_load(DEFAULT_SCHEMA.read_text())
    raw["properties"]["limits"] = {"type": "object"}
    path = tmp_path / "schema.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"defines 'limits'; that section comes from fea/core/resources.py"):
        load_schema(path)


def test_simulation_job_passes_the_limits_to_the_simulator(tmp_path, caplog):
    import json
    import logging

    import numpy as np

    from analysis.pipeline.cli import main as analysis_main
    from fea.core.schedule import Schedule

    (tmp_path / "S.yaml").write_text("nx: 4\nny_active: 2\n")  # 106 unknowns
    schedule = Schedule(np.array([0.0, 600.0]), np.array([50.0, 49.0]))
    (tmp_path / "W.json").write_text(json.dumps(schedule.to_json_dict()))
    args = ["simulation-job", "--sim-id", "train01", "--plant", "hydrogel", "--settings", str(tmp_path / "S.yaml"),
            "--schedule", str(tmp_path / "W.json"), "--cache", str(tmp_path / "cache"),
            "--record", str(tmp_path / "R.h5"), "--provenance", str(tmp_path / "R.json"),
            "--features", str(tmp_path / "F.h5")]
    with caplog.at_level(logging.ERROR):
        assert analysis_main([*args, "--max-dofs", "100", "--max-memory-gib", "1.25"]) == 2
    assert "give an estimated 106 DOF" in caplog.text and "over --max-dofs = 100;" in caplog.text
    assert not (tmp_path / "R.h5").exists() and not (tmp_path / "F.h5").exists()
    caplog.clear()
    (tmp_path / "S.yaml").write_text("nx: 64\nny_active: 4\n")  # 2,648 unknowns, 256 elements: 0.27 GiB
    with caplog.at_level(logging.ERROR):
        assert analysis_main([*args, "--max-memory-gib", "0.25"]) == 2
    assert "give an estimated 2,648 DOF and 0.266 GiB" in caplog.text
    assert "over --max-memory-gib = 0.25 GiB;" in caplog.text  # the DOF limit (the default 25,000) holds
