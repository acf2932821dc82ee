"""Measure the model jobs' memory: the fit per sample and the chained prediction per step and candidate.

    python -m benchmarks.perf.model_job_memory [--json docs/model_job_memory.json]

Simulates the swimmer's iteration-0 budget (10 + 2 simulations of 11 cycles on the full box), fits
the swimmer main job's model on 1x, 4x and 12x its samples at window widths 2, 4 and 16, and runs
the optimiser's batched prediction (9 candidates) at 120, 1,200 and 12,000 steps per cycle, each
under :mod:`tracemalloc` after a warm-up call. Prints bytes per sample and per step and candidate,
and the coefficients of :mod:`analysis.pipeline.config.memory` beside them; exits 1 if a measurement exceeds
its coefficient times ``MARGIN``.
"""

from __future__ import annotations

import argparse
import tempfile
import tracemalloc
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.pipeline.config import load_config_files, resolve_runs
from analysis.features.extract import extract_features, write_features
from analysis.pipeline.config.memory import (FIT_BYTES_PER_SAMPLE, FIT_BYTES_PER_SAMPLE_AND_WIDTH, MARGIN,
                                 PREDICTION_BYTES_PER_STEP)
from analysis.model.io import load_model
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective
from analysis.cycle.plan import plan_iteration
from analysis.pipeline.steps.fit import fit_iteration
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES
from fea.core.atomic import write_json_atomic
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer


def _peak(call) -> float:
    call()
    tracemalloc.start()
    try:
        call()
        return float(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.model_job_memory",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="also write the measurements as JSON")
    args = parser.parse_args(argv)
    run = resolve_runs(load_config_files(["config/config.yaml", "config/swimmer.yaml"]))["main"]
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    plans = plan_iteration(box, parameterisation="symmetric", seed=1, iteration=0, n_train=10, n_test=2, cycles=10,
                           warmup_cycles=1, initial_temperature_C=50.0)
    rows: dict = {"fit": [], "prediction": []}
    failed = False
    with tempfile.TemporaryDirectory(prefix="gc_model_memory_") as tmp:
        paths = []
        for plan in plans:
            features = extract_features(simulate_swimmer(plan.schedule, SwimmerSettings()), sim_id=plan.sim_id,
                                        warmup_cycles=1)
            paths.append((str(Path(tmp) / f"{plan.sim_id}.h5"), len(features.time_s)))
            write_features(paths[-1][0], features)
        train = [p for p, _ in paths[:10]]
        test = [p for p, _ in paths[10:]]
        n_train, n_test = sum(n for _, n in paths[:10]), sum(n for _, n in paths[10:])
        print(f"{'job':<12}{'size':>26}{'measured':>14}{'coefficient':>14}")
        for width in (2.0, 4.0, 16.0):
            for reps in (1, 4, 12):
                model = {**run["model"], "window_width": width}
                peak = _peak(lambda: fit_iteration(train * reps, test, model, Path(tmp) / "m.h5", Path(tmp) / "m.json"))
                samples = n_train * reps + n_test
                per, coef = peak / samples, FIT_BYTES_PER_SAMPLE + FIT_BYTES_PER_SAMPLE_AND_WIDTH * width
                failed |= per > MARGIN * coef
                rows["fit"].append({"window_width": width, "samples": samples, "peak_bytes": peak,
                                    "bytes_per_sample": per, "coefficient": coef})
                print(f"{'fit':<12}{f'width {width:g}, {samples} samples':>26}{per:>12.0f} B{coef:>12.0f} B")
        fit_iteration(train, test, run["model"], Path(tmp) / "m.h5", Path(tmp) / "m.json")
        fitted = load_model(Path(tmp) / "m.h5")
        candidates = np.tile([30.5, 55.0, 5.0, 0.5], (9, 1))
        for steps in (120, 1200, 12000):
            fitted.set_params(steps_per_cycle=steps)
            objective = CycleObjective(fitted, Objective(0.05, "symmetric"), prediction_cycles=4,
                                       initial_temperature_C=50.0)
            peak = _peak(lambda: objective(candidates))
            per = peak / (9 * 4 * steps)
            failed |= per > MARGIN * PREDICTION_BYTES_PER_STEP
            rows["prediction"].append({"steps_per_cycle": steps, "candidates": 9, "prediction_cycles": 4,
                                       "peak_bytes": peak, "bytes_per_step": per,
                                       "coefficient": PREDICTION_BYTES_PER_STEP})
            print(f"{'prediction':<12}{f'9 x 4 x {steps} steps':>26}{per:>12.0f} B{PREDICTION_BYTES_PER_STEP:>12.0f} B")
    if args.json is not None:
        write_json_atomic(args.json, rows)
    print("FAILED: a measurement exceeds its coefficient x MARGIN" if failed else "every measurement within its "
          "coefficient x MARGIN")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
