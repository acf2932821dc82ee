"""The optimiser's trust region, offline: predicted optima with and without it on one iteration's data.

Run on an iteration folder of a run (``box.json``, ``features/train*.h5``, ``features/test*.h5``):
    python -m benchmarks.studies.optimiser_trust results/main/iter0 [--orders 2 4] [--radii 0.8 1.0 1.2] \\
        [--json out.json]

For each actuator input order the model of config/config.yaml (the crawler's) is fitted on
the training simulations, then :func:`analysis.optimise.slsqp.optimise_cycle` runs with the config's
optimisation settings, once without a trust region and once per radius factor
(:mod:`analysis.optimise.trust`: soft-min box-normalised distance to the training cycles, bandwidth
``--bandwidth``, in units of their median leave-one-out distance). It prints each optimum's
parameters, predicted dx and F, and its distance to the data; a verification simulation then
tells which prediction holds.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.model.chained import chained_model_from_config
from analysis.pipeline.config import load_config_files, resolve_runs
from analysis.features.extract import read_features
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective, optimise_cycle
from analysis.model.data import PhaseSamples
from analysis.pipeline.steps.optimise import sampled_objective
from analysis.optimise.trust import DataDistance
from fea.core.atomic import write_text_atomic

log = logging.getLogger("optimiser_trust")
ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.optimiser_trust",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("iteration", type=Path, help="an iteration folder: box.json and features/")
    parser.add_argument("--orders", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--radii", type=float, nargs="+", default=[1.0])
    parser.add_argument("--bandwidth", type=float, default=0.2)
    parser.add_argument("--skip-free", action="store_true", help="only the trust-region runs")
    parser.add_argument("--config", type=Path, nargs="+",
                        default=[ROOT / "config" / "config.yaml"])
    parser.add_argument("--iteration-index", type=int, default=0, help="k of iter<k> (seeds the Halton starts)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    run = next(iter(resolve_runs(load_config_files(args.config)).values()))
    opt, wf = run["optimisation"], run["waveform"]
    objective = Objective(opt["lambda_percent_per_h"], wf["parameterisation"])
    box = Box.from_json(args.iteration / "box.json")
    train = [read_features(p) for p in sorted((args.iteration / "features").glob("train*.h5"))]
    test = [read_features(p) for p in sorted((args.iteration / "features").glob("test*.h5"))]
    sampled = sampled_objective(train + test, objective)
    points = np.vstack([(f.cycle_params[f.warmup_cycles:] - box.low) / box.width for f in train])
    distance = DataDistance(points, args.bandwidth)
    median = float(np.median(distance.leave_one_out()))
    log.info("%d training cycles; median leave-one-out distance (bandwidth %g) %.3f; box centre %.3f, "
             "best sampled %.3f (measured F %.3f)", len(points), args.bandwidth, median,
             distance(np.full(len(box.names), 0.5)),
             distance((np.array(sampled["best_params"]) - box.low) / box.width), sampled["best_F"])
    rows = []
    for order in args.orders:
        model = chained_model_from_config(run["model"], input_order=order).fit(PhaseSamples.from_features(train))
        cycle_objective = CycleObjective(model, objective, opt["prediction_cycles"], wf["initial_temperature_C"])
        for factor in ([] if args.skip_free else [None]) + list(args.radii):
            trust = None if factor is None else (distance, distance.radius(factor))
            res = optimise_cycle(cycle_objective, box, best_sampled=np.array(sampled["best_params"]),
                                 random_starts=opt["random_starts"], fd_step=opt["fd_step"],
                                 seed=run["seed"] + 7919 * args.iteration_index, maxiter=opt["maxiter"],
                                 ftol=opt["ftol"], trust=trust)
            d = float(distance((res.x - box.low) / box.width))
            row = {"order": order, "radius_factor": factor, "radius": None if trust is None else trust[1],
                   "params": dict(zip(box.names, res.x.tolist())), "dx_pred_percent": res.dx_percent,
                   "F_pred": res.fun, "distance": d, "distance_factor": d / median,
                   "centre_F_pred": float(cycle_objective(box.centre[None])[0])}
            row["starts"] = [{"label": st.label, "fun": st.fun, "success": st.success, "nit": st.nit,
                              "message": st.message} for st in res.starts]
            row["nfev"] = res.nfev
            rows.append(row)
            log.info("order %d, trust %s: F %.3f, dx %.3f %%BL at %s; distance %.3f (%.2f x median); centre F %.3f; "
                     "%d model evaluations, %d of %d starts converged",
                     order, "off" if factor is None else f"{factor:g} x", res.fun, res.dx_percent,
                     {k: round(v, 3) for k, v in row["params"].items()}, d, d / median, row["centre_F_pred"], res.nfev,
                     sum(st.success for st in res.starts), len(res.starts))
    if args.json:
        write_text_atomic(args.json, json.dumps({"iteration": str(args.iteration), "median_loo_distance": median,
                                                 "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
