"""Which actuator terms does a plant need? Cross-validated and held-out Gammas of model variants.

Run (on an iteration's features, e.g. the crawler main job's iteration 0):
    python -m benchmarks.studies.actuator_terms results/main/iter0/features [--folds 5] [--json out.json]

The training simulations (``train*.h5``) are split into ``--folds`` groups of
whole simulations; each variant is fitted on the others and scored on the held-out
group (one-step Gamma of ``r_dot`` and the chained Gamma of ``xi``). The mean over
folds chooses a variant; the test simulations (``test*.h5``) then give its
held-out Gammas and free-run displacement error, as the pipeline's metrics do.
Its numbers are in docs/model.md, "The actuator model on the crawler".
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from analysis.model.chained import ChainedModel
from analysis.features.extract import read_features
from analysis.model.metrics import free_run_errors, one_step_gammas
from analysis.model.local import ActuatorModel, LocomotionModel
from analysis.model.data import PhaseSamples
from fea.core.atomic import write_text_atomic

log = logging.getLogger("actuator_terms")

# (input order, input rate, windows, width, Fourier order)
VARIANTS = [(1, False, 48, 2.0, 16), (1, True, 48, 2.0, 16), (2, False, 48, 4.0, 23), (2, True, 48, 2.0, 16),
            (2, True, 48, 3.0, 23), (2, True, 48, 4.0, 23), (2, True, 96, 4.0, 24), (3, True, 48, 3.0, 23),
            (3, True, 48, 4.0, 23), (3, True, 96, 4.0, 24), (4, True, 48, 4.0, 23)]


def model_of(order: int, rate: bool, windows: int, width: float, fourier: int) -> ChainedModel:
    common = dict(n_windows=windows, window_width=width, coefficient_order=fourier)
    return ChainedModel(actuator=ActuatorModel(**common, input_order=order, input_rate=rate),
                        locomotion=LocomotionModel(**common))


def evaluate(variant: tuple, train: list, test: list, folds: int) -> dict:
    groups = np.array_split(np.arange(len(train)), folds)
    cv = []
    for held in groups:
        fit = [f for i, f in enumerate(train) if i not in set(held)]
        model = model_of(*variant).fit(PhaseSamples.from_features(fit))
        cv.append(one_step_gammas(model, PhaseSamples.from_features([train[i] for i in held])))
    model = model_of(*variant).fit(PhaseSamples.from_features(train))
    held_out = one_step_gammas(model, PhaseSamples.from_features(test))
    free = free_run_errors(model, test)
    return {"input_order": variant[0], "input_rate": variant[1], "n_windows": variant[2],
            "window_width": variant[3], "coefficient_order": variant[4],
            "cv_gamma_r_dot": float(np.mean([c["gamma_r_dot"] for c in cv])),
            "cv_gamma_xi": float(np.mean([c["gamma_xi"] for c in cv])),
            "test_gamma_r_dot": held_out["gamma_r_dot"], "test_gamma_xi": held_out["gamma_xi"],
            "test_gamma_xi_measured_r_dot": held_out["gamma_xi_measured_r_dot"],
            "free_run_rel_error": free["rel_error"]}


def read_train_test(folder: Path, folds: int) -> tuple[list, list] | None:
    """The ``train*.h5`` and ``test*.h5`` features of an iteration folder, or ``None`` (logged) if there are
    fewer training files than ``folds`` or no test file."""
    train = [read_features(p) for p in sorted(folder.glob("train*.h5"))]
    test = [read_features(p) for p in sorted(folder.glob("test*.h5"))]
    if len(train) < folds or not test:
        log.error("%s: need at least --folds = %d training and 1 test features file, found %d and %d",
                  folder, folds, len(train), len(test))
        return None
    return train, test


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.actuator_terms",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("features", type=Path, help="folder with train*.h5 and test*.h5 features")
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    loaded = read_train_test(args.features, args.folds)
    if loaded is None:
        return 2
    train, test = loaded
    rows = []
    log.info("order rate windows width fourier | CV r_dot   xi | test r_dot   xi | free-run")
    for variant in VARIANTS:
        row = evaluate(variant, train, test, args.folds)
        rows.append(row)
        log.info("%5d %4s %7d %5.1f %7d | %8.3f %5.3f | %10.3f %5.3f | %6.1f %%", *variant[:2], *variant[2:],
                 row["cv_gamma_r_dot"], row["cv_gamma_xi"], row["test_gamma_r_dot"], row["test_gamma_xi"],
                 100 * row["free_run_rel_error"])
    best = max(rows, key=lambda r: r["cv_gamma_r_dot"] + r["cv_gamma_xi"])
    log.info("best by cross-validation (sum of the two Gammas): order %d, rate %s, %d windows, width %g, "
             "Fourier order %d", best["input_order"], best["input_rate"], best["n_windows"], best["window_width"],
             best["coefficient_order"])
    if args.json:
        write_text_atomic(args.json, json.dumps({"features": str(args.features), "variants": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
