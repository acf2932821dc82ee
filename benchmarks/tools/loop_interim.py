"""The verified runs so far of an unfinished loop trace of the sample-efficiency study, as a best-so-far curve.

A loop trace is written when its workflow has finished; while it runs (or after it was killed), this
reads iteration 0's finished periodic runs (optimum, centre, acquisitions, in run order) from its folder,
charges the sampled simulations first, and writes ``events`` with ``cumulative_cycles``, ``F`` and
``best_F``::

    python -m benchmarks.tools.loop_interim results/se/crawler_small_model/crawler/loop/seed1 \\
        --plant crawler --configfile benchmarks/studies/variants/crawler_small_model.yaml --out interim.json
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from analysis.pipeline.layout import RunLayout, checked_sims, sampled_sims, simulation_cycles
from analysis.pipeline.steps.acquire import verified_points
from analysis.study.bench import load_bench
from fea.core.atomic import write_json_atomic


def interim_events(folder: Path, plant: str, configfiles: tuple[str, ...]) -> list[dict]:
    """Iteration 0's finished periodic runs of the loop in ``folder``, each with its cycles so far and best F."""
    with tempfile.TemporaryDirectory() as scratch:  # the study's setting only; nothing is written to the task
        bench = load_bench(plant, scratch, Path(scratch) / "cache", configfiles)
    run, layout = bench.run, RunLayout.of("main", results=folder / "results")
    spent = sum(simulation_cycles(run, sim) for sim in sampled_sims(run["sampling"]))
    events, best = [], float("-inf")
    for sim in checked_sims(run, 0):
        path = Path(layout.features(0, sim))
        if not path.exists():
            break
        spent += simulation_cycles(run, sim)
        params, F = verified_points([str(path)], bench.objective)
        best = max(best, float(F[0]))
        events.append({"sim": sim, "cumulative_cycles": spent, "F": float(F[0]), "best_F": best,
                       "params": params[0].tolist()})
    return events


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the loop task's folder (<out>/<plant>/loop/seed<k>)")
    parser.add_argument("--plant", default="crawler")
    parser.add_argument("--configfile", nargs="*", default=[], help="the study's config files")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    events = interim_events(args.folder, args.plant, tuple(args.configfile))
    write_json_atomic(args.out, {"folder": str(args.folder), "events": events}, indent=1)
    for e in events[::10] + events[-1:]:
        print(f"{e['sim']:>7s} {e['cumulative_cycles']:4d} cycles: F {e['F']:.4f}, best {e['best_F']:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
