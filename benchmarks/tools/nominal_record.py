"""A record of the crawler over the nominal cycle, for its pictures and its gait table.

The nominal cycle: a 3 h ramp from 50 to 25 C (55 to 25 C after the first cycle), a 3 h hold, a 3 h
ramp to 55 C, a 3 h hold. ``--set key=value`` changes a crawler setting (the mesh, the floor)::

    python -m benchmarks.tools.nominal_record --cycles 3 --out results/nominal.h5
    python -m fea gait results/nominal.h5 --cycle 2
    python -m fea figures results/nominal.h5 --out-dir figs --cycle 2
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from benchmarks.studies.crawler_design import nominal_schedule, parse_value
from fea.core.paths import check_output_file
from fea.core.record import write_record
from fea.plants.crawler import CrawlerSettings, simulate_crawler


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=3, help="nominal cycles (default 3)")
    parser.add_argument("--out", type=Path, required=True, help="the record (HDF5)")
    parser.add_argument("--output-dt", type=float, default=120.0, help="seconds between outputs (default 120)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="crawler settings to change")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    if args.cycles < 1:
        parser.error(f"--cycles {args.cycles}: expected at least 1")
    bad = [item for item in args.set if "=" not in item]
    if bad:
        parser.error(f"--set {bad[0]!r}: expected KEY=VALUE")
    check_output_file(args.out, "--out")
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    settings = CrawlerSettings(**{**overrides, "output_dt_s": args.output_dt})
    write_record(args.out, simulate_crawler(nominal_schedule(args.cycles), settings).with_key("0" * 64))
    logging.info("wrote %s", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
