"""The workflow's steps: every workflow script and CLI command calls one function here.

Rule: a function here takes paths and config values, reads its inputs, calls
the numerics of the other modules (pure functions of arrays and objects) and
writes its outputs atomically (:mod:`fea.core.atomic`); nothing else in
``analysis`` knows the workflow's file layout. The functions follow the data
flow, one section per rule file of ``workflow/rules/`` (box, sample, simulate,
fit, optimise, verify, summary, plots).
"""

from __future__ import annotations

import logging
import re
import time
from pathlib import Path

import numpy as np
import yaml

from analysis.box import Box
from analysis.features import Features, extract_features, read_features, write_features
from analysis.objective import Objective
from analysis.plan import plan_iteration, schedule_from_samples, write_plan
from analysis.summary import (final_summary, iteration_summary, render_front_page, render_html, render_markdown,
                              render_sweep, render_sweep_html)
from analysis.waveforms import build_schedule
from fea.core.atomic import read_json, write_json_atomic, write_text_atomic
from fea.core.record import read_record

__all__ = ["log_to", "write_iteration_box", "write_samples", "write_plant_settings", "write_sim_schedule",
           "write_record_features", "simulation_job", "fit_iteration", "sampled_objective", "write_optimum",
           "write_periodic_schedule", "write_verification", "progress_line", "write_run_summary",
           "write_sweep_summary", "write_report_front", "write_plots"]

log = logging.getLogger(__name__)


