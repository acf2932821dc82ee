"""Run and sweep summaries.

``summary.json`` has, per iteration, a ``results`` part (box, model scores,
sampled displacement, predicted and verified optimum) that depends only on
the config and seed, and an ``execution`` part (cache hits, wall time) that
depends on how the run went; ``final`` is the run's answer, the best verified
optimum of any iteration (usually the last), compared with the iteration-0 box
centre and the best iteration-0 sampled cycle.
Its tables and their Markdown, HTML and RST renderings are in
:mod:`analysis.report.render`.
"""

from __future__ import annotations

import numpy as np

from analysis.features.extract import Features

__all__ = ["iteration_summary", "final_summary"]


def iteration_summary(features: list[Features], notes: list[dict], metrics: dict, box: dict, optimum: dict,
                      verify: dict) -> dict:
    """Summarise one iteration.

    Parameters
    ----------
    features : list of Features
        The sampled (training and test) simulations.
    notes : list of dict
        Provenance notes of every simulation of the iteration, verification runs included.
    metrics, box, optimum, verify : dict
        The iteration's ``metrics.json``, ``box.json``, ``optimum.json`` and ``verify.json``.
    """
    if not features:
        raise ValueError("an iteration summary needs at least one simulation")
    dx = np.concatenate([f.dx_percent[f.warmup_cycles:] for f in features])
    hits = sum(bool(n["cache_hit"]) for n in notes)
    o = verify["optimum"]
    results = {
        "box": {n: [lo, hi] for n, lo, hi in zip(box["names"], box["low"], box["high"])},
        "model": {"gamma_r_dot": metrics["gamma_r_dot"], "gamma_xi": metrics["gamma_xi"],
                  "free_run_dx_rel_error": metrics["free_run"]["rel_error"],
                  "train_simulations": metrics["train_simulations"]},
        "sampled": {
            "simulations": len(features),
            "cycles_simulated": int(sum(f.cycle_params.shape[0] for f in features)),
            "cycles_measured": int(dx.size),
            "dx_percent_per_cycle": {"mean": float(dx.mean()), "min": float(dx.min()), "max": float(dx.max())},
            "best_F": optimum["sampled"]["best_F"],
            "best_params": optimum["sampled"]["best_params"],
        },
        "optimum": {"params": o["params"], "dx_pred_percent": o["dx_pred_percent"],
                    "dx_verified_percent": o["dx_verified_percent"], "dx_rel_error": o["dx_rel_error"],
                    "F_pred": o["F_pred"], "F_verified": o["F_verified"], "t_cycle_h": o["t_cycle_h"]},
    }
    if "centre" in verify:
        results["centre"] = {k: verify["centre"][k] for k in ("F_pred", "F_verified", "dx_verified_percent")}
    execution = {
        "simulations": len(notes),
        "cache": {"hits": hits, "misses": len(notes) - hits},
        "wall_time_s": float(sum(n.get("wall_time_s", 0.0) for n in notes) + metrics.get("fit_time_s", 0.0)
                             + optimum.get("wall_time_s", 0.0)),
    }
    return {"results": results, "execution": execution}


def final_summary(iterations: dict) -> dict:
    """The run's answer, the best verified optimum of any iteration, against the iteration-0 baselines.

    Every iteration's optimum is simulated (verified), so the run's answer is the one that verified best
    (the incumbent, as an optimiser reports its best point so far), not necessarily the last: an iteration
    whose model optimum verifies below an earlier one has not improved on it. Ties go to the earlier
    iteration. ``last`` keeps the last iteration's optimum, its predicted and verified dx, for comparison.

    Parameters
    ----------
    iterations : dict
        Per iteration (keys "0", "1", ...), the ``iteration_summary`` of that iteration.

    Returns
    -------
    dict
        ``iteration`` (the one whose optimum is the answer), its ``params``, ``F_verified``, ``F_pred``,
        ``dx_verified_percent``, ``dx_pred_percent`` (%BL per cycle) and ``dx_rel_error``, the margins in F
        over the best iteration-0 sampled cycle and (when verified) the iteration-0 box centre, and ``last``.
    """
    order = sorted(iterations, key=int)
    first, last_key = iterations[order[0]]["results"], order[-1]
    best = max(order, key=lambda k: (iterations[k]["results"]["optimum"]["F_verified"], -int(k)))
    o = iterations[best]["results"]["optimum"]
    out = {"iteration": int(best), "params": o["params"], "F_verified": o["F_verified"], "F_pred": o["F_pred"],
           "dx_verified_percent": o["dx_verified_percent"], "dx_pred_percent": o["dx_pred_percent"],
           "dx_rel_error": o["dx_rel_error"], "margin_over_best_sampled_F": o["F_verified"] - first["sampled"]["best_F"]}
    if "centre" in first:
        out["margin_over_centre_F"] = o["F_verified"] - first["centre"]["F_verified"]
    last = iterations[last_key]["results"]["optimum"]
    out["last"] = {"iteration": int(last_key), **{k: last[k] for k in (
        "params", "F_verified", "F_pred", "dx_verified_percent", "dx_pred_percent", "dx_rel_error")}}
    return out
