"""Validated plant settings built from plain mappings (the ``S.yaml`` file).

A plant's settings are a frozen dataclass whose fields carry range metadata::

    drag_ratio: float = bounded(2.0, low=1.0, doc="...")

:func:`settings_from_mapping` rejects unknown keys, wrong types and
out-of-range values with a message that names the key, the value and the
expected range; :func:`settings_to_mapping` gives the canonical mapping (every
key, defaults filled in) that the cache key is computed from;
:func:`settings_schema` gives the JSON Schema of the same fields (types,
bounds, lengths, defaults and docs), from which the workflow's config schema
builds each plant's section (:func:`analysis.pipeline.config.load_schema`).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any

import yaml

from fea.core.errors import SettingsError
from fea.core.paths import read_text_input

__all__ = ["bounded", "settings_from_mapping", "settings_to_mapping", "settings_schema", "load_settings_file",
           "numeric_string_hint", "read_yaml_file"]


def numeric_string_hint(value: Any) -> str:
    """An explanation when ``value`` is a string that reads as a number, else ``""``.

    YAML 1.1 (PyYAML, Snakemake) reads ``1.0e6`` as a string: a float needs a
    dot and a signed exponent (``1.0e+6``).

    Examples
    --------
    >>> numeric_string_hint("1.0e6")
    "; '1.0e6' is a string in YAML 1.1; write 1.0e+6"
    """
    if not isinstance(value, str):
        return ""
    try:
        number = float(value)
    except ValueError:
        return ""
    text = value.strip()
    mantissa, _, exponent = text.lower().partition("e")
    if exponent and exponent[0] not in "+-":
        if "." not in mantissa:
            mantissa += ".0"
        suggestion = f"{mantissa}e+{exponent}"
    elif math.isfinite(number):
        suggestion = repr(number)
    else:
        return f"; {value!r} is a string, and numbers must be finite here"
    return f"; {value!r} is a string in YAML 1.1; write {suggestion}"


def read_yaml_file(path: str | Path, what: str, error: type[ValueError]) -> Any:
    """Read one YAML file; every file problem becomes one ``error`` line naming the path.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for the message ("settings file", "config file").
    error : type
        The ValueError subclass to raise.

    Returns
    -------
    object
        The parsed document (``None`` for an empty file).
    """
    path = Path(path)
    text = read_text_input(path, what, "YAML", error)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{what} {path} is not valid YAML{where}: {problem}") from None
    except RecursionError:
        raise error(f"{what} {path} nests its YAML too deeply to read") from None


def bounded(default: Any, *, low: float | None = None, high: float | None = None,
            low_open: bool = False, length: int | None = None, doc: str = "",
            choices: tuple[str, ...] | None = None) -> Any:
    """A dataclass field with a default, an allowed range (or, for a string, its ``choices``) and a description."""
    meta = {"low": low, "high": high, "low_open": low_open, "length": length, "doc": doc,
            "choices": None if choices is None else tuple(choices)}
    if isinstance(default, (list, tuple)):
        return dataclasses.field(default_factory=lambda: tuple(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _check_number(plant: str, key: str, value: Any, kind: type, meta: dict) -> float | int:
    """The value of one numeric field, checked: its type, finite, inside the field's bounds.

    An ``int`` field takes Python ints only: ``2.0`` (a float, as YAML reads
    ``2.0``) and ``True`` are rejected, not converted. A ``float`` field takes
    ints and floats (not bools) and converts them to float.
    """
    if kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok:
        hint = numeric_string_hint(value)
        if kind is int and isinstance(value, float) and value.is_integer():
            hint = f" (a float; write {int(value)}, without a decimal point)"
        raise SettingsError(
            f"{plant} setting {key!r} must be {'an integer' if kind is int else 'a number'}, got {value!r}{hint}"
        )
    value = kind(value)
    if not math.isfinite(value):
        raise SettingsError(f"{plant} setting {key!r} must be finite, got {value!r}")
    low, high = meta["low"], meta["high"]
    too_low = low is not None and (value <= low if meta["low_open"] else value < low)
    too_high = high is not None and value > high
    if too_low or too_high:
        lo_txt = "-inf" if low is None else f"{low}"
        hi_txt = "inf" if high is None else f"{high}"
        bracket = "(" if meta["low_open"] or low is None else "["
        raise SettingsError(
            f"{plant} setting {key!r} = {value!r} is out of range; expected a value in {bracket}{lo_txt}, {hi_txt}]"
        )
    return value


def settings_from_mapping(cls: type, mapping: dict | None, plant: str) -> Any:
    """Validate ``mapping`` against the settings dataclass ``cls`` and build it.

    Raises
    ------
    SettingsError
        For an unknown key, a wrong type, a wrong length or an out-of-range value.
    """
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, dict):
        raise SettingsError(f"{plant} settings must be a mapping, got {type(mapping).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise SettingsError(f"unknown {plant} setting(s) {unknown}; known settings are {sorted(fields)}")
    hints = typing.get_type_hints(cls)
    values = {}
    for key, value in mapping.items():
        meta, hint = fields[key].metadata, hints[key]
        if typing.get_origin(hint) is tuple:
            kind = typing.get_args(hint)[0]
            if not isinstance(value, (list, tuple)) or len(value) != meta["length"]:
                raise SettingsError(
                    f"{plant} setting {key!r} must be a list of {meta['length']} numbers, got {value!r}"
                )
            values[key] = tuple(_check_number(plant, f"{key}[{i}]", v, kind, meta) for i, v in enumerate(value))
        elif hint in (int, float):
            values[key] = _check_number(plant, key, value, hint, meta)
        elif hint is str:
            if not isinstance(value, str):
                raise SettingsError(f"{plant} setting {key!r} must be a string, got {value!r}")
            choices = meta.get("choices")
            if choices is not None and value not in choices:
                raise SettingsError(f"{plant} setting {key!r} = {value!r}; expected one of {list(choices)}")
            values[key] = value
        else:  # pragma: no cover - guards future field types
            raise TypeError(f"unsupported settings field type {hint!r} for {key!r}")
    return cls(**values)


def settings_to_mapping(settings: Any) -> dict:
    """Canonical plain mapping of a settings dataclass (tuples become lists)."""
    out = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def _plain(bound: float | None) -> float | int | None:
    """A bound as written by hand: ``1`` for ``1.0``, other values unchanged."""
    return int(bound) if isinstance(bound, float) and bound.is_integer() else bound


def _range_text(meta: dict) -> str:
    """``"in (0, 1000000]"`` from a field's bounds ("" when unbounded)."""
    low, high = _plain(meta["low"]), _plain(meta["high"])
    if low is None and high is None:
        return ""
    left = "(" if meta["low_open"] or low is None else "["
    right = "]" if high is not None else ")"
    return f"in {left}{'-inf' if low is None else low}, {'inf' if high is None else high}{right}"


