"""The plant registry drives the config schema: the plant enum and each plant's section."""

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from analysis.pipeline.config import ConfigError, load_schema, resolve_runs
from analysis.pipeline.config.schema import DEFAULT_SCHEMA
from fea.core.settings import bounded
from fea.plants.crawler import CrawlerSettings
from fea.plants.hydrogel import HydrogelSettings
from fea.plants.registry import PLANTS, Plant
from fea.plants.swimmer import SwimmerSettings

# The swimmer's settings with one more field, as a developer would add it to fea/plants/swimmer.py.
WiderSwimmerSettings = dataclasses.make_dataclass(
    "WiderSwimmerSettings",
    [("tail_gain", float, bounded(0.5, low=0.0, high=2.0, doc="a new setting"))],
    bases=(SwimmerSettings,), frozen=True)
WIDER_REGISTRY = {**PLANTS, "swimmer": Plant("swimmer", __name__, "WiderSwimmerSettings", "simulate_swimmer")}


def test_plant_enum_and_sections_come_from_the_registry():
    schema = load_schema()
    props = schema["properties"]
    assert props["plant"]["enum"] == sorted(PLANTS) == ["crawler", "hydrogel", "swimmer"]
    for name, settings in (("swimmer", SwimmerSettings()), ("hydrogel", HydrogelSettings()),
                           ("crawler", CrawlerSettings())):
        section = props[name]
        assert section["additionalProperties"] is False
        assert {k: v["default"] for k, v in section["properties"].items()} == settings.to_mapping()
    swimmer = props["swimmer"]["properties"]
    assert swimmer["output_dt_s"]["exclusiveMinimum"] == 0.0 and swimmer["output_dt_s"]["maximum"] == 1e6
    assert swimmer["joint_rate_per_h"]["items"] == {"type": "number", "minimum": 1e-3, "maximum": 3600}
    assert swimmer["joint_rate_per_h"]["minItems"] == swimmer["joint_rate_per_h"]["maxItems"] == 2
    assert swimmer["substeps"]["type"] == "integer"
    assert props["hydrogel"]["properties"]["problem"] == {
        "type": "string", "enum": ["free_block", "substrate_layer", "bilayer"],
        "description": "the test problem; one of free_block, substrate_layer, bilayer", "default": "free_block"}


def test_a_new_setting_is_rejected_until_the_plant_has_it():
    config = {"swimmer": {"tail_gain": 1.5}}
    with pytest.raises(ConfigError, match=r"unknown config key 'swimmer.tail_gain'"):
        resolve_runs(config)
    wider = load_schema(plants=WIDER_REGISTRY)
    assert wider["properties"]["swimmer"]["properties"]["tail_gain"]["default"] == 0.5
    run = resolve_runs(config, plants=WIDER_REGISTRY)["main"]
    assert run["swimmer"]["tail_gain"] == 1.5
    assert resolve_runs({}, plants=WIDER_REGISTRY)["main"]["swimmer"]["tail_gain"] == 0.5  # the default fills in
    with pytest.raises(ConfigError, match=r"'swimmer.tail_gain': 2.5 is greater than the maximum of 2; "
                                          r"expected a finite number in \[0, 2\]"):
        resolve_runs({"swimmer": {"tail_gain": 2.5}}, plants=WIDER_REGISTRY)


def test_the_schema_file_holds_no_second_list_of_plants(tmp_path):
    raw = yaml.safe_load(DEFAULT_SCHEMA.read_text())
    assert not set(raw["properties"]) & set(PLANTS)
    assert "enum" not in raw["properties"]["plant"]
    raw["properties"]["swimmer"] = {"type": "object"}
    path = tmp_path / "schema.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"defines \['swimmer'\]; the plant enum and the plant sections come from "
                                          r"the plant registry"):
        load_schema(path)


def test_hydrogel_runs_validate_their_section():
    run = resolve_runs({"plant": "hydrogel", "hydrogel": {"problem": "bilayer", "nx": 2}})["main"]
    assert run["hydrogel"]["problem"] == "bilayer" and run["hydrogel"]["ny_active"] == 4
    with pytest.raises(ConfigError, match=r"config key 'hydrogel.nx': 0 is less than the minimum of 1"):
        resolve_runs({"plant": "hydrogel", "hydrogel": {"nx": 0}})
    with pytest.raises(ConfigError, match=r"config key 'hydrogel.problem': 'crawler' is not one of "
                                          r"\['free_block', 'substrate_layer', 'bilayer'\]"):
        resolve_runs({"plant": "hydrogel", "hydrogel": {"problem": "crawler"}})
    with pytest.raises(ConfigError, match=r"'plant': 'fem' is not one of \['crawler', 'hydrogel', 'swimmer'\]"):
        resolve_runs({"plant": "fem"})


def test_schema_command_prints_the_generated_schema():
    out = subprocess.run([sys.executable, "-m", "analysis", "schema"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert yaml.safe_load(out.stdout) == load_schema()


def test_config_readme_documents_every_key_with_its_default():
    """config/README.md has a row for every key of the schema (plant sections and limits included)."""
    readme = (Path(__file__).resolve().parents[3] / "config" / "README.md").read_text()
    schema = load_schema()
    missing = []
    for section, node in schema["properties"].items():
        keys = node.get("properties", {}) if node.get("type") == "object" and section != "runs" else {section: node}
        for key in keys:
            row = re.search(rf"^\| `(?:[\w.]+\.)?{re.escape(key)}` \|", readme, re.M)
            if row is None:
                missing.append(f"{section}.{key}")
    assert missing == [], f"config/README.md lacks rows for {missing} (regenerate its tables from the schema)"
