"""Foundation benchmarks: swimmer simulation, cache lookup and workflow overhead per job.

Run:  python -m benchmarks.perf.bench_foundation [--repeats N] [--json OUT]

Reports medians (and min/max) of repeated runs, measured in this one process,
because the machine is shared and noisy. Nothing here is a test.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box, sample_cycles
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES, build_schedule
from benchmarks.perf.timing import timed
from fea.cache import SimulationCache, cache_key, simulate_cached
from fea.core.atomic import write_json_atomic
from fea.plants.registry import get_plant
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer

REPO = Path(__file__).resolve().parents[2]


def ten_cycle_schedule():
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    params = np.vstack([box.centre, sample_cycles(box, 10, np.random.default_rng(0))])
    return build_schedule(params, "symmetric", 50.0)


def workflow_overhead(repeats: int) -> dict:
    """Wall time of the tiny workflow from an empty cache, per job, against in-process work."""
    walls, jobs = [], 0
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            for name in ("Snakefile", "workflow", "config"):
                src = REPO / name
                (shutil.copytree if src.is_dir() else shutil.copy)(src, Path(tmp) / name)
            start = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                                  "--configfile", "config/test.yaml", "--cores", "1",
                                  "--quiet", "host"],  # the profile hides the "Finished jobid" lines counted here
                                 cwd=tmp, capture_output=True, text=True, check=True)
            walls.append(time.perf_counter() - start)
            jobs = sum(1 for line in (out.stdout + out.stderr).splitlines() if line.startswith("Finished jobid"))
    wall = statistics.median(walls)
    return {"median_wall_s": wall, "jobs": jobs, "median_s_per_job": wall / jobs, "cores": 1, "repeats": repeats}


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.bench_foundation",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    schedule = ten_cycle_schedule()
    settings = SwimmerSettings()
    results = {"swimmer_10_cycles": timed(lambda: simulate_swimmer(schedule, settings), args.repeats)}
    canonical = get_plant("swimmer").canonical_settings({})
    results["cache_key"] = timed(lambda: cache_key("swimmer", canonical, schedule), args.repeats * 10)
    with tempfile.TemporaryDirectory() as tmp:
        cache = SimulationCache(tmp)
        record, _ = simulate_cached("swimmer", {}, schedule, cache)
        results["cache_hit_load"] = timed(lambda: cache.load(record.key), args.repeats * 10)
        results["cache_miss_lookup"] = timed(lambda: cache.load("0" * 64), args.repeats * 10)
        results["cli_simulate_hit"] = timed(lambda: subprocess.run(
            [sys.executable, "-m", "fea", "simulate", "--plant", "swimmer", "--settings", "/dev/null",
             "--schedule", _write_schedule(tmp, schedule), "--out", f"{tmp}/R.h5", "--cache", tmp],
            check=True, capture_output=True), args.repeats)
    results["workflow_tiny"] = workflow_overhead(max(1, args.repeats // 3))
    for name, r in results.items():
        if "median_s" in r:
            print(f"{name:22s} median {r['median_s'] * 1e3:9.3f} ms  (min {r['min_s'] * 1e3:.3f}, "
                  f"max {r['max_s'] * 1e3:.3f}, n={r['repeats']})")
    w = results["workflow_tiny"]
    print(f"{'workflow_tiny':22s} {w['median_wall_s']:.2f} s for {w['jobs']} jobs on 1 core: "
          f"{w['median_s_per_job'] * 1e3:.0f} ms per job")
    if args.json:
        write_json_atomic(args.json, results, sort_keys=False)


def _write_schedule(tmp: str, schedule) -> str:
    path = Path(tmp) / "W.json"
    if not path.exists():
        write_json_atomic(path, schedule.to_json_dict(), indent=None, sort_keys=False)
    return str(path)


if __name__ == "__main__":
    main()
