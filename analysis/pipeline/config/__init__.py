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

Semantic checks (:func:`check_run`), each naming the key, the value and the
allowed range: every number finite; every box of the parameterisation wider
than zero; ``T_low``'s full range below ``T_high``'s (both inside the liquid
bath, 0-100 C, as the schema says); an output grid with at least
``2 K + 1`` samples in the shortest cycle for every Fourier order ``K`` fitted
per cycle (``model.limit_cycle_order``, and ``features.phaser_order`` with
``phase: phaser``); simulations inside the schedule bounds of
:mod:`fea.core.schedule` (duration, output points); and the longest
simulation's mesh unknowns and peak memory, estimated from the plant settings
alone (:meth:`fea.plants.registry.Plant.check_resources`), within the run's
``limits`` (:class:`fea.core.resources.ResourceLimits`). A string that reads
as a number is explained: YAML 1.1 reads ``1.0e6`` as a string; an integer key
rejects a float such as ``2.0`` (:data:`StrictValidator`).
"""

from analysis.pipeline.config.checks import check_run, full_box, initial_box
from analysis.pipeline.config.runs import GLOBAL_KEYS, deep_merge, load_config_files, resolve_runs
from analysis.pipeline.config.schema import ConfigError, StrictValidator, load_schema, validate_config
from fea.core.schedule import BATH_RANGE_C

__all__ = ["ConfigError", "GLOBAL_KEYS", "BATH_RANGE_C", "load_schema", "load_config_files", "validate_config",
           "deep_merge", "resolve_runs", "check_run", "full_box", "initial_box", "StrictValidator"]


