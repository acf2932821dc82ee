"""Hypothesis strategies and checks for fuzzing the inputs: configs, schedules and plant settings.

Used by ``tests/property/test_fuzz_inputs.py``: with profile ``ci`` (few examples) in the test suite,
with profile ``benchmark`` (1,000+ examples per strategy) when ``python -m benchmarks.tools.fuzz_inputs``
runs those tests.

Every generated input must either be accepted and then run (a cheap dry run:
the schedules of an iteration plan, their output grids and a short swimmer
simulation; the FE hydrogel plant is only validated, never run), or be rejected
with a :class:`ConfigError`, :class:`SettingsError`, :class:`ScheduleError` or
:class:`WaveformError` whose message names a key. Any other exception is a bug.
"""

from __future__ import annotations

import copy
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from analysis.pipeline.config import ConfigError, full_box, initial_box, load_schema, resolve_runs
from analysis.cycle.plan import plan_iteration
from analysis.cycle.waveforms import WaveformError, build_schedule
from fea.core.errors import ScheduleError, SettingsError
from fea.core.schedule import Schedule, load_schedule
from fea.plants.hydrogel import HydrogelSettings
from fea.plants.registry import PLANTS, get_plant
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer

__all__ = ["EXPECTED", "CONFIG_LEAVES", "value_for", "schema_config_inputs", "config_inputs", "schedule_inputs", "swimmer_settings_inputs", "hydrogel_settings_inputs",
           "schedule_file_inputs", "check_config", "check_schedule", "check_swimmer_settings", "check_hydrogel_settings",
           "check_schedule_file", "CASES"]

settings.register_profile("ci", max_examples=100, deadline=None, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
# ``python -m benchmarks.tools.fuzz_inputs --examples N`` runs these tests with this profile and sets
# GELCRAWL_FUZZ_EXAMPLES to N
settings.register_profile("benchmark", max_examples=int(os.environ.get("GELCRAWL_FUZZ_EXAMPLES", "1000")),
                          deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

EXPECTED = (ConfigError, SettingsError, ScheduleError, WaveformError)
"""The exceptions a rejected input may raise (all ValueError subclasses)."""


def _schema_keys(node: dict, root: dict, out: set[str]) -> set[str]:
    ref = node.get("$ref")
    if ref:
        target = root
        for part in ref[2:].split("/"):
            target = target[part]
        node = {**target, **node}
    for key, sub in node.get("properties", {}).items():
        out.add(key)
        _schema_keys(sub, root, out)
    return out


_SCHEMA = load_schema()
CONFIG_KEYS = _schema_keys(_SCHEMA, _SCHEMA, set()) | {"runs", "active_runs"}
SCHEDULE_KEYS = {"time_s", "temperature_C", "cycle_start_s", "cycle_params", "param_names", "output_dt_s",
                 "schedule"}
SWIMMER_KEYS = set(SwimmerSettings().to_mapping())
HYDROGEL_KEYS = set(HydrogelSettings().to_mapping())


def names_a_key(message: str, keys: set[str]) -> bool:
    """Whether ``message`` names one of ``keys`` (as a whole word or a dotted/indexed part)."""
    return any(key in message for key in keys)


# --- values ------------------------------------------------------------------------------------

_special_floats = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300, -1e300, 5e-324, 1e-12])
_numeric_strings = st.sampled_from(["1.0e6", "1e6", "30", "2.5", "nan", ".inf", "abc", "", "1,5"])
_junk = st.one_of(st.none(), st.booleans(), _numeric_strings, st.just([]), st.just({}), st.just([1, 2, 3]))


def _one_in(n: int) -> st.SearchStrategy:
    """True about once in ``n`` draws (a wide integer range, so hypothesis does not exhaust it)."""
    return st.integers(0, 2**20).map(lambda i: (i + 7) * 2654435761 % 2**32 % n == 0)


_bad = st.one_of(_special_floats, _numeric_strings, _junk, st.floats(allow_nan=True, allow_infinity=True),
                st.integers(-10**6, 10**6))


def weird(valid: st.SearchStrategy, bad_one_in: int = 30) -> st.SearchStrategy:
    """``valid`` values, and one in ``bad_one_in`` a special float, a numeric string or junk."""
    return _one_in(bad_one_in).flatmap(lambda bad: _bad if bad else valid)


