"""Model benchmarks: fit time on 100 training cycles and one 3-cycle chained prediction.

Run:  python -m benchmarks.perf.bench_model [--repeats N]

Medians over repeats in one process; the batch figure shows what the
optimiser gains by predicting many candidates in one call.
"""

from __future__ import annotations

import argparse

import numpy as np

from analysis.cycle.box import Box
from analysis.cycle.plan import plan_iteration
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES
from analysis.features.extract import extract_features
from analysis.model.chained import ChainedModel
from analysis.model.data import PhaseSamples
from benchmarks.perf.timing import timed
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.bench_model", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    plans = plan_iteration(box, parameterisation="symmetric", seed=20261214, iteration=0, n_train=10, n_test=0,
                           cycles=10, warmup_cycles=1, initial_temperature_C=50.0)
    settings = SwimmerSettings()
    feats = [extract_features(simulate_swimmer(p.schedule, settings), warmup_cycles=1) for p in plans]
    samples = PhaseSamples.from_features(feats)
    fit = timed(lambda: ChainedModel().fit(samples), args.repeats)["median_s"]
    model = ChainedModel().fit(samples)
    cycles = np.tile(box.centre, (3, 1))
    one = timed(lambda: model.simulate(cycles, "symmetric", 50.0), args.repeats * 5)["median_s"]
    batch = np.tile(cycles, (13, 1, 1))  # 1 + 2 x 6 finite-difference candidates
    many = timed(lambda: model.simulate(batch, "symmetric", 50.0), args.repeats * 5)["median_s"]
    print(f"fit, 100 cycles ({samples.n} samples, {model.n_windows} windows): median {fit:.3f} s")
    print(f"chained prediction, 3 cycles x {model.steps_per_cycle} steps: median {one * 1e3:.2f} ms")
    print(f"chained prediction, batch of 13 candidates: median {many * 1e3:.2f} ms "
          f"({many / one / 13:.2f} of 13 single calls)")


if __name__ == "__main__":
    main()
