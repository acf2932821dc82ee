"""The reference optimum of a plant without a known one (the crawler): best verified cycle, refined locally.

Reads every study file (``trace.json``, ``journal.json``, ``*interim*.json``) under the ``--from``
folders, measures their best verified cycle again and runs a bounded Nelder-Mead from it
(:mod:`analysis.study.reference`). Writes ``<out>/<plant>/reference.json``; the sample-efficiency study
takes it as its ``F*`` (``--true-optimum``), so regret is against the reference. Resumable: a rerun
replays the refinement's journal (``<out>/<plant>/reference/journal.json``).

Run from the repository root::

    python -m benchmarks.studies.reference --plant crawler --from results/sample_efficiency results/se \\
        --budget 200 --out results/sample_efficiency
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from analysis.study.bench import load_bench
from analysis.study.reference import best_verified, refine
from fea.core.atomic import write_json_atomic


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="crawler")
    parser.add_argument("--from", dest="sources", nargs="+", type=Path, required=True,
                        help="study folders whose verified cycles are the candidates (searched recursively)")
    parser.add_argument("--budget", type=int, default=200, help="cycles of the local refinement (default 200)")
    parser.add_argument("--out", type=Path, default=Path("results/sample_efficiency"), help="output folder")
    parser.add_argument("--cache", type=Path, default=None, help="simulation cache (default <out>/cache)")
    parser.add_argument("--configfile", nargs="*", default=[], help="config files merged onto config/config.yaml")
    parser.add_argument("--step", type=float, default=0.05, help="initial simplex edge, box fraction")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    bench = load_bench(args.plant, args.out, args.cache if args.cache is not None else args.out / "cache",
                       tuple(args.configfile))
    start, read = best_verified(args.sources, list(bench.box.names))
    logging.info("best of %d verified cycles: F %.4f (%s)", read, start.F, start.source)
    doc = refine(bench, start, args.budget, bench.out / "reference", step=args.step)
    doc["candidates_read"] = read
    write_json_atomic(bench.out / "reference.json", doc, indent=1)
    print(f"reference F* = {doc['F_star']:.4f} ({doc['moved_F']:+.4f} over the start's {doc['start']['F_measured']:.4f}, "
          f"largest parameter change {doc['moved_unit_cube']:.3f} of the box) after {doc['evaluations']} "
          f"evaluations, {doc['cycles']} cycles: {bench.out / 'reference.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
