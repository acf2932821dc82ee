"""Fuzz the inputs with hypothesis: configs, schedules, schedule files, plant settings and the command lines.

    python -m benchmarks.tools.fuzz_inputs                  # 1,000 examples per strategy (profile "benchmark")
    python -m benchmarks.tools.fuzz_inputs --examples 5000 --seed 1 --only config schedule

Runs the property tests (``tests/property/test_fuzz_inputs.py``, one test per strategy, each example under a
1 GiB traced-memory bound) in a pytest subprocess with the hypothesis profile ``benchmark`` instead of the
test suite's ``ci``: ``--examples`` becomes the profile's ``max_examples`` (through ``GELCRAWL_FUZZ_EXAMPLES``,
read by ``tests/property/fuzz_cases.py``) and ``--seed`` pytest's ``--hypothesis-seed``. Every example must
be accepted and run (a cheap dry run) or be rejected with a named
ConfigError/SettingsError/ScheduleError/WaveformError; a command line must exit 0, or 2 with one error line.

Any other outcome fails that strategy's test: hypothesis shrinks it and pytest prints the failing input and
traceback, and the other strategies still run. Prints, per strategy: examples (passing test cases),
accepted and rejected (from hypothesis's event statistics, which it reports as percentages, so these two are
rounded), invalid (filtered) and failing test cases, the wall time and the verdict; exits 1 if any strategy
failed.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TEST_FILE = "tests/property/test_fuzz_inputs.py"
#: Strategy (``fuzz_cli.ALL_CASES``) -> its test in TEST_FILE.
TESTS = {
    "config": "test_fuzzed_configs_run_or_are_rejected_with_a_named_error",
    "config_keys": "test_fuzzed_config_keys_run_or_are_rejected_with_a_named_error",
    "schedule": "test_fuzzed_schedules_run_or_are_rejected_with_a_named_error",
    "schedule_file": "test_fuzzed_schedule_files_load_or_are_rejected_with_a_named_error",
    "swimmer_settings": "test_fuzzed_swimmer_settings_run_or_are_rejected_with_a_named_error",
    "hydrogel_settings": "test_fuzzed_hydrogel_settings_validate_or_are_rejected_with_a_named_error",
    "simulate_cli": "test_fuzzed_simulate_command_lines_exit_0_or_2_with_one_line",
    "schedule_cli": "test_fuzzed_schedule_command_lines_exit_0_or_2_with_one_line",
    "samples_file": "test_fuzzed_samples_files_exit_0_or_2_with_one_line",
}
_PHASE = re.compile(r"^\s*- during (\w+) phase \(([\d.]+) seconds\):")
_COUNTS = re.compile(r"^\s*- (\d+) passing, (\d+) failing, and (\d+) invalid test cases")
_EVENT = re.compile(r"^\s*\* ([\d.]+)%, (.+)$")


def pytest_command(names: list[str], seed: int | None) -> list[str]:
    """The pytest command line that runs the tests of ``names`` with the benchmark profile."""
    cmd = [sys.executable, "-m", "pytest", *(f"{TEST_FILE}::{TESTS[n]}" for n in names), "-q", "-p",
           "no:cacheprovider", "-o", "addopts=", "--hypothesis-profile", "benchmark", "--hypothesis-show-statistics"]
    return cmd + ([f"--hypothesis-seed={seed}"] if seed is not None else [])


def parse_statistics(output: str) -> dict[str, dict]:
    """Per test function name: passing, failing and invalid test cases, event counts and seconds, summed over
    the phases of hypothesis's ``--hypothesis-show-statistics`` report in ``output``."""
    stats: dict[str, dict] = {}
    current = phase_total = None
    for line in output.splitlines():
        if line.startswith(f"{TEST_FILE}::") and line.rstrip().endswith(":"):
            current = stats.setdefault(line.rstrip()[:-1].split("::", 1)[1],
                                       {"passing": 0, "failing": 0, "invalid": 0, "events": {}, "seconds": 0.0})
        elif current is not None and (m := _PHASE.match(line)):
            current["seconds"] += float(m[2])
        elif current is not None and (m := _COUNTS.match(line)):
            passing, failing, invalid = map(int, m.groups())
            current["passing"] += passing
            current["failing"] += failing
            current["invalid"] += invalid
            phase_total = passing + failing + invalid
        elif current is not None and phase_total and (m := _EVENT.match(line)):
            events = current["events"]
            events[m[2]] = events.get(m[2], 0) + round(float(m[1]) * phase_total / 100)
    return stats


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tools.fuzz_inputs",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=1000, help="examples per strategy (default 1000)")
    parser.add_argument("--only", nargs="+", choices=list(TESTS), default=None)
    parser.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: random)")
    args = parser.parse_args(argv)
    if args.examples < 1:
        parser.error(f"--examples must be >= 1, got {args.examples}")
    names = args.only or list(TESTS)
    env = {**os.environ, "GELCRAWL_FUZZ_EXAMPLES": str(args.examples)}
    command = pytest_command(names, args.seed)
    print(f"GELCRAWL_FUZZ_EXAMPLES={args.examples} python {' '.join(command[1:])}", flush=True)
    start = time.perf_counter()
    out = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True,
                         check=False)
    wall = time.perf_counter() - start
    stats = parse_statistics(out.stdout)
    failed_tests = set(re.findall(rf"^(?:FAILED|ERROR) {re.escape(TEST_FILE)}::(\w+)", out.stdout, flags=re.MULTILINE))
    missing = [n for n in names if TESTS[n] not in stats]
    if missing or out.returncode not in (0, 1):  # 1: some tests failed; anything else: pytest could not run them
        print(out.stdout[-5000:] + out.stderr[-3000:])
        print(f"pytest exited {out.returncode}; no statistics for {missing}", file=sys.stderr)
        return 2
    if out.returncode != 0:
        print(out.stdout.split(" Hypothesis Statistics ")[0].rsplit("\n", 1)[0])  # the failures, not the statistics
    print(f"{'strategy':<20}{'examples':>10}{'accepted':>10}{'rejected':>10}{'invalid':>9}{'failing':>9}"
          f"{'wall s':>9}  verdict")
    failed = []
    for name in names:
        s = stats[TESTS[name]]
        verdict = "FAIL" if s["failing"] or TESTS[name] in failed_tests else "ok"
        if verdict == "FAIL":
            failed.append(name)
        print(f"{name:<20}{s['passing']:>10}{s['events'].get('accepted', 0):>10}{s['events'].get('rejected', 0):>10}"
              f"{s['invalid']:>9}{s['failing']:>9}{s['seconds']:>9.1f}  {verdict}")
    print(f"\n{sum(stats[TESTS[n]]['passing'] for n in names)} examples in {len(names)} strategies "
          f"({wall:.0f} s), {len(failed)} failed" + (f": {', '.join(failed)}" if failed else ""))
    return 1 if failed or out.returncode != 0 else 0


if __name__ == "__main__":
    raise SystemExit(main())
