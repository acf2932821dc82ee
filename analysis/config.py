"""Workflow configuration: schema validation with defaults, and named runs.

The Snakefile calls :func:`resolve_runs` before any rule is defined, so a bad
config fails before any job starts, with a message naming the key.

Named runs: ``runs: {name: overrides}``. A run's config is the base config
(every key except the global ones, :data:`GLOBAL_KEYS`) deep-merged with its
overrides, then validated again and checked semantically (boxes inside the
full ranges, plant settings in range). ``active_runs`` selects runs by name;
empty means all. Because ``snakemake --configfile sweep.yaml`` deep-merges the
sweep into ``config/config.yaml``, a sweep file adds runs to ``runs:`` and
lists them in ``active_runs`` when the base run should not execute.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from analysis.box import Box
from analysis.models import ActuatorModel
from analysis.waveforms import WaveformError, parameter_names
from fea.core.errors import SettingsError
from fea.plants.registry import get_plant

__all__ = ["ConfigError", "GLOBAL_KEYS", "load_schema", "validate_config", "deep_merge", "resolve_runs",
           "full_box", "initial_box"]

GLOBAL_KEYS = ("cache_dir", "active_runs", "runs")
DEFAULT_SCHEMA = Path(__file__).resolve().parent.parent / "workflow" / "schemas" / "config.schema.yaml"


class ConfigError(ValueError):
    """The workflow configuration is invalid; the message names the key."""


def load_schema(path: str | Path = DEFAULT_SCHEMA) -> dict:
    """Read the YAML (or JSON) schema file."""
    return yaml.safe_load(Path(path).read_text())


def _resolve(schema: dict, root: dict) -> dict:
    ref = schema.get("$ref")
    if ref and ref.startswith("#/"):
        target = root
        for part in ref[2:].split("/"):
            target = target[part]
        return {**target, **{k: v for k, v in schema.items() if k != "$ref"}}
    return schema


def _fill_defaults(data: Any, schema: dict, root: dict) -> None:
    schema = _resolve(schema, root)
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


def validate_config(config: dict, schema: dict, where: str = "") -> dict:
    """Fill defaults and validate ``config``; return a new dict.

    Raises
    ------
    ConfigError
        Naming the first offending key (dotted path) and what was expected.
    """
    if not isinstance(config, dict):
        raise ConfigError(f"config {where or ''} must be a mapping, got {type(config).__name__}")
    data = copy.deepcopy(config)
    _fill_defaults(data, schema, schema)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(data), key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if errors:
        err = errors[0]
        if err.validator == "additionalProperties":
            allowed = set(err.schema.get("properties", {}))
            unknown = sorted(set(err.instance) - allowed)
            keys = ", ".join(repr(_dotted(where, list(err.absolute_path) + [k])) for k in unknown)
            raise ConfigError(f"unknown config key {keys}; allowed here: {sorted(allowed)}")
        raise ConfigError(f"config key {_dotted(where, err.absolute_path)!r}: {err.message}")
    return data


def deep_merge(base: dict, override: dict) -> dict:
    """Recursively merge ``override`` into a copy of ``base`` (mappings merge, other values replace)."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def full_box(waveform: dict) -> Box:
    """The full-range box of a ``waveform`` config section's parameterisation."""
    wf = waveform
    return Box.from_mapping(wf["full_ranges"], wf["parameterisation"])


def initial_box(waveform: dict) -> Box:
    """The iteration-0 box of a ``waveform`` section: ``initial_box`` entries, full ranges elsewhere."""
    wf = waveform
    ranges = {**wf["full_ranges"], **wf["initial_box"]}
    return Box.from_mapping(ranges, wf["parameterisation"])


def _check_run(name: str, run: dict) -> None:
    where = f"runs.{name}"
    wf = run["waveform"]
    try:
        full = full_box(wf)
    except WaveformError as exc:
        raise ConfigError(f"{where}: waveform.full_ranges: {exc}") from None
    try:
        box = initial_box(wf)
    except WaveformError as exc:
        raise ConfigError(f"{where}: waveform.initial_box: {exc}") from None
    names = parameter_names(wf["parameterisation"])
    extra = sorted(set(wf["initial_box"]) - set(names))
    if extra:
        raise ConfigError(
            f"{where}: waveform.initial_box sets {extra}, which the {wf['parameterisation']} "
            f"parameterisation does not use (it uses {list(names)})"
        )
    try:
        box.check_inside(full, what="waveform.initial_box")
    except WaveformError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    model, sampling = run["model"], run["sampling"]
    try:
        ActuatorModel(**{k: v for k, v in model.items()
                         if k in ("n_windows", "window_width", "coefficient_order", "alphas", "cv_folds")})._check_params()
    except ValueError as exc:
        raise ConfigError(f"{where}: model: {exc}") from None
    cycles = sampling["train_simulations"] * sampling["cycles_per_simulation"]
    if model["cv_folds"] > cycles:
        raise ConfigError(
            f"{where}: model.cv_folds = {model['cv_folds']} needs at least as many training cycles, but sampling "
            f"gives {sampling['train_simulations']} x {sampling['cycles_per_simulation']} = {cycles}"
        )
    try:
        get_plant(run["plant"]).canonical_settings(run[run["plant"]])
    except SettingsError as exc:
        raise ConfigError(f"{where}: {run['plant']}: {exc}") from None


def resolve_runs(config: dict, schema: dict | None = None) -> dict[str, dict]:
    """Validate the whole config and return ``{run name: run config}`` for the active runs.

    Each run config is the validated base deep-merged with the run's overrides,
    plus the global keys, validated again.
    """
    schema = load_schema() if schema is None else schema
    full = validate_config(config, schema)
    base = {k: v for k, v in full.items() if k not in GLOBAL_KEYS}
    runs = {}
    for name, override in full["runs"].items():
        override = override or {}
        bad = sorted(set(override) & set(GLOBAL_KEYS))
        if bad:
            raise ConfigError(f"runs.{name} may not override the global key(s) {bad}")
        merged = validate_config(deep_merge(base, override), schema, where=f"runs.{name}")
        _check_run(name, merged)
        merged["cache_dir"] = full["cache_dir"]
        merged["run"] = name
        runs[name] = merged
    if not runs:
        raise ConfigError("config key 'runs' is empty; define at least one run, e.g. runs: {main: {}}")
    active = full["active_runs"] or list(runs)
    missing = [r for r in active if r not in runs]
    if missing:
        raise ConfigError(f"config key 'active_runs' names unknown run(s) {missing}; runs are {sorted(runs)}")
    return {name: runs[name] for name in active}