def log_to(path: str | Path) -> None:
    """Send this process's log lines, and its warnings, to ``path`` (workflow scripts call this first)."""
    logging.basicConfig(filename=path, filemode="w", level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.captureWarnings(True)


# --- box.smk ---------------------------------------------------------------------------------------------


def write_iteration_box(waveform: dict, iteration: int, out: str | Path, previous_box: str | None = None,
                        previous_optimum: str | None = None, shrink_factor: float | None = None) -> None:
    """Write ``box.json``: at iteration 0 the configured initial box, later the previous box shrunk around its
    optimum."""
    from analysis.config import full_box, initial_box  # jsonschema and the plant registry: only this step

    if iteration == 0:
        box = initial_box(waveform)
    else:
        if previous_box is None or previous_optimum is None or shrink_factor is None:
            raise ValueError(f"iteration {iteration} needs the previous box, optimum and the shrink factor")
        from analysis.optimise import shrink_box  # scipy.optimize: only this step needs it

        old = Box.from_json(previous_box)
        x = np.array(read_json(previous_optimum)["x"])
        box = shrink_box(old, x, shrink_factor, full_box(waveform))
    box.to_json(out)
    log.info("iteration %d box %s", iteration, box.to_mapping())


# --- sample.smk ------------------------------------------------------------------------------------------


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


# --- simulate.smk (the CLI's schedule and features commands) ------------------------------------------


def write_plant_settings(settings: dict, out: str | Path) -> None:
    """Write a run's plant settings as the YAML file the simulator CLI reads."""
    write_text_atomic(out, yaml.safe_dump(dict(settings), sort_keys=True))


def write_sim_schedule(samples_path: str | Path, sim_id: str, out: str | Path) -> None:
    """Write the ``W.json`` schedule of one planned simulation."""
    schedule = schedule_from_samples(read_json(samples_path, "samples file"), sim_id, source=str(samples_path))
    write_json_atomic(out, schedule.to_json_dict(), indent=None, sort_keys=False)


def write_record_features(record_path: str | Path, out: str | Path, sim_id: str, warmup_cycles: int,
                          **options):
    """Extract the features of one record (``options``: see :func:`extract_features`), write and return them."""
    features = extract_features(read_record(record_path), sim_id=sim_id, warmup_cycles=warmup_cycles, **options)
    write_features(out, features)
    return features


def simulation_job(schedule: str | Path, *, plant: str, settings: str | Path, cache: str | Path, record: str | Path,
                   note: str | Path, features: str | Path, sim_id: str, warmup_cycles: int,
                   samples: str | Path | None = None, max_dofs: int | None = None,
                   max_memory_gib: float | None = None, **options) -> int:
    """One simulation job in one process: (the schedule,) the simulation, the features.

    The three steps of the simulate rules, which would otherwise start three
    Python processes (most of a cached rerun's time): with ``samples``, write
    ``schedule`` for ``sim_id`` from ``samples.json``; then run ``python -m fea
    simulate`` in this process (:func:`fea.cli.main`: the same checks, cache,
    provenance note and exit codes); then extract and write the features.
    ``max_dofs`` and ``max_memory_gib`` are passed as ``--max-dofs`` and
    ``--max-memory-gib`` (the run's ``limits:``; None: the simulator's defaults).

    Returns
    -------
    int
        0, or the simulator's exit code (1: solver failure, 2: bad input), in which case no features are written.
    """
    from fea.cli import main as fea_main

    if samples is not None:
        write_sim_schedule(samples, sim_id, schedule)
    limits = [] if max_dofs is None else ["--max-dofs", str(max_dofs)]
    limits += [] if max_memory_gib is None else ["--max-memory-gib", repr(float(max_memory_gib))]
    code = fea_main(["simulate", "--plant", plant, "--settings", str(settings), "--schedule", str(schedule),
                     "--out", str(record), "--cache", str(cache), "--provenance", str(note), *limits])
    if code != 0:
        return code
    result = write_record_features(record, features, sim_id, warmup_cycles, **options)
    log.info("%s: displacement per cycle (%% body length): %s", record, " ".join(f"{v:.4f}" for v in result.dx_percent))
    return 0


# --- fit.smk ---------------------------------------------------------------------------------------------


def fit_iteration(train: list[str], test: list[str], model_config: dict, out_model: str | Path,
                  out_metrics: str | Path, workers: int | None = None) -> dict:
    """Fit the chained model on the training features, score it on the test features, write both.

    With a list of candidate orders in ``model_config["actuator_input_order"]``, the order is chosen by
    ``input_order_folds``-fold cross-validation over whole training simulations
    (:class:`analysis.order_selection.InputOrderSearch`) and the chosen model is fitted on all of them;
    ``metrics.json`` then holds the CV table and the choice under ``input_order_selection``, and the
    fit time includes the search. ``train`` may hold several iterations' simulations (``model.pool_iterations``);
    ``metrics.json`` lists them under ``train_sims`` as ``<iteration folder>/<simulation>``. ``workers``
    processes fit the search's folds (default ``model_config["order_search_jobs"]``, or 1 without it).
    """
    # imported here, not at the top: scikit-learn takes about 1 s to import, and the
    # CLI's schedule and features commands need none of it
    from analysis.chained import chained_model_from_config
    from analysis.metrics import evaluate_model
    from analysis.model_io import describe, save_model
    from analysis.samples import PhaseSamples

    train_f = [read_features(p) for p in train]
    test_f = [read_features(p) for p in test]
    train_sims = [f"{Path(p).parent.parent.name}/{Path(p).stem}" for p in train]
    folders = sorted({name.split("/")[0] for name in train_sims})
    log.info("fitting on %d training simulations (%s), scoring on %d", len(train), ", ".join(folders), len(test))
    start = time.perf_counter()
    orders = model_config.get("actuator_input_order", 1)
    selection = None
    if isinstance(orders, (list, tuple)):
        from analysis.order_selection import InputOrderSearch

        search = InputOrderSearch(chained_model_from_config(model_config, input_order=orders[0]), orders,
                                  model_config.get("input_order_folds", 5),
                                  n_jobs=workers or model_config.get("order_search_jobs", 1)).fit(train_f)
        model, selection = search.best_model_, search.cv_table()
        log.info("actuator input order by %d-fold CV over the training simulations:", search.folds)
        for row in selection["table"]:
            log.info("  order %d: CV Gamma r_dot %.3f +- %.3f, chained xi %.3f +- %.3f, score %.3f", row["order"],
                     row["cv_gamma_r_dot"], row["cv_gamma_r_dot_std"], row["cv_gamma_xi"], row["cv_gamma_xi_std"],
                     row["score"])
        log.info("  chosen: order %d", search.order_)
    else:
        model = chained_model_from_config(model_config).fit(PhaseSamples.from_features(train_f))
    fit_s = time.perf_counter() - start
    metrics = evaluate_model(model, test_f, n_bins=model_config["phase_bins"])
    if selection is not None:
        metrics["input_order_selection"] = selection
    metrics.update({
        "fit_time_s": fit_s,
        "train_simulations": len(train_f),
        "train_sims": train_sims,
        "train_cycles": int(sum(f.cycle_params.shape[0] - f.warmup_cycles for f in train_f)),
        "alpha_actuator": getattr(model.actuator_, "alpha_", None),  # None for the adaptive (rls) models
        "alpha_locomotion": getattr(model.locomotion_, "alpha_", None),
        "model_params": describe(model),
    })
    save_model(model, out_model)
    write_json_atomic(out_metrics, metrics, indent=1)
    log.info("fitted in %.2f s: Gamma r_dot %.3f, Gamma xi %.3f, free-run dx error %.1f %%", fit_s,
             metrics["gamma_r_dot"], metrics["gamma_xi"], 100 * metrics["free_run"]["rel_error"])
    return metrics


# --- optimise.smk ----------------------------------------------------------------------------------------


def sampled_objective(features: list[Features], objective: Objective) -> dict:
    """Measured ``F`` of every sampled cycle after the warm-up, and the best one."""
    F, dx, params = [], [], []
    for f in features:
        p = f.cycle_params[f.warmup_cycles:]
        d = f.dx_percent[f.warmup_cycles:]
        F.append(objective(d, p))
        dx.append(d)
        params.append(p)
    F, dx, params = np.concatenate(F), np.concatenate(dx), np.vstack(params)
    best = int(np.argmax(F))
    return {"best_params": params[best].tolist(), "best_F": float(F[best]), "best_dx_percent": float(dx[best]),
            "mean_dx_percent": float(dx.mean()), "mean_F": float(F.mean()), "cycles": int(F.size)}


def write_optimum(model_path: str, box_path: str, train: list[str], test: list[str], optimisation: dict,
                  objective: Objective, initial_temperature_C: float, seed: int, iteration: int,
                  out: str | Path, workers: int | None = None) -> dict:
    """Optimise the cycle on the iteration's model inside its box; write ``optimum.json``.

    ``optimisation`` is the config section (starts, steps, tolerances, prediction cycles, and the trust
    region ``trust_radius`` / ``trust_bandwidth`` of :mod:`analysis.trust`, on the training cycles of
    ``train``; off when ``trust_radius`` is None or absent); ``objective`` scores the candidates and the
    sampled cycles. With a trust region ``optimum.json`` records it under ``trust_region``. ``workers``
    processes run the SLSQP starts (default ``optimisation["parallel_starts"]``, or 1 without it).
    """
    # scikit-learn and scipy.optimize: imported by the steps that need them, not by the CLI's commands
    from analysis.model_io import load_model
    from analysis.optimise import CycleObjective, optimise_cycle

    start = time.perf_counter()
    model = load_model(model_path)
    box = Box.from_json(box_path)
    train_f = [read_features(p) for p in train]
    sampled = sampled_objective(train_f + [read_features(p) for p in test], objective)
    cycle_objective = CycleObjective(model, objective, optimisation["prediction_cycles"], initial_temperature_C)
    trust, trust_doc = None, None
    if optimisation.get("trust_radius") is not None:
        from analysis.trust import DataDistance

        points = np.vstack([(f.cycle_params[f.warmup_cycles:] - box.low) / box.width for f in train_f])
        distance = DataDistance(points, optimisation.get("trust_bandwidth", 0.2))
        radius = distance.radius(optimisation["trust_radius"])
        trust = (distance, radius)
        norm = lambda x: (np.asarray(x, dtype=float) - box.low) / box.width  # noqa: E731
        trust_doc = {"bandwidth": distance.bandwidth, "radius_factor": optimisation["trust_radius"],
                     "median_loo_distance": float(np.median(distance.leave_one_out())), "radius": radius,
                     "distance_box_centre": float(distance(np.full(len(box.names), 0.5))),
                     "distance_best_sampled": float(distance(norm(sampled["best_params"])))}
    result = optimise_cycle(cycle_objective, box, best_sampled=np.array(sampled["best_params"]),
                            random_starts=optimisation["random_starts"], fd_step=optimisation["fd_step"],
                            seed=seed + 7919 * iteration, maxiter=optimisation["maxiter"], ftol=optimisation["ftol"],
                            trust=trust, workers=workers or optimisation.get("parallel_starts", 1))
    if trust is not None:
        trust_doc["distance_optimum"] = float(trust[0](norm(result.x)))
        log.info("trust region: soft-min distance (bandwidth %g) to the training cycles <= %.4f (%g x the median "
                 "%.4f); optimum at %.4f, box centre %.4f, best sampled cycle %.4f", trust_doc["bandwidth"], radius,
                 trust_doc["radius_factor"], trust_doc["median_loo_distance"], trust_doc["distance_optimum"],
                 trust_doc["distance_box_centre"], trust_doc["distance_best_sampled"])
    centre_F = float(cycle_objective(box.centre[None])[0])
    doc = {
        "names": list(box.names),
        "x": result.x.tolist(),
        "params": dict(zip(box.names, result.x.tolist())),
        "F_pred": result.fun,
        "dx_pred_percent": result.dx_percent,
        "t_cycle_h": result.t_cycle_h,
        **objective.to_mapping(),
        "centre_F_pred": centre_F,
        "sampled": sampled,
        "success": result.success,
        "message": result.message,
        "nfev": result.nfev,
        "nit": result.nit,
        "starts": [{"label": s.label, "x0": s.x0.tolist(), "x": s.x.tolist(), "fun": s.fun, "success": s.success,
                    "status": s.status, "message": s.message, "nit": s.nit, "nfev": s.nfev} for s in result.starts],
        "wall_time_s": time.perf_counter() - start,
    }
    if trust_doc is not None:
        doc["trust_region"] = trust_doc
    write_json_atomic(out, doc, indent=1)
    log.info("iteration %d optimum %s: F %.4f, dx %.4f %%BL (%d model evaluations; %s)", iteration,
             {k: round(v, 4) for k, v in doc["params"].items()}, result.fun, result.dx_percent, result.nfev,
             result.message)
    return doc


# --- verify.smk ------------------------------------------------------------------------------------------


def write_periodic_schedule(which: str, source: str, waveform: dict, warmup_cycles: int, cycles: int,
                            out: str | Path) -> None:
    """A verification schedule: one cycle repeated ``warmup_cycles + cycles`` times.

    ``which`` is ``"optimum"`` (``source`` is ``optimum.json``) or ``"centre"``
    (``source`` is ``box.json``; the box centre is run).
    """
    if which == "optimum":
        params = np.array(read_json(source)["x"])
    elif which == "centre":
        params = Box.from_json(source).centre
    else:
        raise ValueError(f"verification run must be 'optimum' or 'centre', got {which!r}")
    schedule = build_schedule(np.tile(params, (warmup_cycles + cycles, 1)),
                              waveform["parameterisation"], waveform["initial_temperature_C"])
    write_json_atomic(out, schedule.to_json_dict(), indent=None, sort_keys=False)


def _verified(features: Features, objective: Objective) -> dict:
    dx = features.dx_percent[features.warmup_cycles:]
    params = features.cycle_params[:1]
    return {"dx_verified_percent": float(dx.mean()), "dx_verified_per_cycle": dx.tolist(),
            "F_verified": float(objective(dx.mean(), params)[0]), "t_cycle_h": float(objective.t_cycle_h(params)[0])}


def write_verification(optimum_path: str, optimum_features: str, objective: Objective, out: str | Path,
                       centre_features: str | None = None) -> dict:
    """Put the simulated (verified) displacement beside the predicted one; write ``verify.json``.

    ``objective`` scores the verified displacement (the run's lambda, from its config).
    """
    opt = read_json(optimum_path)
    doc = {"optimum": {"params": opt["params"], "dx_pred_percent": opt["dx_pred_percent"], "F_pred": opt["F_pred"],
                       **_verified(read_features(optimum_features), objective)}}
    o = doc["optimum"]
    o["dx_rel_error"] = abs(o["dx_pred_percent"] / o["dx_verified_percent"] - 1) if o["dx_verified_percent"] else None
    if centre_features is not None:
        doc["centre"] = {"F_pred": opt["centre_F_pred"], **_verified(read_features(centre_features), objective)}
    write_json_atomic(out, doc, indent=1)
    log.info("verified optimum: dx %.4f %%BL (predicted %.4f), F %.4f (predicted %.4f)", o["dx_verified_percent"],
             o["dx_pred_percent"], o["F_verified"], o["F_pred"])
    return doc


def progress_line(run: str, iteration: int, iterations: int, notes: list[str], verifications: list[str],
                  total_simulations: int) -> str:
    """One console line on the loop's progress after iteration ``iteration`` is verified.

    Parameters
    ----------
    run : str
        The run's name.
    iteration, iterations : int
        The iteration just verified (0-based) and how many the run has.
    notes : list of str
        Provenance notes (``records/{sim}.json``) of every simulation of iterations ``0..iteration``.
    verifications : list of str
        ``verify.json`` of iterations ``0..iteration``.
    total_simulations : int
        Simulations the whole run plans (sampled and verification, every iteration).

    Returns
    -------
    str
        E.g. ``run main iteration 2/4: 41/53 simulations done (41 cache hits), best verified F 0.4667
        (iteration 2)``.
    """
    hits = sum(bool(read_json(p)["cache_hit"]) for p in notes)
    best_F, best_k = -np.inf, None
    for path in verifications:
        doc = read_json(path)
        if doc["optimum"]["F_verified"] > best_F:
            best_F, best_k = doc["optimum"]["F_verified"], int(Path(path).parent.name.removeprefix("iter"))
    best = f"best verified F {best_F:.4f} (iteration {best_k})" if best_k is not None else "no verified optimum yet"
    return (f"run {run} iteration {iteration + 1}/{iterations}: {len(notes)}/{total_simulations} simulations done "
            f"({hits} cache hits), {best}")


# --- summary.smk -----------------------------------------------------------------------------------------


def _by_iteration(paths: list[str]) -> dict[int, list[str]]:
    grouped: dict[int, list[str]] = {}
    for p in paths:
        m = re.search(r"[/\\]iter(\d+)[/\\]", str(p))
        if m is None:
            raise ValueError(f"path {p} carries no iter<k> folder")
        grouped.setdefault(int(m.group(1)), []).append(str(p))
    return grouped


def write_run_summary(run: dict, objective: Objective, features: list[str], notes: list[str], metrics: list[str],
                      boxes: list[str], optima: list[str], verifications: list[str], out_json: str | Path,
                      out_md: str | Path, out_html: str | Path | None = None) -> dict:
    """Summarise every iteration of a run into ``summary.json``, ``summary.md`` and (if given) ``summary.html``.

    ``run`` holds the run's ``run`` (name), ``plant`` and ``seed``; ``objective`` its lambda and
    parameterisation. Every list holds paths inside ``iter<k>/`` folders; ``features`` are the
    sampled simulations, ``notes`` the provenance of all simulations.
    """
    groups = [_by_iteration(x) for x in (features, notes, metrics, boxes, optima, verifications)]
    iterations = {}
    for k in sorted(groups[0]):
        f = [read_features(p) for p in groups[0][k]]
        n = [read_json(p) for p in groups[1][k]]
        iterations[str(k)] = iteration_summary(f, n, *(read_json(g[k][0]) for g in groups[2:]))
    summary = {"run": run["run"], "plant": run["plant"], "seed": run["seed"],
               **objective.to_mapping(),
               "iterations": iterations, "final": final_summary(iterations)}
    write_json_atomic(out_json, summary)
    write_text_atomic(out_md, render_markdown(summary))
    if out_html is not None:
        write_text_atomic(out_html, render_html(summary))
    fin = summary["final"]
    log.info("run %s: final verified F %.4f, dx %.4f %%BL (predicted %.4f), the optimum of iteration %d",
             run["run"], fin["F_verified"], fin["dx_verified_percent"], fin["dx_pred_percent"], fin["iteration"])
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


# --- plots.smk -------------------------------------------------------------------------------------------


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
