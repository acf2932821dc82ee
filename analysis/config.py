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

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import jsonschema
import yaml

from analysis.box import Box
from analysis.job_memory import model_job_memory_gib
from analysis.waveforms import WaveformError, parameter_names
from analysis.windows import check_window_params
from fea.core.errors import SettingsError
from fea.core.resources import ResourceLimits, limits_schema
from fea.core.schedule import BATH_RANGE_C, MAX_DURATION_S, MAX_OUTPUT_POINTS
from fea.core.settings import numeric_string_hint, read_yaml_file
from fea.plants.registry import PLANTS, Plant, get_plant

__all__ = ["ConfigError", "GLOBAL_KEYS", "BATH_RANGE_C", "load_schema", "load_config_files", "validate_config",
           "deep_merge", "resolve_runs", "check_run", "full_box", "initial_box", "StrictValidator"]


GLOBAL_KEYS = ("cache_dir", "active_runs", "runs")
DEFAULT_SCHEMA = Path(__file__).resolve().parent.parent / "workflow" / "schemas" / "config.schema.yaml"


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
        The schema file (default ``workflow/schemas/config.schema.yaml``).
    plants : mapping of str to Plant, optional
        The plant registry (default :data:`fea.plants.registry.PLANTS`).

    Raises
    ------
    ConfigError
        If the file itself defines a plant's section, a ``plant`` enum (a second list of plants) or ``limits``.
    """
    schema = yaml.safe_load(Path(path).read_text())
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


def _resolve(schema: dict, root: dict) -> dict:
    ref = schema.get("$ref")
    if ref and ref.startswith("#/"):
        target = root
        for part in ref[2:].split("/"):
            target = target[part]
        return {**target, **{k: v for k, v in schema.items() if k != "$ref"}}
    return schema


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


def _schema_at(schema: dict, root: dict, path: Sequence[str | int]) -> dict:
    """The sub-schema describing the value at ``path`` ({} when unknown)."""
    sub = _resolve(schema, root)
    for part in path:
        if isinstance(part, int) or (isinstance(part, str) and part.isdigit() and "items" in sub):
            sub = _resolve(sub.get("items", {}), root)
        elif part in sub.get("properties", {}):
            sub = _resolve(sub["properties"][part], root)
        elif isinstance(sub.get("additionalProperties"), dict):
            sub = _resolve(sub["additionalProperties"], root)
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


def _check_boxes(where: str, full: Box, box: Box) -> None:
    """Non-degenerate boxes and ``T_low`` below ``T_high``."""
    for label, b in (("waveform.full_ranges", full), ("waveform.initial_box", box)):
        for name, lo, hi in zip(b.names, b.low, b.high):
            if not hi > lo:
                raise ConfigError(
                    f"{where}: config key '{label}.{name}' = [{float(lo)!r}, {float(hi)!r}] has zero width; "
                    f"expected [low, high] with low < high (every parameter of the parameterisation is searched)"
                )
    ranges = dict(zip(full.names, zip(full.low, full.high)))
    if "T_low" in ranges and "T_high" in ranges:
        (lo_low, lo_high), (hi_low, hi_high) = ranges["T_low"], ranges["T_high"]
        if not lo_high < hi_low:
            raise ConfigError(
                f"{where}: config key 'waveform.full_ranges.T_low' = [{float(lo_low)!r}, {float(lo_high)!r}] "
                f"overlaps 'waveform.full_ranges.T_high' = [{float(hi_low)!r}, {float(hi_high)!r}]; T_low's range "
                f"must lie below T_high's (T_low high < T_high low, both inside {list(BATH_RANGE_C)} C)"
            )


def _shortest_cycle_h(full: Box) -> tuple[float, str]:
    """Shortest cycle of the full ranges, h, and the keys that set it."""
    low = dict(zip(full.names, full.low))
    if "t_cycle" in low:
        return float(low["t_cycle"]), f"waveform.full_ranges.t_cycle low = {float(low['t_cycle']):g} h"
    return (float(low["t_cool"] + low["t_heat"]),
            f"waveform.full_ranges.t_cool low + t_heat low = {float(low['t_cool']):g} + {float(low['t_heat']):g} h")


def _longest_cycle_h(full: Box) -> float:
    high = dict(zip(full.names, full.high))
    return float(high["t_cycle"]) if "t_cycle" in high else float(high["t_cool"] + high["t_heat"])


def _check_grid(where: str, run: dict, full: Box, settings: dict) -> int | None:
    """Output grid fine enough for the Fourier fits and small enough for the schedule bounds.

    Returns
    -------
    int or None
        The output points of the run's longest simulation (None for a plant without ``output_dt_s``).
    """
    plant = run["plant"]
    if "output_dt_s" not in settings:
        return None
    dt = float(settings["output_dt_s"])
    shortest_h, source = _shortest_cycle_h(full)
    orders = [("model.limit_cycle_order", run["model"]["limit_cycle_order"])]
    if run["features"]["phase"] == "phaser":
        orders.append(("features.phaser_order", run["features"]["phaser_order"]))
    key, order = max(orders, key=lambda item: item[1])
    needed = 2 * order + 1
    samples = shortest_h * 3600.0 / dt
    if samples < needed:
        raise ConfigError(
            f"{where}: config key '{plant}.output_dt_s' = {dt:g} s gives {samples:.3g} samples in the shortest cycle "
            f"({source}), but {key} = {order} needs at least 2 * {order} + 1 = {needed} samples per cycle; "
            f"expected {plant}.output_dt_s <= {shortest_h * 3600.0 / needed:.4g} s, or a lower {key}, "
            f"or a longer shortest cycle"
        )
    sampling, optimisation = run["sampling"], run["optimisation"]
    cycles = sampling["warmup_cycles"] + max(sampling["cycles_per_simulation"], optimisation["verify_cycles"])
    duration_s = cycles * _longest_cycle_h(full) * 3600.0
    if duration_s > MAX_DURATION_S:
        raise ConfigError(
            f"{where}: the longest simulation, (sampling.warmup_cycles + max(sampling.cycles_per_simulation, "
            f"optimisation.verify_cycles)) = {cycles} cycles of up to {_longest_cycle_h(full):g} h "
            f"(waveform.full_ranges), lasts {duration_s:.4g} s; the allowed duration is (0, {MAX_DURATION_S:g}] s"
        )
    points = duration_s / dt + 2
    if points > MAX_OUTPUT_POINTS:
        raise ConfigError(
            f"{where}: config key '{plant}.output_dt_s' = {dt:g} s gives about {points:.3g} output points in the "
            f"longest simulation ({duration_s:.4g} s); at most {MAX_OUTPUT_POINTS} are allowed, so "
            f"{plant}.output_dt_s must be >= {duration_s / (MAX_OUTPUT_POINTS - 2):.4g} s"
        )
    if plant == "swimmer":
        from fea.plants.swimmer import MAX_POSE_STEPS

        steps = (points - 1) * settings["substeps"]
        if steps > MAX_POSE_STEPS:
            raise ConfigError(
                f"{where}: config keys 'swimmer.output_dt_s' = {dt:g} s and 'swimmer.substeps' = "
                f"{settings['substeps']} give about {steps:.3g} pose steps in the longest simulation; at most "
                f"{MAX_POSE_STEPS} are allowed"
            )
    return int(math.ceil(points))


def _check_resources(where: str, run: dict, plant: Plant, points: int | None) -> None:
    """The longest simulation's estimated DOFs and peak memory within the run's ``limits``, before any job."""
    if points is None:
        return
    try:
        limits = ResourceLimits.from_mapping(run["limits"])
        plant.check_resources(run[run["plant"]], points, limits)
    except SettingsError as exc:
        raise ConfigError(f"{where}: {run['plant']}: {exc}") from None


def _check_model_jobs(where: str, run: dict, samples_per_cycle: float) -> None:
    """The fit's and the predictions' estimated peak memory within ``limits.max_memory_gib``, before any job."""
    limit = run["limits"]["max_memory_gib"]
    for job, (gib, source) in model_job_memory_gib(run, samples_per_cycle).items():
        if gib > limit:
            raise ConfigError(
                f"{where}: the {job} job would need about {gib:.3g} GiB ({source}); 'limits.max_memory_gib' = "
                f"{limit:g} GiB; expected a smaller budget or model, or a higher limits.max_memory_gib"
            )


def check_run(name: str, run: dict, plants: Mapping[str, Plant] | None = None) -> None:
    """Semantic checks of one validated run config (see the module docstring).

    ``plants`` is the plant registry (default :data:`fea.plants.registry.PLANTS`).

    Raises
    ------
    ConfigError
        Naming the run, the key, the value and the allowed range.
    """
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
    _check_boxes(where, full, box)
    model, sampling = run["model"], run["sampling"]
    try:
        check_window_params("model", model["n_windows"], model["window_width"], model["coefficient_order"],
                            model["alphas"], model["cv_folds"])
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if model["estimator"] == "rls" and (model["actuator_input_order"] != 1 or model["actuator_input_rate"]):
        raise ConfigError(
            f"{where}: config keys 'model.actuator_input_order' = {model['actuator_input_order']!r} and "
            f"'model.actuator_input_rate' = {model['actuator_input_rate']!r} need model.estimator: batch; the "
            f"adaptive (rls) actuator has fixed first-order terms: expected 1 and false with estimator rls"
        )
    if model["estimator"] == "rls" and model["pool_iterations"]:
        raise ConfigError(
            f"{where}: config key 'model.pool_iterations' = True refits on the pooled simulations, but "
            f"'model.estimator' = 'rls' carries one adaptive model across the iterations; expected false with "
            f"estimator rls (or model.estimator: batch)"
        )
    orders = model["actuator_input_order"]
    if isinstance(orders, list):
        from analysis.input_terms import check_candidate_orders

        try:
            check_candidate_orders(orders, "config key 'model.actuator_input_order'")
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        if model["input_order_folds"] > sampling["train_simulations"]:
            raise ConfigError(
                f"{where}: config key 'model.input_order_folds' = {model['input_order_folds']!r} folds of whole "
                f"training simulations need at least as many, but 'sampling.train_simulations' = "
                f"{sampling['train_simulations']}; expected an integer in [2, {sampling['train_simulations']}]"
            )
    spc = model["rls_samples_per_cycle"]
    if model["estimator"] == "rls" and spc is not None and spc < model["n_windows"]:
        raise ConfigError(
            f"{where}: config key 'model.rls_samples_per_cycle' = {spc!r} would leave phase windows without an "
            f"update in a cycle; expected null or an integer in [model.n_windows = {model['n_windows']}, 100000]"
        )
    if sampling["stop_at_gamma"] is not None and model["estimator"] != "rls":
        raise ConfigError(
            f"{where}: config key 'sampling.stop_at_gamma' = {sampling['stop_at_gamma']!r} gates sampling on the "
            f"online Gamma of the adaptive models, but 'model.estimator' = {model['estimator']!r}; expected "
            f"model.estimator: rls (or sampling.stop_at_gamma: null)"
        )
    cycles = sampling["train_simulations"] * sampling["cycles_per_simulation"]
    if model["estimator"] == "batch" and model["cv_folds"] > cycles:
        raise ConfigError(
            f"{where}: model.cv_folds = {model['cv_folds']} needs at least as many training cycles, but sampling "
            f"gives {sampling['train_simulations']} x {sampling['cycles_per_simulation']} = {cycles}"
        )
    try:
        plant = get_plant(run["plant"]) if plants is None else plants[run["plant"]]
        settings = plant.canonical_settings(run[run["plant"]])
    except SettingsError as exc:
        raise ConfigError(f"{where}: {run['plant']}: {exc}") from None
    points = _check_grid(where, run, full, settings)
    _check_resources(where, run, plant, points)
    _check_model_jobs(where, run, _longest_cycle_h(full) * 3600.0 / float(settings["output_dt_s"]))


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
