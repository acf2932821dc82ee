"""Checks of one validated run across its keys (see :mod:`analysis.pipeline.config`), before any job."""

from __future__ import annotations

import math
from typing import Mapping

from analysis.cycle.box import Box
from analysis.cycle.waveforms import WaveformError, parameter_names
from analysis.model.input_terms import check_candidate_orders
from analysis.model.windows import check_window_params
from analysis.pipeline.config.memory import model_job_memory_gib
from analysis.pipeline.config.schema import ConfigError
from fea.core.errors import SettingsError
from fea.core.resources import ResourceLimits
from fea.core.schedule import BATH_RANGE_C, MAX_DURATION_S, MAX_OUTPUT_POINTS
from fea.plants.registry import Plant, get_plant
from fea.plants.swimmer import MAX_POSE_STEPS

__all__ = ["check_run", "full_box", "initial_box"]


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
    for n, level in enumerate(run["fine_check"]["levels"]):
        at = f"{where}: fine_check.levels.{n}"
        fine_run = {**run, run["plant"]: {**run[run["plant"]], **level}}
        try:
            fine_settings = plant.canonical_settings(fine_run[run["plant"]])
        except SettingsError as exc:
            raise ConfigError(f"{at}: {run['plant']}: {exc}") from None
        _check_resources(at, fine_run, plant, _check_grid(at, fine_run, full, fine_settings))
    _check_model_jobs(where, run, _longest_cycle_h(full) * 3600.0 / float(settings["output_dt_s"]))


