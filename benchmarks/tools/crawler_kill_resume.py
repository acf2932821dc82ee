"""Kill a crawler simulation mid-run with SIGKILL, rerun it, and compare with an uninterrupted run.

Run:  python -m benchmarks.tools.crawler_kill_resume [--cycles 10] [--kill-in 6] [--work DIR] [--set key=value ...]

Three ``python -m fea simulate --plant crawler`` runs of the nominal cycle
repeated ``--cycles`` times: one uninterrupted (its own cache), one killed
(SIGKILL) as soon as its log reports the start of cycle ``--kill-in``, and
its rerun on the same cache. Checks, and exits 1 if one fails: the rerun's
log says it resumed in cycle ``--kill-in``; its record equals the
uninterrupted one in every array (to the last bit); no checkpoint is left
beside the finished cache entry.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.studies.crawler_design import nominal_schedule, parse_value


def _simulate(work: Path, cache: Path, out: Path, log: Path, kill_in: int | None) -> tuple[int, str]:
    """Run one simulation, reading its log line by line (SIGKILL at the start of cycle ``kill_in``)."""
    from fea.core.atomic import write_text_atomic

    cmd = [sys.executable, "-m", "fea", "-v", "simulate", "--plant", "crawler", "--settings",
           str(work / "settings.yaml"), "--schedule", str(work / "schedule.json"), "--out", str(out),
           "--cache", str(cache)]
    marker = f"cycle {kill_in - 1} of" if kill_in else None
    lines = []
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:
        lines.append(line)
        if marker and marker in line:
            time.sleep(1.0)  # into the cycle
            os.kill(proc.pid, signal.SIGKILL)
            break
    proc.wait()
    text = "".join(lines)
    write_text_atomic(log, text)
    return proc.returncode, text


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tools.crawler_kill_resume",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=10)
    parser.add_argument("--kill-in", type=int, default=6, help="kill during this cycle (1-based)")
    parser.add_argument("--work", type=Path, default=None, help="working folder (default: a temporary one)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="crawler settings to change")
    args = parser.parse_args()
    if not 2 <= args.kill_in <= args.cycles:
        parser.error(f"--kill-in {args.kill_in}: expected a cycle from 2 to --cycles ({args.cycles})")
    from fea.core.atomic import write_json_atomic, write_text_atomic
    from fea.core.record import read_record

    work = args.work or Path(tempfile.mkdtemp(prefix="crawler_kill_"))
    work.mkdir(parents=True, exist_ok=True)
    settings = {"output_dt_s": 600.0, **{k: parse_value(v) for k, v in (s.split("=", 1) for s in args.set)}}
    write_text_atomic(work / "settings.yaml", json.dumps(settings))
    write_json_atomic(work / "schedule.json", nominal_schedule(args.cycles).to_json_dict())
    start = time.perf_counter()
    rc, _ = _simulate(work, work / "cache_whole", work / "whole.h5", work / "whole.log", None)
    print(f"uninterrupted run: exit {rc}, {time.perf_counter() - start:.0f} s", flush=True)
    rc_killed, _ = _simulate(work, work / "cache", work / "killed.h5", work / "killed.log", args.kill_in)
    print(f"killed run: exit {rc_killed} (SIGKILL is -9)", flush=True)
    rc_rerun, text = _simulate(work, work / "cache", work / "rerun.h5", work / "rerun.log", None)
    whole, rerun = read_record(work / "whole.h5"), read_record(work / "rerun.h5")
    checks = {
        "killed by SIGKILL": rc_killed == -signal.SIGKILL,
        "rerun succeeded": rc_rerun == 0,
        f"rerun resumed in cycle {args.kill_in}": f"(cycle {args.kill_in} of {args.cycles})" in text
        and "resuming from the checkpoint" in text,
        "identical record": all(np.array_equal(getattr(whole, f), getattr(rerun, f))
                                for f in ("time_s", "shape", "pose", "temperature_C"))
        and all(np.array_equal(whole.contours[k], rerun.contours[k]) for k in whole.contours),
        "no checkpoint left": not list((work / "cache").rglob("*.ckpt")),
    }
    for name, ok in checks.items():
        print(f"{'PASS' if ok else 'FAIL'}  {name}")
    print(f"logs and records in {work}")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
