"""Fuzz the inputs with hypothesis: configs, schedules, schedule files, plant settings and the command lines.

    python benchmarks/fuzz_inputs.py                 # 1,000 examples per strategy (profile "benchmark")
    python benchmarks/fuzz_inputs.py --examples 5000 --only config schedule

Uses the strategies and checks of ``tests/property/fuzz_cases.py`` and
``tests/property/fuzz_cli.py`` (each under a 1 GiB traced-memory bound). Every
example must be accepted and run (a cheap dry run) or be rejected with a named
ConfigError/SettingsError/ScheduleError/WaveformError; a command line must
exit 0, or 2 with one error line. Unlike the test suite,
an unexpected exception does not stop the run: each distinct one (type and
first line) is counted, printed with one input that raised it, and makes the
exit status 1. Prints, per strategy: examples, accepted, rejected, unexpected
and the wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "property"))

from hypothesis import given, settings  # noqa: E402

import fuzz_cli  # noqa: E402


def run_case(name: str, examples: int, seed: int) -> dict:
    """Run one strategy for ``examples`` examples; count outcomes and collect unexpected exceptions."""
    strategy, check = fuzz_cli.ALL_CASES[name]
    outcomes: Counter = Counter()
    unexpected: dict[str, tuple[int, str, str]] = {}

    @settings(settings.get_profile("benchmark"), max_examples=examples)
    @given(strategy())
    def body(value):
        try:
            outcomes[check(value)] += 1
        except Exception as exc:  # noqa: BLE001 - collected and reported
            outcomes["unexpected"] += 1
            key = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:200]
            count, example, tb = unexpected.get(key, (0, repr(value)[:300], traceback.format_exc(limit=-3)))
            unexpected[key] = (count + 1, example, tb)

    if seed is not None:
        from hypothesis import seed as hseed

        body = hseed(seed)(body)
    start = time.perf_counter()
    body()
    wall = time.perf_counter() - start
    return {"name": name, "examples": sum(outcomes.values()), "accepted": outcomes["accepted"],
            "rejected": outcomes["rejected"], "unexpected": outcomes["unexpected"], "wall_s": wall,
            "distinct": unexpected}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=1000, help="examples per strategy (default 1000)")
    parser.add_argument("--only", nargs="+", choices=sorted(fuzz_cli.ALL_CASES), default=None)
    parser.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: random)")
    args = parser.parse_args(argv)
    if args.examples < 1:
        parser.error(f"--examples must be >= 1, got {args.examples}")
    names = args.only or list(fuzz_cli.ALL_CASES)
    rows = [run_case(name, args.examples, args.seed) for name in names]
    print(f"{'strategy':<20}{'examples':>10}{'accepted':>10}{'rejected':>10}{'unexpected':>12}{'wall s':>9}")
    for r in rows:
        print(f"{r['name']:<20}{r['examples']:>10}{r['accepted']:>10}{r['rejected']:>10}{r['unexpected']:>12}"
              f"{r['wall_s']:>9.1f}")
    total = sum(r["unexpected"] for r in rows)
    for r in rows:
        for key, (count, example, tb) in r["distinct"].items():
            print(f"\nUNEXPECTED in {r['name']} ({count}x): {key}\n  input: {example}\n{tb}")
    print(f"\n{sum(r['examples'] for r in rows)} examples in {len(rows)} strategies, {total} unexpected exceptions")
    return 1 if total else 0


if __name__ == "__main__":
    raise SystemExit(main())
