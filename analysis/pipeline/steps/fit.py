"""The fit rules' steps: the chained model of an iteration, scored on its test features.

A batch run's model (:func:`fit_iteration`) is fitted on the training features. An adaptive run's
(:func:`fit_adaptive_iteration`, rule ``fit_adaptive``) is carried over from the previous iteration.

With ``model.estimator: rls`` one adaptive chained model (:mod:`analysis.model.adaptive`) is carried from
iteration to iteration: iteration ``k`` loads iteration ``k - 1``'s ``model.h5``, rebases it onto the nominal
gait it predicts for the new box centre (``model.rebase``: exact, zeroth as eq. 2.8, or none) and updates
it with every training simulation, in plan order. With ``sampling.stop_at_gamma`` set, the iteration
simulates no further training simulation once the online Gamma (eq. 2.6, restarted at the iteration's
start) of *both* local models has reached the threshold, after at least ``sampling.gate_min_cycles``
training cycles (the dissertation's figure 2-4). The number of training simulations is decided while the
step runs, so the workflow runs it as a Snakemake checkpoint (rule ``fit_adaptive``), and
``gate.json`` tells the later rules which training simulations exist.

Each training simulation is the workflow's own simulation job (one cache entry), the plan is fixed by
the seed and the gate depends only on the records, so a rerun after a kill replays the same stream
through the cache and stops at the same simulation.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.features.extract import read_features
from analysis.model.chained import chained_model_from_config, rebase_chained
from analysis.model.data import PhaseSamples
from analysis.model.io import describe, load_model, save_model
from analysis.model.metrics import evaluate_model
from analysis.model.order_selection import InputOrderSearch
from analysis.pipeline.layout import RunLayout, test_sims, training_sims
from analysis.pipeline.steps.simulate import simulate_in_layout
from analysis.report.results import Gate, IterationMetrics

__all__ = ["fit_iteration", "fit_adaptive_iteration", "SimulationFailed"]

log = logging.getLogger(__name__)


def fit_iteration(train: list[str], test: list[str], model_config: dict, out_model: str | Path,
                  out_metrics: str | Path, workers: int | None = None) -> IterationMetrics:
    """Fit the chained model on the training features, score it on the test features, write both.

    With a list of candidate orders in ``model_config["actuator_input_order"]``, the order is chosen by
    ``input_order_folds``-fold cross-validation over whole training simulations
    (:class:`analysis.model.order_selection.InputOrderSearch`) and the chosen model is fitted on all of them;
    ``metrics.json`` then holds the CV table and the choice under ``input_order_selection``, and the
    fit time includes the search. ``train`` may hold several iterations' simulations (``model.pool_iterations``);
    ``metrics.json`` lists them under ``train_sims`` as ``<iteration folder>/<simulation>``. ``workers``
    processes fit the search's folds (default ``model_config["order_search_jobs"]``, or 1 without it).
    """
    train_f = [read_features(p) for p in train]
    test_f = [read_features(p) for p in test]
    train_sims = [f"{Path(p).parent.parent.name}/{Path(p).stem}" for p in train]
    folders = sorted({name.split("/")[0] for name in train_sims})
    log.info("fitting on %d training simulations (%s), scoring on %d", len(train), ", ".join(folders), len(test))
    start = time.perf_counter()
    orders = model_config["actuator_input_order"]
    selection = None
    if isinstance(orders, (list, tuple)):
        search = InputOrderSearch(chained_model_from_config(model_config, input_order=orders[0]), orders,
                                  model_config["input_order_folds"],
                                  n_jobs=workers or model_config["order_search_jobs"]).fit(train_f)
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
    metrics = IterationMetrics.of(
        evaluate_model(model, test_f, n_bins=model_config["phase_bins"]), input_order_selection=selection,
        fit_time_s=fit_s, train_simulations=len(train_f), train_sims=train_sims,
        train_cycles=int(sum(f.cycle_params.shape[0] - f.warmup_cycles for f in train_f)),
        alpha_actuator=getattr(model.actuator_, "alpha_", None),  # the adaptive models have none
        alpha_locomotion=getattr(model.locomotion_, "alpha_", None),
        model_params=describe(model))
    save_model(model, out_model)
    metrics.write(out_metrics)
    log.info("fitted in %.2f s: Gamma r_dot %.3f, Gamma xi %.3f, free-run dx error %.1f %%", fit_s,
             metrics.gamma_r_dot, metrics.gamma_xi, 100 * metrics.free_run_dx_rel_error)
    return metrics


class SimulationFailed(RuntimeError):
    """A training simulation of the adaptive step failed; the message names it and the simulator's exit code."""


def fit_adaptive_iteration(run: dict, layout: RunLayout, k: int) -> Gate:
    """Stream iteration ``k``'s training simulations into the carried adaptive model; write model, metrics, gate.

    Parameters
    ----------
    run : dict
        A resolved run config with ``model.estimator: rls``.
    layout : RunLayout
        The run's layout. Read: ``iter{k}/samples.json``, ``iter{k}/box.json``, the test features and, for
        ``k > 0``, ``iter{k-1}/model.h5``. Written: the training simulations' schedules, records and
        features, ``model.h5``, ``metrics.json`` and ``gate.json``.
    k : int
        The iteration.

    Returns
    -------
    Gate
        The iteration's gate (:class:`analysis.report.results.Gate`), as written to ``gate.json``.

    Raises
    ------
    SimulationFailed
        If a training simulation fails.
    """
    s, m = run["sampling"], run["model"]
    if k == 0:
        model = chained_model_from_config(m)
    else:
        model = load_model(layout.model(k - 1))
        if m["rebase"] != "none":
            rebase_chained(model, Box.from_json(layout.box(k)).centre, run["waveform"]["parameterisation"],
                           run["waveform"]["initial_temperature_C"], m["rebase"])
    gate = Gate(threshold=s["stop_at_gamma"], min_cycles=s["gate_min_cycles"], planned=training_sims(s))
    for sim in gate.planned:
        code = simulate_in_layout(run, layout, k, sim)
        if code != 0:
            raise SimulationFailed(f"simulation iter{k}/{sim} failed with exit code {code} (see its log)")
        samples = PhaseSamples.from_features([read_features(layout.features(k, sim))])
        if not hasattr(model, "limit_cycle_"):
            model.fit(samples)
        else:
            if not gate.simulated:
                model.actuator_.reset_gamma()
                model.locomotion_.reset_gamma()
            model.partial_fit(samples)
        g = (model.actuator_.online_gamma_, model.locomotion_.online_gamma_)
        opens = gate.record(sim, len(np.unique(samples.group)), *g)
        log.info("iteration %d %s: online Gamma r_dot %.3f, xi %.3f after %d cycles", k, sim, g[0], g[1],
                 gate.cycles)
        if opens:
            break
    test = [read_features(layout.features(k, sim)) for sim in test_sims(s)]
    metrics = IterationMetrics.of(
        evaluate_model(model, test, n_bins=m["phase_bins"]), train_simulations=len(gate.simulated),
        train_cycles=gate.cycles, train_sims=[f"iter{k}/{sim}" for sim in gate.simulated],
        online_gamma_r_dot=gate.gamma_actuator[-1], online_gamma_xi=gate.gamma_locomotion[-1],
        model_params=describe(model))
    save_model(model, layout.model(k))
    metrics.write(layout.metrics(k))
    gate.write(layout.gate(k))
    log.info("iteration %d: %d of %d training simulations (%s), %d cycles", k, len(gate.simulated),
             len(gate.planned), "gated" if gate.stopped_early else "all", gate.cycles)
    return gate