def _pair(low: float, high: float) -> st.SearchStrategy:
    """Ranges [a, b] in [low, high], and one in 8 reversed, degenerate, out of range or malformed."""
    span = high - low
    inside = st.floats(low, high, allow_nan=False)
    around = st.floats(low - 0.3 * span, high + 0.3 * span, allow_nan=False)
    ordered = st.tuples(inside, inside).filter(lambda ab: ab[0] != ab[1]).map(lambda ab: [min(ab), max(ab)])
    bad = st.one_of(st.tuples(around, around).map(list), around.map(lambda a: [a, a]),
                    st.lists(weird(around, 2), min_size=0, max_size=3), _junk)
    return _one_in(8).flatmap(lambda is_bad: bad if is_bad else ordered)


RANGES = {
    "T_low": (0.0, 44.0), "T_high": (45.0, 100.0), "t_cycle": (1.5, 12.0), "t_cool": (1.0, 8.0),
    "t_heat": (0.5, 4.0), "eta_ramp": (1 / 32, 1.0), "eta_cool": (1 / 32, 1.0), "eta_heat": (1 / 32, 1.0),
}
PARAMS = {"symmetric": ("T_low", "T_high", "t_cycle", "eta_ramp"),
          "six": ("T_low", "t_cool", "eta_cool", "T_high", "t_heat", "eta_heat")}


# --- values from a schema node ---------------------------------------------------------------------

def _number(node: dict, integer: bool) -> st.SearchStrategy:
    low = node.get("minimum", node.get("exclusiveMinimum"))
    high = node.get("maximum", node.get("exclusiveMaximum"))
    if integer:
        low = -10 if low is None else int(low) + (1 if "exclusiveMinimum" in node else 0)
        high = low + 10**6 if high is None else int(high)
        return st.integers(low, high)
    return st.floats(-1e6 if low is None else low, 1e6 if high is None else high,
                     exclude_min="exclusiveMinimum" in node, exclude_max="exclusiveMaximum" in node,
                     allow_nan=False)


def value_for(node: dict) -> st.SearchStrategy:
    """Values a schema node allows (its enum, type and bounds), for a settings or config key."""
    if "enum" in node:
        return st.sampled_from(node["enum"])
    kinds = node.get("type", "number")
    kinds = kinds if isinstance(kinds, list) else [kinds]
    options = []
    for kind in kinds:
        if kind == "null":
            options.append(st.none())
        elif kind == "boolean":
            options.append(st.booleans())
        elif kind in ("integer", "number"):
            options.append(_number(node, kind == "integer"))
        elif kind == "string":
            options.append(st.text(min_size=1, max_size=8))
        elif kind == "object":  # a free mapping (a fine-check level): empty, or a key that may not exist
            options.append(st.dictionaries(st.sampled_from(["substeps", "output_dt_s", "no_such_key"]),
                                           st.integers(0, 100), max_size=2))
        elif kind == "array":
            items = node.get("items", {"type": "number"})
            size = dict(min_size=node.get("minItems", 0), max_size=node.get("maxItems", node.get("minItems", 0) + 3))
            options.append(st.lists(value_for(items), unique=bool(node.get("uniqueItems")), **size))
    return st.one_of(options)


def _confused(node: dict) -> st.SearchStrategy:
    """A value of a confusable type: an integer written as a float, a number as a string, junk."""
    kinds = node.get("type", "number")
    extra = [_bad]
    if kinds == "integer" or (isinstance(kinds, list) and "integer" in kinds):
        extra.append(_number(node, True).map(float))
    return st.one_of(extra)


