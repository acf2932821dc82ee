"""Config files merged like ``snakemake --configfile``, and the named runs resolved from them."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Iterable, Mapping

from analysis.pipeline.config.checks import check_run
from analysis.pipeline.config.schema import ConfigError, load_schema, validate_config
from fea.core.settings import read_yaml_file
from fea.plants.registry import PLANTS, Plant

__all__ = ["GLOBAL_KEYS", "load_config_files", "deep_merge", "resolve_runs"]

GLOBAL_KEYS = ("cache_dir", "active_runs", "runs")


def load_config_files(paths: Iterable[str | Path]) -> dict:
    """Read and deep-merge YAML config files left to right, like ``snakemake --configfile``.

    Raises
    ------
    ConfigError
        On one line naming the file: missing, a folder, binary, invalid YAML,
        empty, or not a mapping.
    """
    merged: dict = {}
    for path in paths:
        data = read_yaml_file(path, "config file", ConfigError)
        if data is None:
            raise ConfigError(f"config file {path} is empty; write at least one key, e.g. 'runs: {{main: {{}}}}'")
        if not isinstance(data, dict):
            raise ConfigError(f"config file {path} must hold a mapping of config keys, got {type(data).__name__}")
        merged = deep_merge(merged, data)
    return merged


def deep_merge(base: dict, override: dict) -> dict:
    """Recursively merge ``override`` into a copy of ``base`` (mappings merge, other values replace)."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve_runs(config: dict, schema: dict | None = None,
                 plants: Mapping[str, Plant] | None = None) -> dict[str, dict]:
    """Validate the whole config and return ``{run name: run config}`` for the active runs.

    Each run config is the validated base deep-merged with the run's overrides,
    plus the global keys, validated again. ``schema`` defaults to
    :func:`load_schema` of ``plants``, the plant registry (default
    :data:`fea.plants.registry.PLANTS`).
    """
    schema = load_schema(plants=plants) if schema is None else schema
    full = validate_config(config, schema)
    base = {k: v for k, v in full.items() if k not in GLOBAL_KEYS}
    runs = {}
    for name, override in full["runs"].items():
        override = override or {}
        bad = sorted(set(override) & set(GLOBAL_KEYS))
        if bad:
            raise ConfigError(f"runs.{name} may not override the global key(s) {bad}")
        merged = validate_config(deep_merge(base, override), schema, where=f"runs.{name}")
        if merged["fine_check"]["levels"] is None:  # left to the plant: its finer settings, or none
            registry = PLANTS if plants is None else plants
            merged["fine_check"]["levels"] = [dict(level) for level in registry[merged["plant"]].fine_levels]
        check_run(name, merged, plants)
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