def _number_schema(kind: type, meta: dict) -> dict:
    node: dict = {"type": "integer" if kind is int else "number"}
    if meta["low"] is not None:
        node["exclusiveMinimum" if meta["low_open"] else "minimum"] = _plain(meta["low"])
    if meta["high"] is not None:
        node["maximum"] = _plain(meta["high"])
    return node


def settings_schema(cls: type) -> dict:
    """JSON Schema (draft 2020-12) of the settings dataclass ``cls``: one property per field.

    Each property carries the field's type (``number``, ``integer``, ``string``
    or a fixed-length ``array`` of numbers), its bounds (``minimum`` or
    ``exclusiveMinimum``, ``maximum``; on every item of an array), its default
    (a tuple as a list) and a description: the field's ``doc`` and its range.
    A string field with ``choices`` becomes an ``enum``. Values the dataclass
    checks beyond this (in ``__post_init__``) are checked when the settings
    are built.

    Returns
    -------
    dict
        ``{"type": "object", "additionalProperties": False, "default": {}, "properties": {...}}``.
    """
    hints = typing.get_type_hints(cls)
    properties = {}
    for f in dataclasses.fields(cls):
        meta, hint = f.metadata, hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if typing.get_origin(hint) is tuple:
            kind = typing.get_args(hint)[0]
            node = {"type": "array", "items": _number_schema(kind, meta), "minItems": meta["length"],
                    "maxItems": meta["length"]}
            default = list(default)
            range_text = f"{meta['length']} values, each {_range_text(meta)}".rstrip(", each ")
        elif hint in (int, float):
            node = _number_schema(hint, meta)
            range_text = _range_text(meta)
        elif hint is str:
            node = {"type": "string"}
            range_text = ""
            if meta.get("choices") is not None:
                node["enum"] = list(meta["choices"])
                range_text = "one of " + ", ".join(meta["choices"])
        else:  # pragma: no cover - guards future field types
            raise TypeError(f"unsupported settings field type {hint!r} for {f.name!r}")
        doc = meta.get("doc", "")
        node["description"] = "; ".join(part for part in (doc, range_text) if part)
        node["default"] = default
        properties[f.name] = node
    return {"type": "object", "additionalProperties": False, "default": {}, "properties": properties}


def load_settings_file(path: str | Path) -> dict:
    """Read a YAML settings file into a mapping; an empty file is an empty mapping."""
    path = Path(path)
    data = read_yaml_file(path, "settings file", SettingsError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SettingsError(f"settings file {path} must hold a mapping, got {type(data).__name__}")
    return data
