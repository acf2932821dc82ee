"""Command line: ``python -m analysis {schedule,features,check-config,schema}``."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import yaml

from analysis.config import ConfigError, load_config_files, load_schema, resolve_runs
from analysis.steps import write_record_features, write_sim_schedule
from analysis.waveforms import build_schedule, cycle_time_h, parameter_names
from fea.core.clitools import base_parser, configure_logging
from fea.core.atomic import write_json_atomic
from fea.core.paths import check_input_file, check_output_file, describe_os_error
from fea.core.schedule import MAX_DURATION_S

log = logging.getLogger("analysis")


def _parser() -> argparse.ArgumentParser:
    parser, sub = base_parser("python -m analysis", "gelcrawl data-side tools")
    sch = sub.add_parser("schedule", help="write a W.json schedule from cycle parameters or samples.json")
    src = sch.add_mutually_exclusive_group(required=True)
    src.add_argument("--cycle", type=float, nargs="+",
                     help="one cycle's parameters, in the parameterisation's order")
    src.add_argument("--samples", type=Path, help="a samples.json written by the workflow (with --sim)")
    sch.add_argument("--sim", help="simulation id inside --samples, e.g. train03")
    sch.add_argument("--parameterisation", choices=["six", "symmetric"], default="symmetric")
    sch.add_argument("--cycles", type=int, default=1, help="how many times to repeat the cycle")
    sch.add_argument("--initial-temperature", type=float, default=50.0, help="degC at time 0")
    sch.add_argument("--out", type=Path, required=True)
    feat = sub.add_parser("features", help="extract features from a record")
    feat.add_argument("--record", type=Path, required=True)
    feat.add_argument("--out", type=Path, required=True)
    feat.add_argument("--sim-id", default="")
    feat.add_argument("--warmup-cycles", type=int, default=0)
    feat.add_argument("--cutoff-harmonics", type=float, default=48.0,
                      help="low-pass cutoff, harmonics of the shortest cycle")
    feat.add_argument("--filter-order", type=int, default=4)
    feat.add_argument("--phase", choices=["input", "phaser"], default="input")
    feat.add_argument("--phaser-order", type=int, default=10)
    chk = sub.add_parser("check-config", help="validate config files and print the resolved runs")
    chk.add_argument("configfiles", type=Path, nargs="+", help="merged left to right, like snakemake")
    sub.add_parser("schema", help="print the config schema, with the plant sections generated from the plants")
    return parser


def _run(args: argparse.Namespace) -> int:
    if getattr(args, "out", None) is not None:
        check_output_file(args.out, "--out")
    for option in ("samples", "record"):
        if getattr(args, option, None) is not None:
            check_input_file(getattr(args, option), f"--{option}")
    if args.command == "schedule" and args.samples is not None:
        if not args.sim:
            raise ValueError("--samples needs --sim, the simulation id to extract")
        write_sim_schedule(args.samples, args.sim, args.out)
    elif args.command == "schedule":
        names = parameter_names(args.parameterisation)
        if len(args.cycle) != len(names):
            raise ValueError(f"--cycle needs {len(names)} values {list(names)}, got {len(args.cycle)}")
        hours = float(cycle_time_h([args.cycle], args.parameterisation)[0])
        max_cycles = int(MAX_DURATION_S // (hours * 3600.0))
        if max_cycles < 1:
            raise ValueError(f"--cycle: one cycle lasts {hours:g} h; a schedule lasts at most {MAX_DURATION_S:g} s "
                             f"({MAX_DURATION_S / 3600:g} h)")
        if not 1 <= args.cycles <= max_cycles:
            raise ValueError(f"--cycles = {args.cycles}: {hours:g} h cycles allow a value in [1, {max_cycles}] "
                             f"(schedules last at most {MAX_DURATION_S:g} s)")
        schedule = build_schedule([args.cycle] * args.cycles, args.parameterisation, args.initial_temperature)
        write_json_atomic(args.out, schedule.to_json_dict(), indent=None, sort_keys=False)
        log.info("wrote %s: %d cycles, %.2f h", args.out, args.cycles, schedule.duration_s / 3600)
    elif args.command == "features":
        features = write_record_features(args.record, args.out, args.sim_id, args.warmup_cycles,
                                         cutoff_harmonics=args.cutoff_harmonics, filter_order=args.filter_order,
                                         phase=args.phase, phaser_order=args.phaser_order)
        log.info("%s: displacement per cycle (%% body length): %s", args.record,
                 " ".join(f"{v:.4f}" for v in features.dx_percent))
    elif args.command == "check-config":
        runs = resolve_runs(load_config_files(args.configfiles))
        print(json.dumps(runs, indent=2, sort_keys=True, allow_nan=False))
    elif args.command == "schema":
        print(yaml.safe_dump(load_schema(), sort_keys=False, width=110), end="")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    configure_logging(args.verbose)
    try:
        return _run(args)
    except (ConfigError, ValueError, KeyError) as exc:
        log.error("bad input: %s", exc)
        return 2
    except OSError as exc:
        log.error("file error: %s", describe_os_error(exc))
        return 2
