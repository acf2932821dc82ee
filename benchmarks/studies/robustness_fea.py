"""Robustness sweep of the FE bilayer over the full six-parameter waveform box.

Run:  python -m benchmarks.studies.robustness_fea [--cycles-per-run 2] [--runs 100] [--seed 0] [--plant crawler]

Every run draws its cycles uniformly from the full box (``analysis.cycle.waveforms``
defaults). The first runs are the corners that stress the solver most: both
ramp fractions at 1/32 with 20 <-> 65 C jumps, and the failing examples of
the FE second-pass issue. Reports failures (with their messages), steps,
Newton iterations and wall time per cycle (median and max). Exits 1 if any
run fails. ``--plant crawler`` runs the default crawler instead of the
bilayer (``--problem``, ``--nx`` and ``--mixing`` are the bilayer's).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from analysis.cycle.waveforms import DEFAULT_FULL_RANGES, ETA_MIN, SIX, build_schedule
from fea.core.errors import ConvergenceError
from fea.core.schedule import Schedule
from fea.plants.hydrogel import HydrogelSettings, simulate_hydrogel

EXTREMES = [
    [20.0, 2.0, ETA_MIN, 65.0, 0.5, ETA_MIN],  # fastest, largest jumps
    [41.0, 8.0, ETA_MIN, 45.0, 3.0, ETA_MIN],  # smallest swing, sharp ramps
    [20.0, 8.0, 1.0, 65.0, 0.5, ETA_MIN],
    [20.0, 2.0, ETA_MIN, 65.0, 3.0, 1.0],
]


def issue_examples() -> list[Schedule]:
    """The two cycles that failed before the second pass."""
    h = 3600.0
    jump = Schedule([0, 900, 3 * h, 3 * h + 900, 6 * h], [50, 20, 20, 65, 65])
    optimum = build_schedule([[20.0, 65.0, 5.96, 0.034]] * 2, "symmetric", 50.0)
    return [jump, optimum]


def random_cycles(rng: np.random.Generator, n: int) -> np.ndarray:
    low = np.array([DEFAULT_FULL_RANGES[k][0] for k in SIX])
    high = np.array([DEFAULT_FULL_RANGES[k][1] for k in SIX])
    return low + (high - low) * rng.random((n, len(SIX)))


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.robustness_fea",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--cycles-per-run", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--nx", type=int, default=None, help="override the default mesh along the length")
    parser.add_argument("--problem", default="bilayer", help="hydrogel problem (free_block: 1 mm x 0.1 mm pNIPAM)")
    parser.add_argument("--mixing", default=None, help="pointwise or projected mixing energy (default: the plant's)")
    parser.add_argument("--viscosity", type=float, default=None,
                        help="volume viscosity, Pa s (default: the plant's volume_viscosity_Pa_s)")
    parser.add_argument("--plant", default="hydrogel", choices=["hydrogel", "crawler"],
                        help="the bilayer test problem (hydrogel) or the default crawler")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    extra = {} if args.nx is None else {"nx": args.nx}
    if args.problem == "free_block":
        extra = {"length_m": 1e-3, "active_thickness_m": 1e-4, "nx": 8, **extra}
    if args.mixing is not None:
        extra["mixing"] = args.mixing
    if args.viscosity is not None:
        extra["volume_viscosity_Pa_s"] = args.viscosity
    if args.plant == "crawler":
        from fea.plants.crawler import CrawlerSettings, simulate_crawler

        simulate = simulate_crawler
        settings = CrawlerSettings(output_dt_s=600.0, **({} if args.viscosity is None else
                                                          {"volume_viscosity_Pa_s": args.viscosity}))
    else:
        simulate = simulate_hydrogel
        settings = HydrogelSettings(problem=args.problem, **extra)
    schedules = issue_examples()
    for k in range(args.runs):
        cycles = (np.array([EXTREMES[k]] * args.cycles_per_run) if k < len(EXTREMES)
                  else random_cycles(rng, args.cycles_per_run))
        schedules.append(build_schedule(cycles, "six", 50.0))
    failures, per_cycle, steps, iterations = [], [], [], []
    for j, schedule in enumerate(schedules):
        n_cycles = max(1, len(schedule.cycle_start_s))
        start = time.perf_counter()
        try:
            stats = simulate(schedule, settings).solver_stats
        except ConvergenceError as exc:
            failures.append((j, str(exc)[:300]))
            print(f"run {j}: FAILED {str(exc)[:200]}", flush=True)
            continue
        wall = time.perf_counter() - start
        per_cycle.append(wall / n_cycles)
        steps.append(stats["steps"] / n_cycles)
        iterations.append(stats["newton_iterations"] / n_cycles)
        print(f"run {j}: ok, {wall:.1f} s, {stats['steps']} steps, {stats['newton_iterations']} Newton iterations, "
              f"{stats['factorisations']} factorisations, smallest step {stats['smallest_step_s']:.3g} s", flush=True)
    print(f"\n{len(schedules)} runs, {len(failures)} failures")
    if per_cycle:
        print(f"per cycle: wall median {statistics.median(per_cycle):.2f} s (max {max(per_cycle):.2f}), "
              f"steps median {statistics.median(steps):.0f} (max {max(steps):.0f}), "
              f"Newton iterations median {statistics.median(iterations):.0f} (max {max(iterations):.0f})")
    for j, msg in failures:
        print(f"  run {j}: {msg}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