@st.composite
def config_inputs(draw) -> dict:
    """A config mapping as a user might write it: a few keys set, some to bad values."""
    cfg: dict = {}
    if draw(st.booleans()):
        cfg["plant"] = draw(weird(st.just("swimmer")))
    if draw(st.booleans()):
        cfg["seed"] = draw(weird(st.integers(0, 2**31)))
    wf: dict = {}
    if draw(st.booleans()):
        wf["parameterisation"] = draw(weird(st.sampled_from(["six", "symmetric"])))
    chosen = wf.get("parameterisation", "symmetric")
    used = PARAMS[chosen] if isinstance(chosen, str) and chosen in PARAMS else PARAMS["symmetric"]
    if draw(st.booleans()):
        wf["initial_temperature_C"] = draw(weird(st.floats(0, 100)))
    for section in ("full_ranges", "initial_box"):
        names = draw(st.sets(st.sampled_from(sorted(RANGES) if draw(_one_in(10)) else used), max_size=3))
        if names:
            wf[section] = {n: draw(_pair(*RANGES[n])) for n in names}
    if wf:
        cfg["waveform"] = wf
    sampling = {k: draw(weird(st.integers(0 if k == "warmup_cycles" else 1, 12)))
                for k in draw(st.sets(st.sampled_from(["train_simulations", "test_simulations",
                                                       "cycles_per_simulation", "warmup_cycles"])))}
    if sampling:
        cfg["sampling"] = sampling
    features = {}
    if draw(st.booleans()):
        features["cutoff_harmonics"] = draw(weird(st.floats(0.1, 200)))
    if draw(st.booleans()):
        features["phase"] = draw(weird(st.sampled_from(["input", "phaser"])))
    if draw(st.booleans()):
        features["phaser_order"] = draw(weird(st.integers(1, 40)))
    if features:
        cfg["features"] = features
    model = {}
    for key, strategy in (("n_windows", st.integers(3, 60)), ("coefficient_order", st.integers(0, 20)),
                          ("limit_cycle_order", st.integers(1, 40)), ("cv_folds", st.integers(2, 12)),
                          ("window_width", st.floats(1, 4)), ("steps_per_cycle", st.integers(2, 100).map(lambda k: 2 * k))):
        if draw(_one_in(4)):
            model[key] = draw(weird(strategy))
    if model:
        cfg["model"] = model
    opt = {}
    for key, strategy in (("lambda_percent_per_h", st.floats(0, 1)), ("iterations", st.integers(1, 6)),
                          ("shrink_factor", st.floats(0.05, 0.95)), ("fd_step", st.floats(1e-4, 0.4)),
                          ("verify_cycles", st.integers(1, 5)), ("ftol", st.floats(1e-12, 1e-3))):
        if draw(_one_in(4)):
            opt[key] = draw(weird(strategy))
    if opt:
        cfg["optimisation"] = opt
    if draw(st.booleans()):
        cfg["swimmer"] = draw(swimmer_settings_inputs())
    if draw(_one_in(4)):
        cfg["runs"] = {"bad name" if draw(_one_in(5)) else draw(st.sampled_from(["main", "b"])): draw(st.one_of(
            st.none(), st.just({}), st.builds(lambda dt: {"swimmer": {"output_dt_s": dt}}, weird(st.floats(1, 9000))),
            st.just({"cache_dir": "x"}).filter(lambda _: draw(_one_in(3)))))}
    if draw(_one_in(20)):
        cfg[draw(st.sampled_from(["colour", "Seed", "sampling "]))] = 1
    return cfg


def _leaves(node: dict, root: dict, path: tuple = ()) -> list[tuple[tuple[str, ...], dict]]:
    """Every leaf key of the schema below ``node``: (dotted path as a tuple, its schema node)."""
    ref = node.get("$ref")
    if ref:
        target = root
        for part in ref[2:].split("/"):
            target = target[part]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
    if node.get("type") == "object" and "properties" in node:
        out = []
        for key, sub in node["properties"].items():
            out += _leaves(sub, root, path + (key,))
        return out
    return [(path, node)]


CONFIG_LEAVES = [(path, node) for path, node in _leaves(_SCHEMA, _SCHEMA)
                 if path[0] not in ("runs", "active_runs", "cache_dir")]
"""Every leaf key of the config schema (the plant sections included) that a run may set."""


@st.composite
def schema_config_inputs(draw) -> dict:
    """A config setting one to five keys drawn from every key of the schema: mostly in range, some confused.

    One config in three also picks the plant, so the hydrogel and crawler sections are reached as the
    plant's own settings, not only as ignored sections.
    """
    cfg: dict = {}
    for index in draw(st.sets(st.integers(0, len(CONFIG_LEAVES) - 1), min_size=1, max_size=5)):
        path, node = CONFIG_LEAVES[index]
        value = draw(_one_in(5).flatmap(lambda bad, node=node: _confused(node) if bad else value_for(node)))
        target = cfg
        for part in path[:-1]:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                break
        else:
            target[path[-1]] = value
    if draw(_one_in(3)):
        cfg["plant"] = draw(st.sampled_from(sorted(PLANTS)))
    return cfg


