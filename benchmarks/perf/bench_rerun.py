"""Fast cached reruns: CLI start-up medians and the wall time of a fully cached main-job rerun.

1. Start-up: median wall time of ``--repeats`` runs each of
   ``python -m analysis schedule --cycle ...``, ``python -m fea simulate`` on a
   cache hit, ``python -m analysis features`` (the three steps of every
   simulation job) and ``python -m analysis simulation-job`` on a cache hit
   (the three in one process, as the workflow runs them).
2. Cached rerun: the workflow is copied to ``--workdir`` and run once to fill
   the cache (skipped when the folder already holds a finished run), then
   ``--rerun-repeats`` times ``results/`` and ``logs/`` are removed and the
   rerun is timed (wall, and CPU of Snakemake and all its jobs); every
   simulation must be a cache hit. The medians are reported.

Examples
--------
::

    python -m benchmarks.perf.bench_rerun                                # default config (a clean run first)
    python -m benchmarks.perf.bench_rerun --configfile config/test.yaml  # tiny config
    python -m benchmarks.perf.bench_rerun --skip-rerun                   # start-up medians only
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

from analysis.pipeline.workdir import copy_workflow
from fea.core.atomic import write_json_atomic, write_text_atomic

REPO = Path(__file__).resolve().parents[2]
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
    write_text_atomic(settings, "")
    commands = {
        "analysis schedule": [py, "-m", "analysis", "schedule", "--cycle", "30.5", "55", "5", "0.515625",
                              "--cycles", "5", "--out", str(schedule)],
        "fea simulate (cache hit)": [py, "-m", "fea", "simulate", "--plant", "swimmer", "--settings", str(settings),
                                     "--schedule", str(schedule), "--out", str(record), "--cache",
                                     str(scratch / "cache")],
        "analysis features": [py, "-m", "analysis", "features", "--record", str(record), "--out",
                              str(scratch / "F.h5"), "--warmup-cycles", "1"],
        "analysis simulation-job (hit)": [py, "-m", "analysis", "simulation-job", "--schedule", str(schedule),
                                          "--sim-id", "train00", "--plant", "swimmer", "--settings", str(settings),
                                          "--cache", str(scratch / "cache"), "--record", str(scratch / "R2.h5"),
                                          "--provenance", str(scratch / "R2.json"), "--features",
                                          str(scratch / "F2.h5"), "--warmup-cycles", "1"],
    }
    medians = {}
    for name, cmd in commands.items():
        wall(cmd, REPO)  # cold: fills the cache, warms the page cache
        medians[name] = statistics.median(wall(cmd, REPO) for _ in range(repeats))
    return medians


def cached_rerun(workdir: Path, configfiles: list[str], repeats: int = 1) -> dict:
    """Fill the cache with one run (unless ``workdir`` holds one), then time ``repeats`` reruns after
    ``rm -rf results``.

    Returns
    -------
    dict
        ``fill_run_s`` and ``fill_run_console_lines`` (None if skipped), the medians ``cached_rerun_s`` and
        ``cached_rerun_cpu_s``, every trial under ``trials``, and the last trial's ``simulations``,
        ``cache_hits`` and ``console_lines``.
    """
    if repeats < 1:
        raise ValueError(f"repeats = {repeats}: at least one rerun is needed")
    copy_workflow(workdir)
    extra = ["--configfile", *configfiles] if configfiles else []
    fill_s = fill_lines = None
    if not list((workdir / "results").glob("*/summary.json")):
        start = time.perf_counter()
        out = subprocess.run(SNAKEMAKE + extra, cwd=workdir, capture_output=True, text=True)
        fill_s, fill_lines = time.perf_counter() - start, len((out.stdout + out.stderr).splitlines())
        if out.returncode != 0:
            raise RuntimeError(f"the clean run failed: {out.stderr[-3000:]}")
    trials = [_one_rerun(workdir, extra) for _ in range(repeats)]
    return {"fill_run_s": fill_s, "fill_run_console_lines": fill_lines,
            "cached_rerun_s": statistics.median(t["wall_s"] for t in trials),
            "cached_rerun_cpu_s": statistics.median(t["cpu_s"] for t in trials), "trials": trials,
            **{k: trials[-1][k] for k in ("simulations", "cache_hits", "console_lines")}}


def _one_rerun(workdir: Path, extra: list[str]) -> dict:
    """``rm -rf results logs``, then one timed rerun; raise if it fails or simulates anything."""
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
    hits = sum(n["cache_hit"] for n in notes)
    if hits != len(notes):
        raise RuntimeError(f"the cached rerun simulated {len(notes) - hits} of {len(notes)} simulations again")
    return {"wall_s": rerun_s, "cpu_s": cpu_s, "simulations": len(notes), "cache_hits": hits,
            "console_lines": len((out.stdout + out.stderr).splitlines())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.bench_rerun", description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs per CLI median (default 7)")
    parser.add_argument("--configfile", nargs="+", default=[], help="config files passed to snakemake")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="workflow copy to run in (reused: a finished run there skips the fill run)")
    parser.add_argument("--rerun-repeats", type=int, default=3, help="timed cached reruns (default 3)")
    parser.add_argument("--skip-rerun", action="store_true", help="only the CLI start-up medians")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures as JSON")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory() as scratch:
        result = {"startup_median_s": startup_medians(args.repeats, Path(scratch))}
    for name, seconds in result["startup_median_s"].items():
        print(f"{name:30s} median {seconds:.3f} s ({args.repeats} runs)", flush=True)
    if not args.skip_rerun:
        workdir = args.workdir or Path(tempfile.mkdtemp(prefix="gelcrawl-rerun-"))
        workdir.mkdir(parents=True, exist_ok=True)
        result["rerun"] = r = cached_rerun(workdir, args.configfile, args.rerun_repeats)
        if r["fill_run_s"] is not None:
            print(f"clean run (fills the cache)   {r['fill_run_s']:.1f} s, {r['fill_run_console_lines']} console lines",
                  flush=True)
        print(f"cached rerun after rm -rf results, median of {len(r['trials'])}: {r['cached_rerun_s']:.1f} s wall, "
              f"{r['cached_rerun_cpu_s']:.1f} s CPU (trials: "
              + ", ".join(f"{t['wall_s']:.1f}/{t['cpu_s']:.1f}" for t in r["trials"])
              + f" s wall/CPU), {r['cache_hits']}/{r['simulations']} cache hits, {r['console_lines']} console "
              f"lines ({workdir})", flush=True)
    if args.json is not None:
        write_json_atomic(args.json, result, indent=1, sort_keys=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
