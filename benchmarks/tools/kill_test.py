"""Kill harness: SIGKILL the main job at random times, resume it as the README says, compare.

One clean reference run (or ``--reference``, one made already), then ``--trials`` trials. Each trial starts from an
empty ``results/``, ``logs/`` and cache, starts the workflow in its own process
group, kills the whole group with SIGKILL after a random delay (uniform in
``[--min-fraction, --max-fraction]`` of the reference run's wall time), then
runs the README's resume command::

    snakemake --workflow-profile workflow/profiles/default --unlock && \\
        snakemake --workflow-profile workflow/profiles/default

then ``python -m fea check-cache`` and compares the ``results`` part of every
iteration of ``summary.json`` (and its ``final`` part) with the reference.

A trial is ``identical`` (resume succeeded, cache valid, results equal),
``corrupt`` (check-cache found an invalid entry) or ``failed`` (the resume
failed, or its results differ). A kill that came after the run had finished
tests nothing; it is retried with half the delay (up to three times).

Examples
--------
The tiny config, 1 trial (what the test suite runs)::

    python -m benchmarks.tools.kill_test --trials 1 --configfile config/test.yaml

The default config, 20 trials (about 20 main-job durations)::

    python -m benchmarks.tools.kill_test --trials 20 --json kill_test.json
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from analysis.pipeline.workdir import copy_workflow
from analysis.report.results import to_mapping
from analysis.report.summary import RunSummary
from fea.core.atomic import write_json_atomic

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default"]


def results_part(summary: RunSummary) -> dict:
    """The part of a run summary that depends only on config and seed (not on cache hits or timing)."""
    return {"final": to_mapping(summary.final), "iterations": {k: to_mapping(v.results)
                                                               for k, v in summary.iterations.items()}}


def cache_dir(workdir: Path, configfiles: list[str]) -> Path:
    """The ``cache_dir`` of ``config/config.yaml`` merged with ``configfiles`` (later files win)."""
    value = "cache"
    for name in ["config/config.yaml", *configfiles]:
        doc = yaml.safe_load((workdir / name).read_text()) or {}
        value = doc.get("cache_dir", value)
    return workdir / value


def snakemake(workdir: Path, configfiles: list[str], *extra: str) -> subprocess.CompletedProcess:
    """Run Snakemake to completion in ``workdir`` with the default profile."""
    cmd = SNAKEMAKE + (["--configfile", *configfiles] if configfiles else []) + list(extra)
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)


def clean(workdir: Path, cache: Path) -> None:
    """Remove every output, log, Snakemake state and the cache: the state of a fresh clone."""
    for path in (workdir / "results", workdir / "logs", workdir / ".snakemake", cache):
        shutil.rmtree(path, ignore_errors=True)


def summaries(workdir: Path) -> dict[str, dict]:
    """``results`` parts of every run's ``summary.json``, by run name."""
    return {p.parent.name: results_part(RunSummary.read(p))
            for p in sorted((workdir / "results").glob("*/summary.json"))}


def check_cache(workdir: Path, cache: Path) -> dict:
    """``python -m fea check-cache`` on the cache: its report plus the exit status."""
    out = subprocess.run([sys.executable, "-m", "fea", "check-cache", "--cache", str(cache)], cwd=workdir,
                         capture_output=True, text=True)
    try:
        report = json.loads(out.stdout)
    except json.JSONDecodeError:
        report = {"valid": 0, "invalid": [{"path": str(cache), "reason": out.stderr.strip()}], "stale": []}
    report["returncode"] = out.returncode
    return report


