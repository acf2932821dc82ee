"""The optimise rule's step: the cycle optimised on the fitted model inside the box."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.features.extract import Features, read_features
from analysis.model.io import load_model
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective, optimise_cycle
from analysis.optimise.trust import DataDistance
from analysis.report.results import Optimum, SampledCycles

__all__ = ["sampled_objective", "write_optimum"]

log = logging.getLogger(__name__)


def sampled_objective(features: list[Features], objective: Objective) -> SampledCycles:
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
    return SampledCycles(best_params=params[best].tolist(), best_F=float(F[best]), best_dx_percent=float(dx[best]),
                         mean_dx_percent=float(dx.mean()), mean_F=float(F.mean()), cycles=int(F.size))


def write_optimum(model_path: str, box_path: str, train: list[str], test: list[str], optimisation: dict,
                  objective: Objective, initial_temperature_C: float, seed: int, iteration: int,
                  out: str | Path, workers: int | None = None) -> Optimum:
    """Optimise the cycle on the iteration's model inside its box; write ``optimum.json``.

    ``optimisation`` is the config section (starts, steps, tolerances, prediction cycles, and the trust
    region ``trust_radius`` / ``trust_bandwidth`` of :mod:`analysis.optimise.trust`, on the training cycles of
    ``train``; off when ``trust_radius`` is None); ``objective`` scores the candidates and the
    sampled cycles. With a trust region ``optimum.json`` records it under ``trust_region``. ``workers``
    processes run the SLSQP starts (default ``optimisation["parallel_starts"]``).
    """
    start = time.perf_counter()
    model = load_model(model_path)
    box = Box.from_json(box_path)
    train_f = [read_features(p) for p in train]
    sampled = sampled_objective(train_f + [read_features(p) for p in test], objective)
    cycle_objective = CycleObjective(model, objective, optimisation["prediction_cycles"], initial_temperature_C)
    trust, trust_doc = None, None
    if optimisation["trust_radius"] is not None:
        points = np.vstack([(f.cycle_params[f.warmup_cycles:] - box.low) / box.width for f in train_f])
        distance = DataDistance(points, optimisation["trust_bandwidth"])
        radius = distance.radius(optimisation["trust_radius"])
        trust = (distance, radius)
        norm = lambda x: (np.asarray(x, dtype=float) - box.low) / box.width  # noqa: E731
        trust_doc = {"bandwidth": distance.bandwidth, "radius_factor": optimisation["trust_radius"],
                     "median_loo_distance": float(np.median(distance.leave_one_out())), "radius": radius,
                     "distance_box_centre": float(distance(np.full(len(box.names), 0.5))),
                     "distance_best_sampled": float(distance(norm(sampled.best_params)))}
    result = optimise_cycle(cycle_objective, box, best_sampled=np.array(sampled.best_params),
                            random_starts=optimisation["random_starts"], fd_step=optimisation["fd_step"],
                            seed=seed + 7919 * iteration, maxiter=optimisation["maxiter"], ftol=optimisation["ftol"],
                            trust=trust, workers=workers or optimisation["parallel_starts"])
    if trust is not None:
        trust_doc["distance_optimum"] = float(trust[0](norm(result.x)))
        log.info("trust region: soft-min distance (bandwidth %g) to the training cycles <= %.4f (%g x the median "
                 "%.4f); optimum at %.4f, box centre %.4f, best sampled cycle %.4f", trust_doc["bandwidth"], radius,
                 trust_doc["radius_factor"], trust_doc["median_loo_distance"], trust_doc["distance_optimum"],
                 trust_doc["distance_box_centre"], trust_doc["distance_best_sampled"])
    centre_F = float(cycle_objective(box.centre[None])[0])
    doc = Optimum(
        names=list(box.names), x=result.x.tolist(), F_pred=result.fun, dx_pred_percent=result.dx_percent,
        t_cycle_h=result.t_cycle_h, **objective.to_mapping(), centre_F_pred=centre_F, sampled=sampled,
        success=result.success, message=result.message, nfev=result.nfev, nit=result.nit,
        starts=[{"label": s.label, "x0": s.x0.tolist(), "x": s.x.tolist(), "fun": s.fun, "success": s.success,
                 "status": s.status, "message": s.message, "nit": s.nit, "nfev": s.nfev} for s in result.starts],
        wall_time_s=time.perf_counter() - start, trust_region=trust_doc)
    doc.write(out)
    log.info("iteration %d optimum %s: F %.4f, dx %.4f %%BL (%d model evaluations; %s)", iteration,
             {k: round(v, 4) for k, v in doc.params.items()}, result.fun, result.dx_percent, result.nfev,
             result.message)
    return doc
