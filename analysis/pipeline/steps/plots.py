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
