"""The config schema (package data, with the plant sections and the limits added at load time) and its
validation: defaults filled in, exact types, a bound on every number, one line naming the key."""

from __future__ import annotations

import copy
import math
from importlib.resources import files
from pathlib import Path
from typing import Any, Mapping, Sequence

import jsonschema
import yaml

from fea.core.resources import limits_schema
from fea.core.settings import numeric_string_hint
from fea.plants.registry import PLANTS, Plant

__all__ = ["ConfigError", "load_schema", "validate_config", "StrictValidator"]

DEFAULT_SCHEMA = files(__package__) / "config.schema.yaml"
"""The schema file, shipped inside the package."""


class ConfigError(ValueError):
    """The workflow configuration is invalid; the message names the key."""


def load_schema(path: str | Path = DEFAULT_SCHEMA, plants: Mapping[str, Plant] | None = None) -> dict:
    """The config schema: the YAML (or JSON) file plus the plant keys from the plant registry.

    The file describes every key except the plants' and the resource limits':
    this adds the ``plant`` enum (the registry's names), one section per plant,
    generated from its settings dataclass
    (:meth:`fea.plants.registry.Plant.config_section`), so the config always
    agrees with the plants, and the ``limits`` section
    (:func:`fea.core.resources.limits_schema`, with the defaults and ranges of
    :class:`fea.core.resources.ResourceLimits`).

    Parameters
    ----------
    path : str or Path
        The schema file (default ``config.schema.yaml`` beside this module, package data).
    plants : mapping of str to Plant, optional
        The plant registry (default :data:`fea.plants.registry.PLANTS`).

    Raises
    ------
    ConfigError
        If the file itself defines a plant's section, a ``plant`` enum (a second list of plants) or ``limits``.
    """
    schema = yaml.safe_load((path if hasattr(path, "read_text") else Path(path)).read_text())
    plants = PLANTS if plants is None else plants
    properties = schema["properties"]
    written = sorted(set(properties) & set(plants))
    if written or "enum" in properties["plant"]:
        raise ConfigError(f"schema file {path} defines {written or ['plant.enum']}; the plant enum and the plant "
                          f"sections come from the plant registry (fea/plants/registry.py), not from the file")
    if "limits" in properties:
        raise ConfigError(f"schema file {path} defines 'limits'; that section comes from fea/core/resources.py "
                          f"(limits_schema), not from the file")
    properties["plant"]["enum"] = sorted(plants)
    for name, plant in plants.items():
        properties[name] = plant.config_section()
    properties["limits"] = limits_schema()
    return schema


def resolve_ref(schema: dict, root: dict) -> dict:
    """``schema`` with a local ``$ref`` (``#/...``) replaced by its target in ``root``, its own keys on top."""
    ref = schema.get("$ref")
    if ref and ref.startswith("#/"):
        target = root
        for part in ref[2:].split("/"):
            target = target[part]
        return {**resolve_ref(target, root), **{k: v for k, v in schema.items() if k != "$ref"}}
    return schema


def _schema_at(schema: dict, root: dict, path: Sequence[str | int]) -> dict:
    """The sub-schema describing the value at ``path`` ({} when unknown)."""
    sub = resolve_ref(schema, root)
    for part in path:
        if isinstance(part, int) or (isinstance(part, str) and part.isdigit() and "items" in sub):
            sub = resolve_ref(sub.get("items", {}), root)
        elif part in sub.get("properties", {}):
            sub = resolve_ref(sub["properties"][part], root)
        elif isinstance(sub.get("additionalProperties"), dict):
            sub = resolve_ref(sub["additionalProperties"], root)
        else:
            return {}
    return sub