@st.composite
def schedule_inputs(draw) -> tuple[dict, object]:
    """A ``W.json`` mapping (possibly malformed) and an output step."""
    n = draw(st.integers(0, 12)) if draw(_one_in(10)) else draw(st.integers(2, 12))
    kind = draw(st.sampled_from(["increasing", "increasing", "any"]))
    if kind == "increasing":
        big = draw(_one_in(10))
        steps = draw(st.lists(st.floats(1e-3, 5e6 if big else 2e4, allow_nan=False), min_size=n, max_size=n))
        start = draw(st.floats(-1e6, 1e6, allow_nan=False))
        times = list(start + np.cumsum([0.0] + steps))[: max(n, 0)]
    else:
        times = draw(st.lists(weird(st.floats(-1e4, 1e4)), max_size=n))
    temps = draw(st.lists(weird(st.floats(0, 100)), min_size=len(times), max_size=len(times)))
    if draw(_one_in(10)) and temps:
        temps[draw(st.integers(0, len(temps) - 1))] = draw(_numeric_strings)
    if draw(_one_in(7)):
        temps = temps + [50.0]
    data = {"time_s": [float(t) if isinstance(t, np.floating) else t for t in times], "temperature_C": temps}
    if draw(_one_in(4)) and len(times) >= 2 and kind == "increasing":
        data["cycle_start_s"] = [times[0]]
        data["cycle_params"] = [draw(st.lists(weird(st.floats(0, 10)), min_size=4, max_size=4))]
        data["param_names"] = ["T_low", "T_high", "t_cycle", "eta_ramp"]
    if draw(_one_in(9)):
        data["tempreature_C"] = []
    if draw(_one_in(9)):
        data.pop("time_s")
    dt = draw(weird(st.floats(1.0, 1e4)))
    return data, dt


@st.composite
def swimmer_settings_inputs(draw) -> dict:
    """A swimmer ``S.yaml`` mapping, some values bad."""
    valid = {
        "drag_ratio": st.floats(0.5, 50), "joint_rate_per_h": st.lists(st.floats(-1, 20), min_size=2, max_size=2),
        "gain_rad_per_C": st.lists(st.floats(-0.2, 0.2), min_size=2, max_size=2), "reference_C": st.floats(0, 100),
        "output_dt_s": st.floats(10, 3000), "substeps": st.integers(0, 10),
    }
    keys = draw(st.sets(st.sampled_from(sorted(valid))))
    if draw(_one_in(15)):
        keys.add("drag")
    return {k: draw(weird(valid.get(k, st.just(1.0)), 15)) for k in keys}


@st.composite
def hydrogel_settings_inputs(draw) -> dict:
    """A hydrogel ``S.yaml`` mapping, some values bad (validated only; the FE plant is never run here)."""
    defaults = HydrogelSettings().to_mapping()
    keys = draw(st.sets(st.sampled_from(sorted(defaults)), max_size=6))
    if draw(_one_in(15)):
        keys.add("mesh")
    out = {}
    for key in keys:
        default = defaults.get(key, 1.0)
        if isinstance(default, str):
            out[key] = draw(weird(st.sampled_from([default, "bilayer", "substrate_layer", "nope"]), 15))
        elif isinstance(default, int):
            out[key] = draw(weird(st.integers(-2, 64), 15))
        else:
            out[key] = draw(weird(st.floats(-0.1 * default, 10 * default), 15))
    return out


# --- checks ------------------------------------------------------------------------------------

_SHORT = build_schedule([[30.0, 55.0, 2.0, 0.5]], "symmetric", 50.0)


def _expect(exc: Exception, keys: set[str]) -> str:
    if not isinstance(exc, EXPECTED):
        raise exc
    message = str(exc)
    assert "\n" not in message, f"multi-line message: {message!r}"
    assert names_a_key(message, keys), f"message names no key: {message!r}"
    return "rejected"


