from dataclasses import dataclass

import jsonschema
import pytest

from fea.core.errors import SettingsError
from fea.core.settings import bounded, settings_from_mapping, settings_schema


@dataclass(frozen=True)
class Example:
    mode: str = bounded("fast", doc="how", choices=("fast", "careful"))
    gain: float = bounded(1.0, low=0.0, low_open=True, high=10.0, doc="gain")


def test_string_choices_are_checked_and_become_an_enum():
    assert settings_from_mapping(Example, {"mode": "careful"}, plant="demo").mode == "careful"
    with pytest.raises(SettingsError, match=r"demo setting 'mode' = 'slow'; expected one of \['fast', 'careful'\]"):
        settings_from_mapping(Example, {"mode": "slow"}, plant="demo")
    schema = settings_schema(Example)
    assert schema["properties"]["mode"]["enum"] == ["fast", "careful"]
    assert "one of fast, careful" in schema["properties"]["mode"]["description"]
    jsonschema.validate({"mode": "fast", "gain": 10}, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"mode": "slow"}, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"gain": 0}, schema)  # exclusive minimum


def test_hydrogel_string_settings_are_enums_in_the_config_schema():
    from fea.plants.hydrogel import HydrogelSettings

    props = settings_schema(HydrogelSettings)["properties"]
    assert props["problem"]["enum"] == ["free_block", "substrate_layer", "bilayer"]
    assert props["mixing"]["enum"] == ["pointwise", "projected"] and props["mixing"]["default"] == "projected"
    assert props["volume_viscosity_Pa_s"]["default"] == 1e7