def kill_after(workdir: Path, configfiles: list[str], delay_s: float) -> bool:
    """Start the workflow in a new process group and SIGKILL the group after ``delay_s``.

    Returns
    -------
    bool
        Whether the kill interrupted it (``False``: it had already finished).
    """
    cmd = SNAKEMAKE + (["--configfile", *configfiles] if configfiles else [])
    proc = subprocess.Popen(cmd, cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        proc.wait(timeout=delay_s)
        return False
    except subprocess.TimeoutExpired:
        pass
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return True


def trial(workdir: Path, configfiles: list[str], cache: Path, delay_s: float, expected: dict) -> dict:
    """One kill, resume, check-cache and comparison; see the module docstring for the verdicts."""
    for _ in range(3):
        clean(workdir, cache)
        if kill_after(workdir, configfiles, delay_s):
            break
        delay_s /= 2
    else:
        return {"delay_s": delay_s, "verdict": "failed", "reason": "every kill came after the run had finished"}
    done_before = sorted(p.stem for p in (workdir / "results").glob("*/iter*/records/*.json"))
    start = time.perf_counter()
    unlock = snakemake(workdir, configfiles, "--unlock")
    resumed = snakemake(workdir, configfiles) if unlock.returncode == 0 else unlock
    resume_s = time.perf_counter() - start
    report = check_cache(workdir, cache)
    row = {"delay_s": round(delay_s, 2), "simulations_before_kill": len(done_before),
           "resume_s": round(resume_s, 1), "resume_returncode": resumed.returncode,
           "resume_had_work": "Nothing to be done" not in resumed.stdout + resumed.stderr,
           "cache_valid": report["valid"], "cache_invalid": report["invalid"], "stale_temp_files": len(report["stale"])}
    if report["invalid"] or report["returncode"] != 0:
        row.update(verdict="corrupt", reason=f"check-cache: {report['invalid']}")
    elif resumed.returncode != 0:
        row.update(verdict="failed", reason=f"resume exited {resumed.returncode}: {resumed.stderr[-2000:]}")
    else:
        got = summaries(workdir)
        if got == expected:
            row.update(verdict="identical")
        else:
            differ = sorted(r for r in set(got) | set(expected) if got.get(r) != expected.get(r))
            row.update(verdict="failed", reason=f"results differ from the clean run in runs {differ}")
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tools.kill_test", description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20, help="number of kills (default 20)")
    parser.add_argument("--configfile", nargs="+", default=[], help="config files passed to snakemake")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="where to copy the workflow and run it (default: a new temporary folder)")
    parser.add_argument("--seed", type=int, default=20261214, help="seed of the kill times")
    parser.add_argument("--min-fraction", type=float, default=0.05,
                        help="earliest kill, fraction of the clean run's wall time")
    parser.add_argument("--max-fraction", type=float, default=0.9,
                        help="latest kill, fraction of the clean run's wall time")
    parser.add_argument("--json", type=Path, default=None, help="also write every trial as JSON")
    parser.add_argument("--reference", type=Path, default=None,
                        help="a folder holding a finished clean run of the same config files (results/*/summary.json):"
                             " its results are the expected ones, with --clean-run-s its wall time; default: run one")
    parser.add_argument("--clean-run-s", type=float, default=None, help="wall time of the --reference run, s")
    args = parser.parse_args(argv)
    if (args.reference is None) != (args.clean_run_s is None):
        parser.error("--reference and --clean-run-s go together")
    if args.clean_run_s is not None and not args.clean_run_s > 0:
        parser.error(f"--clean-run-s must be > 0, got {args.clean_run_s}")
    if args.trials < 1:
        parser.error(f"--trials must be >= 1, got {args.trials}")
    if not 0 < args.min_fraction <= args.max_fraction:
        parser.error(f"need 0 < --min-fraction <= --max-fraction, got {args.min_fraction}, {args.max_fraction}")

    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="gelcrawl-kill-"))
    workdir.mkdir(parents=True, exist_ok=True)
    copy_workflow(workdir)
    for name in args.configfile:  # a config given by path outside the repo
        if not (workdir / name).exists():
            shutil.copy(name, workdir / Path(name).name)
    configfiles = [name if (workdir / name).exists() else Path(name).name for name in args.configfile]
    cache = cache_dir(workdir, configfiles)

    if args.reference is not None:
        expected, reference_s = summaries(args.reference), args.clean_run_s
        if not expected:
            print(f"--reference {args.reference} holds no results/*/summary.json", file=sys.stderr)
            return 2
        print(f"clean run: {reference_s:.1f} s in {args.reference} (given)", flush=True)
    else:
        clean(workdir, cache)
        start = time.perf_counter()
        reference = snakemake(workdir, configfiles)
        reference_s = time.perf_counter() - start
        if reference.returncode != 0:
            print(f"the clean reference run failed (exit {reference.returncode}):\n{reference.stderr[-3000:]}",
                  file=sys.stderr)
            return 2
        expected = summaries(workdir)
        print(f"clean run: {reference_s:.1f} s in {workdir}", flush=True)

    rng = random.Random(args.seed)
    rows = []
    for i in range(args.trials):
        delay = reference_s * rng.uniform(args.min_fraction, args.max_fraction)
        row = trial(workdir, configfiles, cache, delay, expected)
        rows.append(row)
        print(f"trial {i + 1}/{args.trials}: killed after {row['delay_s']:.1f} s "
              f"({row.get('simulations_before_kill', '?')} simulations done), {row['verdict']}"
              + (f" ({row['reason']})" if "reason" in row else ""), flush=True)
    counts = {v: sum(r["verdict"] == v for r in rows) for v in ("identical", "corrupt", "failed")}
    print(f"trials {len(rows)}, identical {counts['identical']}, corrupt {counts['corrupt']}, "
          f"failed {counts['failed']}", flush=True)
    if args.json is not None:
        write_json_atomic(args.json, {"trials": len(rows), **counts, "clean_run_s": reference_s,
                                      "configfiles": configfiles, "rows": rows}, indent=1, sort_keys=False)
    return 0 if counts["identical"] == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
