"""The per-iteration choice of the actuator's input order: the CV table of the fit step, and the held-out check.

Run on an iteration's features (``train*.h5`` and ``test*.h5``), e.g. the crawler main job's:
    python -m benchmarks.studies.model_input_order results/main/iter0/features [--orders 2 3 4] [--folds 5] \\
        [--json out.json]

The model is config/config.yaml's (the crawler's) ``model`` section with the listed candidate
orders; :class:`analysis.model.order_selection.InputOrderSearch` (what ``analysis.pipeline.steps.fit.fit_iteration`` runs
when ``model.actuator_input_order`` is a list) cross-validates them over whole training simulations
and refits the chosen one. For comparison each candidate is also fitted on all training simulations
and scored on the held-out test simulations (which the fit step never sees).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from analysis.model.chained import chained_model_from_config
from analysis.model.data import PhaseSamples
from analysis.model.metrics import free_run_errors, one_step_gammas
from analysis.model.order_selection import InputOrderSearch
from analysis.pipeline.config import load_config_files, resolve_runs
from benchmarks.studies.actuator_terms import read_train_test
from fea.core.atomic import write_text_atomic

log = logging.getLogger("model_input_order")
ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.model_input_order",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("features", type=Path, help="folder with train*.h5 and test*.h5 features")
    parser.add_argument("--orders", type=int, nargs="+", default=[2, 3, 4])
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--config", type=Path, nargs="+",
                        default=[ROOT / "config" / "config.yaml"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    loaded = read_train_test(args.features, args.folds)
    if loaded is None:
        return 2
    train, test = loaded
    model_cfg = next(iter(resolve_runs(load_config_files(args.config)).values()))["model"]
    search = InputOrderSearch(chained_model_from_config(model_cfg, input_order=args.orders[0]), args.orders,
                              args.folds).fit(train)
    table = search.cv_table()
    test_samples = PhaseSamples.from_features(test)
    log.info("order | CV r_dot   xi  score | test r_dot   xi | free-run")
    for row in table["table"]:
        model = (search.best_model_ if row["order"] == search.order_ else
                 chained_model_from_config(model_cfg, input_order=row["order"]).fit(PhaseSamples.from_features(train)))
        g = one_step_gammas(model, test_samples)
        row.update({"test_gamma_r_dot": g["gamma_r_dot"], "test_gamma_xi": g["gamma_xi"],
                    "free_run_rel_error": free_run_errors(model, test)["rel_error"]})
        log.info("%5d | %7.3f %5.3f %6.3f | %10.3f %5.3f | %6.1f %%%s", row["order"], row["cv_gamma_r_dot"],
                 row["cv_gamma_xi"], row["score"], row["test_gamma_r_dot"], row["test_gamma_xi"],
                 100 * row["free_run_rel_error"], "  <- chosen" if row["order"] == search.order_ else "")
    if args.json:
        write_text_atomic(args.json, json.dumps({"features": str(args.features), **table}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