def check_config(cfg: dict) -> str:
    """Resolve ``cfg``; if accepted, plan iteration 0 and build its schedules and output grids; on the
    swimmer also simulate the first simulation's warm-up and first cycle (the FE plants are validated only)."""
    original = copy.deepcopy(cfg)
    try:
        runs = resolve_runs(cfg)
    except Exception as exc:  # noqa: BLE001 - the point of the check
        return _expect(exc, CONFIG_KEYS)
    assert cfg == original or json.dumps(cfg, default=str) == json.dumps(original, default=str), \
        "resolve_runs changed its input"
    for run in runs.values():
        json.dumps(run, allow_nan=False)
        wf, sampling = run["waveform"], run["sampling"]
        full_box(wf)
        box = initial_box(wf)
        plans = plan_iteration(box, parameterisation=wf["parameterisation"], seed=run["seed"], iteration=0,
                               n_train=min(sampling["train_simulations"], 2), n_test=1,
                               cycles=sampling["cycles_per_simulation"], warmup_cycles=sampling["warmup_cycles"],
                               initial_temperature_C=wf["initial_temperature_C"])
        plant = get_plant(run["plant"])
        settings = plant.settings_from_mapping(run[run["plant"]])
        for plan in plans:
            plan.schedule.output_grid(settings.output_dt_s)
        if run["plant"] != "swimmer":
            continue
        first = plans[0].params[: sampling["warmup_cycles"] + 1]
        record = simulate_swimmer(build_schedule(first, wf["parameterisation"], wf["initial_temperature_C"]), settings)
        assert np.all(np.isfinite(record.pose)), "accepted config gave a non-finite pose"
    return "accepted"


def check_schedule(case: tuple[dict, object]) -> str:
    """Load the mapping (also through a JSON file), build its output grid and simulate the swimmer on it."""
    data, dt = case
    try:
        schedule = Schedule.from_json_dict(data, source="W.json")
        grid = schedule.output_grid(dt)
    except Exception as exc:  # noqa: BLE001
        return _expect(exc, SCHEDULE_KEYS)
    assert grid[0] == schedule.time_s[0] and grid[-1] == schedule.time_s[-1]
    if len(grid) <= 20_000:
        try:
            simulate_swimmer(schedule, SwimmerSettings(output_dt_s=float(dt)))
        except Exception as exc:  # noqa: BLE001
            return _expect(exc, SCHEDULE_KEYS | SWIMMER_KEYS)
    return "accepted"


_SCRATCH = tempfile.TemporaryDirectory(prefix="gelcrawl-fuzz-")


@st.composite
def schedule_file_inputs(draw) -> bytes:
    """The bytes of a ``W.json`` file: binary junk, truncated or valid JSON text."""
    data, _ = draw(schedule_inputs())
    text = json.dumps(data).encode()
    if draw(_one_in(2)):
        return text
    return draw(st.one_of(st.binary(max_size=200), st.just(text[: len(text) // 2]), st.just(b"\xff\xfe" + text),
                          st.just(b""), st.just(text.replace(b"[", b"{"))))


def check_schedule_file(content: bytes) -> str:
    """Write ``content`` to a scratch ``W.json`` and load it as a schedule."""
    path = Path(_SCRATCH.name) / "W.json"
    path.write_bytes(content)
    try:
        load_schedule(path)
    except Exception as exc:  # noqa: BLE001
        return _expect(exc, {str(path)} | SCHEDULE_KEYS)
    return "accepted"


def check_swimmer_settings(mapping: dict) -> str:
    """Validate a swimmer mapping; if accepted, simulate one short cycle."""
    try:
        swimmer = SwimmerSettings.from_mapping(mapping)
        record = simulate_swimmer(_SHORT, swimmer)
    except Exception as exc:  # noqa: BLE001
        return _expect(exc, SWIMMER_KEYS)
    assert np.all(np.isfinite(record.pose)) and np.all(np.isfinite(record.shape)), \
        f"accepted swimmer settings gave a non-finite record: {mapping!r}"
    return "accepted"


def check_hydrogel_settings(mapping: dict) -> str:
    """Validate a hydrogel mapping; if accepted, its canonical mapping must validate to the same settings."""
    try:
        hydrogel = HydrogelSettings.from_mapping(mapping)
    except Exception as exc:  # noqa: BLE001
        return _expect(exc, HYDROGEL_KEYS)
    assert HydrogelSettings.from_mapping(hydrogel.to_mapping()) == hydrogel
    return "accepted"


CASES = {
    "config": (config_inputs, check_config),
    "config_keys": (schema_config_inputs, check_config),
    "schedule": (schedule_inputs, check_schedule),
    "swimmer_settings": (swimmer_settings_inputs, check_swimmer_settings),
    "hydrogel_settings": (hydrogel_settings_inputs, check_hydrogel_settings),
    "schedule_file": (schedule_file_inputs, check_schedule_file),
}
"""Strategy factory and check of every fuzzed input kind."""
