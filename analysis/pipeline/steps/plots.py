"""The plots rule's step: the run's figures."""

from __future__ import annotations

import logging

from pathlib import Path

import numpy as np

from analysis.features.extract import read_features
from analysis.model.io import load_model
from analysis.pipeline.steps import by_iteration
from analysis.report import plots
from analysis.report.results import IterationMetrics
from analysis.report.summary import RunSummary
from fea.core.schedule import load_schedule

__all__ = ["write_plots"]

log = logging.getLogger(__name__)


def write_plots(summary_path: str, metrics: list[str], models: list[str], features: list[str], first: str,
                optima: list[str], full_ranges: dict, out: dict[str, str]) -> None:
    """All figures of a run: ``out`` maps the names of :data:`analysis.report.plots.PLOT_NAMES` to PNG paths.

    ``first`` is an iteration-0 training schedule, ``optima`` every iteration's periodic schedules of its
    optimum and acquisitions (``schedules/{optimum,acqNN}.json``); the cycles figure shows the run's final
    answer (:attr:`analysis.report.summary.RunSummary.final`).
    """
    missing = set(plots.PLOT_NAMES) - set(out)
    if missing:
        raise ValueError(f"write_plots needs an output path for every figure; missing {sorted(missing)}")
    summary = RunSummary.read(summary_path)
    final, source = summary.final.iteration, summary.final.source
    label = (f"final optimum, iteration {final} (periodic)" if source == "optimum" else
             f"final: acquisition {source}, iteration {final} (periodic)")
    schedules = {"iteration-0 training simulation (perturbed cycles)": first,
                 label: next(p for p in by_iteration(optima)[final] if Path(p).stem == source)}
    plots.plot_cycles({label: load_schedule(p) for label, p in schedules.items()}, out["cycles"])
    feats = by_iteration(features)
    phase = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    tubes, names, units = [], None, "rad"
    for k, model_path in sorted(by_iteration(models).items()):
        f = [read_features(p) for p in feats[k]]
        names, units = f[0].shape_names, f[0].shape_units
        r = np.vstack([x.r[(x.cycle >= x.warmup_cycles) & (x.cycle < x.cycle_params.shape[0])] for x in f])
        tubes.append((k, r, load_model(model_path[0]).limit_cycle_.predict(phase)[0]))
    plots.plot_tube(tubes, names, out["tube"], shape_units=units)
    plots.plot_phase_error([(k, IterationMetrics.read(p[0]).per_phase) for k, p in sorted(by_iteration(metrics).items())],
                           out["phase_error"], shape_units=units)
    plots.plot_displacement(summary, out["displacement"])
    plots.plot_box_and_optimum(summary, full_ranges, out["box_and_optimum"])


#: The crawler's figures of its final answer, in report order (file stems under ``results/{run}/plots/``).
CRAWLER_FIGURES = ("crawler_snapshots", "crawler_area_loop", "crawler_displacement", "crawler_gait")


def write_crawler_figures(summary_path: str, records: list[str], out: dict[str, str]) -> None:
    """The crawler's pictures of the run's final answer: snapshots, area loop, displacement, gait, animation.

    ``records`` holds every iteration's periodic records of its optimum and acquisitions
    (``records/{optimum,acqNN}.h5``); ``out`` maps each name of :data:`CRAWLER_FIGURES` to a PNG path and
    ``crawler_animation`` to a GIF path.
    """
    from fea.core.record import read_record  # deferred: the crawler's figures only
    from fea.viz import (animate_record, area_loop_figure, displacement_figure,  # deferred: matplotlib, crawler only
                         gait_figure, save_figure, snapshots_figure)

    missing = (set(CRAWLER_FIGURES) | {"crawler_animation"}) - set(out)
    if missing:
        raise ValueError(f"write_crawler_figures needs an output path for every figure; missing {sorted(missing)}")
    final = RunSummary.read(summary_path).final
    path = next((p for p in by_iteration(records).get(final.iteration, []) if Path(p).stem == final.source), None)
    if path is None:
        raise FileNotFoundError(f"no record {final.source}.h5 of iteration {final.iteration} (the run's final "
                                f"answer) among the {len(records)} verification records given")
    record = read_record(path)
    for name, fig in (("crawler_snapshots", snapshots_figure(record)), ("crawler_area_loop", area_loop_figure(record)),
                      ("crawler_displacement", displacement_figure(record)), ("crawler_gait", gait_figure(record))):
        save_figure(fig, Path(out[name]))
    animate_record(record, out["crawler_animation"])
    log.info("crawler figures of %s (iteration %d's %s) written", path, final.iteration, final.source)
