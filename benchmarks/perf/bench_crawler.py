"""Crawler benchmark: the default crawler over the nominal cycle, cost per simulation and per cycle.

Run:  python -m benchmarks.perf.bench_crawler [--cycles 10] [--repeats 3] [--json out.json] [--set key=value ...]

Each repeat runs in its own process (one core; numba's cache warmed by an
untimed first run), so the peak memory it reports (the process's maximum
resident set) is that of one simulation. Reports the median wall and CPU
time of the repeats, and per cycle the steps, Newton iterations and LU
factorisations, and the displacement per cycle (um and % of the body length,
negative: towards bilayer A). The nominal cycle: a 3 h ramp from 50 to 25 C,
a 3 h hold, a 3 h ramp to 55 C, a 3 h hold.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.studies.crawler_design import HOUR, nominal_schedule, parse_value

REPO = Path(__file__).resolve().parents[2]


def one_run(cycles: int, overrides: dict) -> dict:
    from fea.plants.crawler import CrawlerSettings, simulate_crawler

    settings = CrawlerSettings(**{"output_dt_s": 600.0, **overrides})
    wall, cpu = time.perf_counter(), time.process_time()
    record = simulate_crawler(nominal_schedule(cycles), settings)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    x = record.pose[:, 0]
    ends = np.searchsorted(record.time_s, 12 * HOUR * np.arange(cycles + 1) - 1e-6)
    dx = np.diff(x[ends])
    stats = record.solver_stats
    return {"wall_s": wall, "cpu_s": cpu, "peak_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "steps": stats["steps"], "newton_iterations": stats["newton_iterations"],
            "factorisations": stats["factorisations"], "dof": stats["dof"],
            "dx_per_cycle_um": (1e6 * dx).tolist(), "dx_per_cycle_percent": (100 * dx / settings.body_length_m).tolist()}


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.bench_crawler",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", default=None, help="write the results here (atomically)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="crawler settings to change")
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # a single timed run (a child)
    args = parser.parse_args()
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    if args.one:
        print(json.dumps(one_run(args.cycles, overrides)))
        return 0
    child = [sys.executable, "-m", __spec__.name, "--one", "--cycles", str(args.cycles), "--set", *args.set]
    subprocess.run([sys.executable, "-m", __spec__.name, "--one", "--cycles", "1", "--set", *args.set], check=True,
                   capture_output=True, cwd=REPO)  # warm numba's cache
    runs = []
    for k in range(args.repeats):
        out = subprocess.run(child, check=True, capture_output=True, text=True, cwd=REPO).stdout
        runs.append(json.loads(out.strip().splitlines()[-1]))
        print(f"run {k + 1}: {runs[-1]['wall_s']:.1f} s wall, {runs[-1]['cpu_s']:.1f} s CPU, "
              f"{runs[-1]['peak_rss_MB']:.0f} MB", flush=True)
    last = runs[-1]
    summary = {"cycles": args.cycles, "settings_changed": overrides, "repeats": args.repeats, "dof": last["dof"],
               "median_wall_s": statistics.median(r["wall_s"] for r in runs),
               "median_cpu_s": statistics.median(r["cpu_s"] for r in runs),
               "peak_rss_MB": max(r["peak_rss_MB"] for r in runs),
               "per_cycle": {k: last[k] / args.cycles for k in ("steps", "newton_iterations", "factorisations")},
               "dx_per_cycle_um": last["dx_per_cycle_um"], "dx_per_cycle_percent": last["dx_per_cycle_percent"],
               "runs": runs}
    print(json.dumps({k: v for k, v in summary.items() if k != "runs"}, indent=2))
    if args.json:
        from fea.core.atomic import write_json_atomic

        write_json_atomic(args.json, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
