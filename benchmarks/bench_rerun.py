"""Fast cached reruns: CLI start-up medians and the wall time of a fully cached main-job rerun.

1. Start-up: median wall time of ``--repeats`` runs each of
   ``python -m analysis schedule --cycle ...``, ``python -m fea simulate`` on a
   cache hit and ``python -m analysis features`` (the three commands of every
   simulation job).
2. Cached rerun: the workflow is copied to ``--workdir`` and run once to fill
   the cache (skipped when the folder already holds a finished run), then
   ``results/`` and ``logs/`` are removed and the rerun is timed; every
   simulation must be a cache hit.

Examples
--------
::

    python benchmarks/bench_rerun.py                                  # default config (a clean run first)
    python benchmarks/bench_rerun.py --configfile config/test.yaml    # tiny config
    python benchmarks/bench_rerun.py --skip-rerun                     # start-up medians only
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from workdir import copy_workflow

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default"]


def wall(cmd: list[str], cwd: Path) -> float:
    """Wall time of one command, in seconds; raise if it fails."""
    start = time.perf_counter()
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {out.returncode}: {out.stderr[-2000:]}")
    return elapsed


def startup_medians(repeats: int, scratch: Path) -> dict[str, float]:
    """Median wall time of each CLI, in seconds (the first, cold run is discarded)."""
    py = sys.executable
    schedule, settings, record = scratch / "W.json", scratch / "S.yaml", scratch / "R.h5"
    settings.write_text("")
    commands = {
        "analysis schedule": [py, "-m", "analysis", "schedule", "--cycle", "30.5", "55", "5", "0.515625",
                              "--cycles", "5", "--out", str(schedule)],
        "fea simulate (cache hit)": [py, "-m", "fea", "simulate", "--plant", "swimmer", "--settings", str(settings),
                                     "--schedule", str(schedule), "--out", str(record), "--cache",
                                     str(scratch / "cache")],
        "analysis features": [py, "-m", "analysis", "features", "--record", str(record), "--out",
                              str(scratch / "F.h5"), "--warmup-cycles", "1"],
    }
    medians = {}
    for name, cmd in commands.items():
        wall(cmd, REPO)  # cold: fills the cache, warms the page cache
        medians[name] = statistics.median(wall(cmd, REPO) for _ in range(repeats))
    return medians


def cached_rerun(workdir: Path, configfiles: list[str]) -> dict:
    """Fill the cache with one run (unless ``workdir`` holds one), then time the rerun after ``rm -rf results``."""
    copy_workflow(workdir)
    extra = ["--configfile", *configfiles] if configfiles else []
    fill_s = None
    if not list((workdir / "results").glob("*/summary.json")):
        fill_s = wall(SNAKEMAKE + extra, workdir)
    shutil.rmtree(workdir / "results", ignore_errors=True)
    shutil.rmtree(workdir / "logs", ignore_errors=True)
    start, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(SNAKEMAKE + extra, cwd=workdir, capture_output=True, text=True)
    rerun_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the rerun and all its jobs: on a busy machine a fairer figure than the wall time
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if out.returncode != 0:
        raise RuntimeError(f"the cached rerun failed: {out.stderr[-3000:]}")
    notes = [json.loads(p.read_text()) for p in (workdir / "results").glob("*/iter*/records/*.json")]
    return {"fill_run_s": fill_s, "cached_rerun_s": rerun_s, "cached_rerun_cpu_s": cpu_s, "simulations": len(notes),
            "cache_hits": sum(n["cache_hit"] for n in notes),
            "console_lines": len((out.stdout + out.stderr).splitlines())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs per CLI median (default 7)")
    parser.add_argument("--configfile", nargs="+", default=[], help="config files passed to snakemake")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="workflow copy to run in (reused: a finished run there skips the fill run)")
    parser.add_argument("--skip-rerun", action="store_true", help="only the CLI start-up medians")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures as JSON")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory() as scratch:
        result = {"startup_median_s": startup_medians(args.repeats, Path(scratch))}
    for name, seconds in result["startup_median_s"].items():
        print(f"{name:28s} median {seconds:.3f} s ({args.repeats} runs)", flush=True)
    if not args.skip_rerun:
        workdir = args.workdir or Path(tempfile.mkdtemp(prefix="gelcrawl-rerun-"))
        workdir.mkdir(parents=True, exist_ok=True)
        result["rerun"] = r = cached_rerun(workdir, args.configfile)
        if r["fill_run_s"] is not None:
            print(f"clean run (fills the cache)   {r['fill_run_s']:.1f} s", flush=True)
        print(f"cached rerun after rm -rf results: {r['cached_rerun_s']:.1f} s wall, "
              f"{r['cached_rerun_cpu_s']:.1f} s CPU, {r['cache_hits']}/{r['simulations']} "
              f"cache hits, {r['console_lines']} console lines ({workdir})", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
