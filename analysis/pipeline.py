"""File-level steps of the workflow; each workflow script or CLI call runs one of these.

These functions read and write files; the numerics they call are pure.
"""

from __future__ import annotations

import logging
import re
import time
from pathlib import Path

import yaml

from analysis.box import Box
from analysis.features import extract_features, read_features, write_features
from analysis.plan import plan_iteration, schedule_from_samples, write_plan
from analysis.summary import (final_summary, iteration_summary, render_front_page, render_html, render_markdown,
                              render_sweep, render_sweep_html)
from fea.core.atomic import read_json, write_json_atomic, write_text_atomic
from fea.core.record import read_record

__all__ = ["log_to", "write_samples", "write_sim_schedule", "write_plant_settings",
           "write_record_features", "fit_iteration", "write_run_summary", "write_sweep_summary", "write_report_front",
           "write_plots"]

log = logging.getLogger(__name__)


def log_to(path: str | Path) -> None:
    """Send this process's log lines to ``path`` (workflow scripts call this first)."""
    logging.basicConfig(filename=path, filemode="w", level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")


def write_samples(box_path: str | Path, out: str | Path, *, seed: int, sampling: dict, waveform: dict,
                  iteration: int, run: str) -> None:
    """Plan the iteration's simulations and write ``samples.json``."""
    box = Box.from_json(box_path)
    plans = plan_iteration(
        box, parameterisation=waveform["parameterisation"], seed=seed, iteration=iteration,
        n_train=sampling["train_simulations"], n_test=sampling["test_simulations"],
        cycles=sampling["cycles_per_simulation"], warmup_cycles=sampling["warmup_cycles"],
        initial_temperature_C=waveform["initial_temperature_C"],
    )
    write_plan(plans, box, out, parameterisation=waveform["parameterisation"],
               initial_temperature_C=waveform["initial_temperature_C"], run=run, iteration=iteration,
               seed=seed)
    log.info("run %s iteration %d: planned %d simulations", run, iteration, len(plans))


def write_sim_schedule(samples_path: str | Path, sim_id: str, out: str | Path) -> None:
    """Write the ``W.json`` schedule of one planned simulation."""
    schedule = schedule_from_samples(read_json(samples_path), sim_id)
    write_json_atomic(out, schedule.to_json_dict(), indent=None, sort_keys=False)


def write_plant_settings(settings: dict, out: str | Path) -> None:
    """Write a run's plant settings as the YAML file the simulator CLI reads."""
    write_text_atomic(out, yaml.safe_dump(dict(settings), sort_keys=True))


def write_record_features(record_path: str | Path, out: str | Path, sim_id: str, warmup_cycles: int,
                          **options):
    """Extract the features of one record (``options``: see :func:`extract_features`), write and return them."""
    features = extract_features(read_record(record_path), sim_id=sim_id, warmup_cycles=warmup_cycles, **options)
    write_features(out, features)
    return features


def fit_iteration(train: list[str], test: list[str], model_config: dict, out_model: str | Path,
                  out_metrics: str | Path) -> dict:
    """Fit the chained model on the training features, score it on the test features, write both."""
    # imported here, not at the top: scikit-learn takes about 1 s to import, and the
    # CLI's schedule and features commands need none of it
    from analysis.chained import ChainedModel
    from analysis.metrics import evaluate_model
    from analysis.model_io import save_model
    from analysis.samples import PhaseSamples

    params = {k: v for k, v in model_config.items() if k != "phase_bins"}
    params["alphas"] = tuple(params["alphas"])
    train_f = [read_features(p) for p in train]
    test_f = [read_features(p) for p in test]
    start = time.perf_counter()
    model = ChainedModel(**params).fit(PhaseSamples.from_features(train_f), body_length_m=train_f[0].body_length_m)
    fit_s = time.perf_counter() - start
    metrics = evaluate_model(model, test_f, n_bins=model_config["phase_bins"])
    metrics.update({
        "fit_time_s": fit_s,
        "train_simulations": len(train_f),
        "train_cycles": int(sum(f.cycle_params.shape[0] - f.warmup_cycles for f in train_f)),
        "alpha_actuator": model.actuator_.alpha_,
        "alpha_locomotion": model.locomotion_.alpha_,
        "model_params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()},
    })
    save_model(model, out_model)
    write_json_atomic(out_metrics, metrics, indent=1)
    log.info("fitted in %.2f s: Gamma r_dot %.3f, Gamma xi %.3f, free-run dx error %.1f %%", fit_s,
             metrics["gamma_r_dot"], metrics["gamma_xi"], 100 * metrics["free_run"]["rel_error"])
    return metrics


def _by_iteration(paths: list[str]) -> dict[int, list[str]]:
    grouped: dict[int, list[str]] = {}
    for p in paths:
        m = re.search(r"[/\\]iter(\d+)[/\\]", str(p))
        if m is None:
            raise ValueError(f"path {p} carries no iter<k> folder")
        grouped.setdefault(int(m.group(1)), []).append(str(p))
    return grouped


def write_run_summary(run: dict, features: list[str], notes: list[str], metrics: list[str], boxes: list[str],
                      optima: list[str], verifications: list[str], out_json: str | Path, out_md: str | Path,
                      out_html: str | Path | None = None) -> dict:
    """Summarise every iteration of a run into ``summary.json``, ``summary.md`` and (if given) ``summary.html``.

    Every argument list holds paths inside ``iter<k>/`` folders; ``features`` are
    the sampled simulations, ``notes`` the provenance of all simulations.
    """
    groups = [_by_iteration(x) for x in (features, notes, metrics, boxes, optima, verifications)]
    iterations = {}
    for k in sorted(groups[0]):
        f = [read_features(p) for p in groups[0][k]]
        n = [read_json(p) for p in groups[1][k]]
        iterations[str(k)] = iteration_summary(f, n, *(read_json(g[k][0]) for g in groups[2:]))
    summary = {"run": run["run"], "plant": run["plant"], "seed": run["seed"],
               "parameterisation": run["waveform"]["parameterisation"],
               "lambda_percent_per_h": run["optimisation"]["lambda_percent_per_h"],
               "iterations": iterations, "final": final_summary(iterations)}
    write_json_atomic(out_json, summary)
    write_text_atomic(out_md, render_markdown(summary))
    if out_html is not None:
        write_text_atomic(out_html, render_html(summary))
    fin = summary["final"]
    log.info("run %s: final verified F %.4f, dx %.4f %%BL (predicted %.4f)", run["run"], fin["F_verified"],
             fin["dx_verified_percent"], fin["dx_pred_percent"])
    return summary


def write_sweep_summary(summaries: list[str], out_json: str | Path, out_md: str | Path,
                        out_html: str | Path | None = None) -> None:
    """Compare the runs of a sweep (JSON, Markdown and, if given, HTML)."""
    docs = [read_json(p) for p in summaries]
    doc, text = render_sweep(docs)
    write_json_atomic(out_json, doc)
    write_text_atomic(out_md, text)
    if out_html is not None:
        write_text_atomic(out_html, render_sweep_html(docs))


def write_report_front(summaries: list[str], description: str | Path, out: str | Path) -> None:
    """Write the report's first page (reStructuredText): each run's final optimum, then the workflow description.

    Parameters
    ----------
    summaries : list of str
        Paths of the runs' ``summary.json``.
    description : str or Path
        The workflow description (``workflow/report/workflow.rst``).
    out : str or Path
        The page to write (``results/report.rst``; the Snakefile's ``report:`` uses it once it exists).
    """
    write_text_atomic(out, render_front_page([read_json(p) for p in summaries], Path(description).read_text()))


def write_plots(summary_path: str, metrics: list[str], models: list[str], features: list[str],
                schedules: dict[str, str], full_ranges: dict, out: dict[str, str]) -> None:
    """All figures of a run: ``out`` maps the names of :data:`analysis.plots.PLOT_NAMES` to PNG paths."""
    from analysis import plots
    from analysis.model_io import load_model
    from fea.core.schedule import load_schedule
    import numpy as np

    missing = set(plots.PLOT_NAMES) - set(out)
    if missing:
        raise ValueError(f"write_plots needs an output path for every figure; missing {sorted(missing)}")
    summary = read_json(summary_path)
    plots.plot_cycles({label: load_schedule(p) for label, p in schedules.items()}, out["cycles"])
    feats = _by_iteration(features)
    phase = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    tubes, names, units = [], None, "rad"
    for k, model_path in sorted(_by_iteration(models).items()):
        f = [read_features(p) for p in feats[k]]
        names, units = f[0].shape_names, f[0].shape_units
        r = np.vstack([x.r[(x.cycle >= x.warmup_cycles) & (x.cycle < x.cycle_params.shape[0])] for x in f])
        tubes.append((k, r, load_model(model_path[0]).limit_cycle_.predict(phase)[0]))
    plots.plot_tube(tubes, names, out["tube"], shape_units=units)
    plots.plot_phase_error([(k, read_json(p[0])["per_phase"]) for k, p in sorted(_by_iteration(metrics).items())],
                           out["phase_error"], shape_units=units)
    plots.plot_displacement(summary, out["displacement"])
    plots.plot_box_and_optimum(summary, full_ranges, out["box_and_optimum"])
