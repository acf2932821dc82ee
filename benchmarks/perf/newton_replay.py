"""Replay the crawler's Newton solves: a testbed for solver changes that takes seconds, not a cycle.

Run:
    python -m benchmarks.perf.newton_replay capture steps.pkl [--cycles 1] [--from-C 30] [--max-steps 400]
    python -m benchmarks.perf.newton_replay replay steps.pkl [--set tol_residual=1e-7 ...] [--repeats 3]

``capture`` runs the default crawler over the nominal cycle and stores, for
every Newton solve with the bath above ``--from-C`` (the expensive part:
the ramps around the transition and the heating), its starting guess, the
state it starts from, the temperature, the step and the friction anchors. ``replay`` solves
them all again with :func:`fea.fem.newton.solve_step` in order, with one
persistent factorisation cache as in the integrator, and reports the Newton
iterations, factorisations, failed solves and the median CPU time over the
repeats. ``--set`` passes keyword arguments to ``solve_step`` (numbers of
docs/history.md, 2026-12-14, "Speed").
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import sys
import time
from pathlib import Path

from benchmarks.studies.crawler_design import nominal_schedule, parse_value


class _Captured(Exception):
    pass


def capture(path: Path, cycles: int, from_C: float, max_steps: int) -> int:
    import fea.fem.stepping as stepping
    from fea.core.atomic import atomic_path
    from fea.plants.crawler import CrawlerSettings, simulate_crawler

    solve, steps, context = stepping.solve_step, [], {}

    def recording(disc, guess, U, T_K, dt_s, fixed, body_force=None, **kwargs):
        floor = kwargs["kernels"][0]
        if T_K - 273.15 > from_C and len(steps) < max_steps and dt_s < float("inf"):
            steps.append({"guess": guess.copy(), "U_prev": U.copy(), "T_K": T_K, "dt_s": dt_s,
                          "anchor": floor.anchor.copy()})
            context.update(disc=disc, fixed=fixed, body_force=body_force, kernel=floor)
        result = solve(disc, guess, U, T_K, dt_s, fixed, body_force, **kwargs)
        if len(steps) >= max_steps:
            raise _Captured
        return result

    stepping.solve_step = recording
    try:
        simulate_crawler(nominal_schedule(cycles), CrawlerSettings(output_dt_s=600.0))
    except _Captured:
        pass
    finally:
        stepping.solve_step = solve
    with atomic_path(path) as tmp:
        tmp.write_bytes(pickle.dumps({**context, "steps": steps}))
    print(f"captured {len(steps)} Newton solves -> {path}")
    return 0


def replay(path: Path, overrides: dict, repeats: int) -> int:
    from fea.core.errors import ConvergenceError
    from fea.fem.newton import NewtonCache, solve_step

    data = pickle.loads(path.read_bytes())
    floor, times = data["kernel"], []
    for _ in range(repeats):
        cache = NewtonCache("MMD_AT_PLUS_A")
        iterations = factorisations = failures = 0
        start = time.process_time()
        for step in data["steps"]:
            floor.anchor = step["anchor"]
            try:
                result = solve_step(data["disc"], step["guess"], step["U_prev"], step["T_K"], step["dt_s"],
                                    data["fixed"], data["body_force"], cache=cache, kernels=(floor,), **overrides)
            except ConvergenceError:
                failures += 1
                continue
            iterations += result.iterations
            factorisations += result.factorisations
        times.append(time.process_time() - start)
    print(f"{len(data['steps'])} solves {overrides or ''}: {iterations} Newton iterations, {factorisations} "
          f"factorisations, {failures} failed; CPU median {statistics.median(times):.2f} s of {repeats}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.newton_replay",
                                     description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    cap = sub.add_parser("capture")
    cap.add_argument("path", type=Path)
    cap.add_argument("--cycles", type=int, default=1)
    cap.add_argument("--from-C", type=float, default=30.0, help="capture the solves with the bath above this, C")
    cap.add_argument("--max-steps", type=int, default=400)
    rep = sub.add_parser("replay")
    rep.add_argument("path", type=Path)
    rep.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="solve_step keyword arguments")
    rep.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    if args.command == "capture":
        return capture(args.path, args.cycles, args.from_C, args.max_steps)
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    return replay(args.path, overrides, args.repeats)


if __name__ == "__main__":
    sys.exit(main())
