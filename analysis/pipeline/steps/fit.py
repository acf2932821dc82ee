"""The fit rule's step: the chained model fitted on the training features and scored on the test features."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from analysis.features.extract import read_features
from analysis.model.chained import chained_model_from_config
from analysis.model.data import PhaseSamples
from analysis.model.io import describe, save_model
from analysis.model.metrics import evaluate_model
from analysis.model.order_selection import InputOrderSearch
from fea.core.atomic import write_json_atomic

__all__ = ["fit_iteration"]

log = logging.getLogger(__name__)


def fit_iteration(train: list[str], test: list[str], model_config: dict, out_model: str | Path,
                  out_metrics: str | Path, workers: int | None = None) -> dict:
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
    orders = model_config.get("actuator_input_order", 1)
    selection = None
    if isinstance(orders, (list, tuple)):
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