def _allowed(sub: dict) -> str:
    """The allowed values of a schema node, e.g. ``"a number in [0, 100]"`` ("" when nothing is said)."""
    kind = sub.get("type")
    if "enum" in sub:
        return f"one of {sub['enum']}"
    nullable = isinstance(kind, list) and "null" in kind and len(kind) == 2
    if nullable:
        kind = next(k for k in kind if k != "null")
    if kind not in ("number", "integer"):
        return "" if kind is None else f"a value of type {kind}"
    noun = "an integer" if kind == "integer" else "a finite number"
    if nullable:
        noun = f"null or {noun}"
    low, high = sub.get("exclusiveMinimum", sub.get("minimum")), sub.get("exclusiveMaximum", sub.get("maximum"))
    if low is None and high is None:
        return noun
    left = "(" if low is None or "exclusiveMinimum" in sub else "["
    right = ")" if high is None or "exclusiveMaximum" in sub else "]"
    text = f"{noun} in {left}{'-inf' if low is None else low}, {'inf' if high is None else high}{right}"
    if "multipleOf" in sub:
        text += f", a multiple of {sub['multipleOf']}"
    return text


def _check_finite(data: Any, schema: dict, where: str, path: tuple = ()) -> None:
    """Reject NaN and infinities anywhere in ``data``, naming the key and its allowed range."""
    if isinstance(data, dict):
        for key, value in data.items():
            _check_finite(value, schema, where, path + (key,))
    elif isinstance(data, (list, tuple)):
        for i, value in enumerate(data):
            _check_finite(value, schema, where, path + (i,))
    elif isinstance(data, float) and not math.isfinite(data):
        # a run's overrides (runs.<name>.<key>...) follow the schema of the base keys
        lookup = path[2:] if len(path) > 2 and path[0] == "runs" else path
        allowed = _allowed(_schema_at(schema, schema, lookup)) or "a finite number"
        raise ConfigError(f"config key {_dotted(where, path)!r} = {data!r} is not finite; expected {allowed}")


def _fill_defaults(data: Any, schema: dict, root: dict) -> None:
    schema = resolve_ref(schema, root)
    if not isinstance(data, dict):
        return
    for key, sub in schema.get("properties", {}).items():
        if key not in data and "default" in sub:
            data[key] = copy.deepcopy(sub["default"])
        if key in data:
            _fill_defaults(data[key], sub, root)


def _dotted(prefix: str, path) -> str:
    parts = [prefix] if prefix else []
    parts += [str(p) for p in path]
    return ".".join(parts) if parts else "<top level>"


def _is_strict_integer(checker: Any, instance: Any) -> bool:
    """JSON Schema's ``integer``, but only Python ints: ``2.0`` is a float here, not an integer (bools neither)."""
    return isinstance(instance, int) and not isinstance(instance, bool)


StrictValidator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("integer", _is_strict_integer),
)
"""Draft 2020-12 validation whose ``integer`` rejects floats such as ``2.0`` (the draft itself accepts them)."""


def validate_config(config: dict, schema: dict, where: str = "") -> dict:
    """Fill defaults and validate ``config``; return a new dict.

    Validation uses :data:`StrictValidator`: a key of type ``integer`` must
    hold an integer (``2``), not a float with an integral value (``2.0``,
    which draft 2020-12 would accept and the code downstream would not).

    Raises
    ------
    ConfigError
        Naming the first offending key (dotted path), its value and what was expected.
    """
    if not isinstance(config, dict):
        raise ConfigError(f"config {where or ''} must be a mapping, got {type(config).__name__}")
    data = copy.deepcopy(config)
    _check_finite(data, schema, where)
    _fill_defaults(data, schema, schema)
    validator = StrictValidator(schema)
    errors = sorted(validator.iter_errors(data), key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if errors:
        err = errors[0]
        if err.validator == "additionalProperties":
            allowed = set(err.schema.get("properties", {}))
            unknown = sorted(map(str, set(err.instance) - allowed))
            keys = ", ".join(repr(_dotted(where, list(err.absolute_path) + [k])) for k in unknown)
            raise ConfigError(f"unknown config key {keys}; allowed here: {sorted(allowed)}")
        message = err.message
        if err.validator == "type":
            message += numeric_string_hint(err.instance)
            if isinstance(err.instance, float) and err.instance.is_integer() and "integer" in err.validator_value:
                message += f" (a float; write {int(err.instance)}, without a decimal point)"
        allowed = _allowed(_schema_at(schema, schema, list(err.absolute_path)))
        if allowed and err.validator in ("type", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum",
                                         "multipleOf"):
            message += f"; expected {allowed}"
        raise ConfigError(f"config key {_dotted(where, err.absolute_path)!r}: {message}")
    return data


