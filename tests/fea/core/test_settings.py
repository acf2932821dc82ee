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


@dataclass(frozen=True)
class Counted:
    count: int = bounded(3, low=1, high=10, doc="a count")
    gain: float = bounded(1.0, low=0.0, high=10.0, doc="gain")


@pytest.mark.parametrize("value, message", [
    (2.0, r"demo setting 'count' must be an integer, got 2.0 \(a float; write 2, without a decimal point\)"),
    (True, r"demo setting 'count' must be an integer, got True$"),
    (2.5, r"demo setting 'count' must be an integer, got 2.5$"),
    ("2", r"demo setting 'count' must be an integer, got '2'"),
])
def test_an_int_setting_takes_ints_only(value, message):
    with pytest.raises(SettingsError, match=message):
        settings_from_mapping(Counted, {"count": value}, plant="demo")
    assert settings_from_mapping(Counted, {"count": 2}, plant="demo").count == 2


def test_a_float_setting_takes_ints_as_floats_but_not_bools():
    built = settings_from_mapping(Counted, {"gain": 2}, plant="demo")
    assert built.gain == 2.0 and isinstance(built.gain, float)
    with pytest.raises(SettingsError, match=r"demo setting 'gain' must be a number, got False"):
        settings_from_mapping(Counted, {"gain": False}, plant="demo")


@pytest.mark.parametrize("plant, mapping, message", [
    ("hydrogel", {"nx": 16.0}, r"hydrogel setting 'nx' must be an integer, got 16.0"),
    ("crawler", {"elements_per_layer": 1.0}, r"crawler setting 'elements_per_layer' must be an integer, got 1.0"),
    ("crawler", {"contact_points_per_edge": 5.0}, r"crawler setting 'contact_points_per_edge' must be an integer"),
    ("swimmer", {"substeps": 4.0}, r"swimmer setting 'substeps' must be an integer, got 4.0"),
])
def test_plant_int_settings_reject_floats(plant, mapping, message):
    from fea.plants.registry import get_plant

    with pytest.raises(SettingsError, match=message):
        get_plant(plant).canonical_settings(mapping)
