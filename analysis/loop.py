"""File-level steps of the optimisation loop: boxes, optimisation, verification runs.

Iteration ``k`` reads iteration ``k - 1``'s box and optimum; the numerics
live in :mod:`analysis.optimise` and :mod:`analysis.chained`.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from analysis.box import Box
from analysis.config import full_box, initial_box
from analysis.features import Features, read_features
from analysis.model_io import load_model
from analysis.optimise import CycleObjective, optimise_cycle, shrink_box
from analysis.waveforms import build_schedule, cycle_time_h
from fea.core.atomic import read_json, write_json_atomic

__all__ = ["sampled_objective", "write_iteration_box", "write_optimum", "write_periodic_schedule",
           "write_verification", "progress_line"]

log = logging.getLogger(__name__)


def sampled_objective(features: list[Features], lam: float, parameterisation: str) -> dict:
    """Measured ``F = dx - lambda t_cycle`` of every sampled cycle after the warm-up, and the best one."""
    F, dx, params = [], [], []
    for f in features:
        p = f.cycle_params[f.warmup_cycles:]
        d = f.dx_percent[f.warmup_cycles:]
        F.append(d - lam * cycle_time_h(p, parameterisation))
        dx.append(d)
        params.append(p)
    F, dx, params = np.concatenate(F), np.concatenate(dx), np.vstack(params)
    best = int(np.argmax(F))
    return {"best_params": params[best].tolist(), "best_F": float(F[best]), "best_dx_percent": float(dx[best]),
            "mean_dx_percent": float(dx.mean()), "mean_F": float(F.mean()), "cycles": int(F.size)}


def write_iteration_box(waveform: dict, iteration: int, out: str | Path, previous_box: str | None = None,
                        previous_optimum: str | None = None, shrink_factor: float | None = None) -> None:
    """Iteration 0: the configured initial box. Later: the previous box shrunk around its optimum."""
    if iteration == 0:
        box = initial_box(waveform)
    else:
        if previous_box is None or previous_optimum is None or shrink_factor is None:
            raise ValueError(f"iteration {iteration} needs the previous box, optimum and the shrink factor")
        old = Box.from_json(previous_box)
        x = np.array(read_json(previous_optimum)["x"])
        box = shrink_box(old, x, shrink_factor, full_box(waveform))
    box.to_json(out)
    log.info("iteration %d box %s", iteration, box.to_mapping())


def write_optimum(model_path: str, box_path: str, train: list[str], test: list[str], optimisation: dict,
                  waveform: dict, seed: int, iteration: int, out: str | Path) -> dict:
    """Optimise the cycle on the iteration's model inside its box; write ``optimum.json``."""
    start = time.perf_counter()
    model = load_model(model_path)
    box = Box.from_json(box_path)
    par = waveform["parameterisation"]
    lam = optimisation["lambda_percent_per_h"]
    sampled = sampled_objective([read_features(p) for p in train + test], lam, par)
    objective = CycleObjective(model, par, lam, optimisation["prediction_cycles"], waveform["initial_temperature_C"])
    result = optimise_cycle(objective, box, best_sampled=np.array(sampled["best_params"]),
                            random_starts=optimisation["random_starts"], fd_step=optimisation["fd_step"],
                            seed=seed + 7919 * iteration, maxiter=optimisation["maxiter"], ftol=optimisation["ftol"])
    centre_F = float(objective(box.centre[None])[0])
    doc = {
        "names": list(box.names),
        "x": result.x.tolist(),
        "params": dict(zip(box.names, result.x.tolist())),
        "F_pred": result.F,
        "dx_pred_percent": result.dx_percent,
        "t_cycle_h": result.t_cycle_h,
        "lambda_percent_per_h": lam,
        "centre_F_pred": centre_F,
        "sampled": sampled,
        "starts": [{"label": s.label, "x0": s.x0.tolist(), "x": s.x.tolist(), "F_pred": s.F, "success": s.success,
                    "message": s.message, "iterations": s.iterations} for s in result.starts],
        "model_evaluations": result.evaluations,
        "wall_time_s": time.perf_counter() - start,
    }
    write_json_atomic(out, doc, indent=1)
    log.info("iteration %d optimum %s: F %.4f, dx %.4f %%BL (%d model evaluations)", iteration,
             {k: round(v, 4) for k, v in doc["params"].items()}, result.F, result.dx_percent, result.evaluations)
    return doc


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


def _verified(features: Features, lam: float, parameterisation: str) -> dict:
    dx = features.dx_percent[features.warmup_cycles:]
    t = float(cycle_time_h(features.cycle_params[:1], parameterisation)[0])
    return {"dx_verified_percent": float(dx.mean()), "dx_verified_per_cycle": dx.tolist(),
            "F_verified": float(dx.mean() - lam * t), "t_cycle_h": t}


def write_verification(optimum_path: str, optimum_features: str, optimisation: dict, waveform: dict,
                       out: str | Path, centre_features: str | None = None) -> dict:
    """Put the simulated (verified) displacement beside the predicted one; write ``verify.json``."""
    opt = read_json(optimum_path)
    lam = opt["lambda_percent_per_h"]
    par = waveform["parameterisation"]
    doc = {"optimum": {"params": opt["params"], "dx_pred_percent": opt["dx_pred_percent"], "F_pred": opt["F_pred"],
                       **_verified(read_features(optimum_features), lam, par)}}
    o = doc["optimum"]
    o["dx_rel_error"] = abs(o["dx_pred_percent"] / o["dx_verified_percent"] - 1) if o["dx_verified_percent"] else None
    if centre_features is not None:
        doc["centre"] = {"F_pred": opt["centre_F_pred"], **_verified(read_features(centre_features), lam, par)}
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
