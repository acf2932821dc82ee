"""Command line: ``python -m analysis {schedule,features,simulation-job,check-config,schema,config-docs}``.

Every simulation job of the workflow runs ``simulation-job`` (the schedule,
``python -m fea simulate`` and the features in one process), so this module
imports only what the job commands need; the config checker (jsonschema and the
plant registry) is imported by ``check-config`` and ``schema`` alone, and the
step functions by the command that calls them.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from analysis.cycle.waveforms import (
    WaveformError,
    build_schedule,
    cycle_time_h,
    max_cycles,
    parameter_names,
)
from analysis.features.options import check_feature_options
from fea.core.atomic import write_json_atomic, write_text_atomic
from fea.core.clitools import base_parser, configure_logging
from fea.core.paths import check_input_file, check_output_file, describe_os_error
from fea.core.schedule import BATH_RANGE_C, MAX_BREAKPOINTS, MAX_DURATION_S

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
    _feature_options(feat)
    job = sub.add_parser("simulation-job", help="one workflow simulation job in one process: (schedule,) "
                                                "python -m fea simulate, features")
    job.add_argument("--schedule", type=Path, required=True,
                     help="the W.json to simulate; written first when --samples is given")
    job.add_argument("--samples", type=Path, help="a samples.json to write --schedule from (with --sim-id)")
    job.add_argument("--sim-id", required=True, help="simulation id, e.g. train03")
    for option in ("--plant", "--settings", "--cache", "--provenance"):
        job.add_argument(option, required=True, help=f"passed to python -m fea simulate {option}")
    job.add_argument("--record", type=Path, required=True, help="the record (python -m fea simulate --out)")
    job.add_argument("--features", type=Path, required=True, help="the features file to write")
    # resource limits, passed to python -m fea simulate (the run's limits: section, fea/core/resources.py)
    job.add_argument("--max-dofs", type=int, default=None, help="passed to python -m fea simulate --max-dofs")
    job.add_argument("--max-memory-gib", type=float, default=None,
                     help="passed to python -m fea simulate --max-memory-gib")
    _feature_options(job)
    chk = sub.add_parser("check-config", help="validate config files and print the resolved runs")
    chk.add_argument("configfiles", type=Path, nargs="+", help="merged left to right, like snakemake")
    sub.add_parser("schema", help="print the config schema, with the plant sections generated from the plants")
    docs = sub.add_parser("config-docs", help="regenerate the key tables of config/README.md from the schema")
    docs.add_argument("--readme", type=Path, default=Path("config/README.md"), help="the page whose tables to update")
    docs.add_argument("--overlay", type=Path, default=Path("config/swimmer.yaml"),
                      help="the config overlay shown in a column of its own")
    docs.add_argument("--check", action="store_true", help="write nothing; exit 1 if the page's tables are stale")
    return parser


def _feature_options(parser: argparse.ArgumentParser) -> None:
    """Add the feature-extraction options shared by ``features`` and ``simulation-job``."""
    parser.add_argument("--warmup-cycles", type=int, default=0)
    parser.add_argument("--cutoff-harmonics", type=float, default=48.0,
                        help="low-pass cutoff, harmonics of the shortest cycle")
    parser.add_argument("--filter-order", type=int, default=4)
    parser.add_argument("--phase", choices=["input", "phaser"], default="input")
    parser.add_argument("--phaser-order", type=int, default=10)


def _run(args: argparse.Namespace) -> int:
    if getattr(args, "out", None) is not None:
        check_output_file(args.out, "--out")
    inputs = ("samples",) if args.command == "simulation-job" else ("samples", "record")  # its --record is written
    for option in inputs:
        if getattr(args, option, None) is not None:
            check_input_file(getattr(args, option), f"--{option}")
    if args.command in ("features", "simulation-job"):  # before the record is read or simulated
        check_feature_options(cutoff_harmonics=args.cutoff_harmonics, filter_order=args.filter_order,
                              phase=args.phase, phaser_order=args.phaser_order)
        if args.warmup_cycles < 0:
            raise ValueError(f"--warmup-cycles = {args.warmup_cycles}; expected an integer >= 0")
    if args.command == "schedule" and args.samples is not None:
        if not args.sim:
            raise ValueError("--samples needs --sim, the simulation id to extract")
        from analysis.pipeline.steps.simulate import write_sim_schedule  # deferred: brings fea.cli, registry ~0.05 s

        write_sim_schedule(args.samples, args.sim, args.out)
    elif args.command == "schedule":
        names = parameter_names(args.parameterisation)
        if len(args.cycle) != len(names):
            raise ValueError(f"--cycle needs {len(names)} values {list(names)}, got {len(args.cycle)}")
        try:
            hours = float(cycle_time_h([args.cycle], args.parameterisation)[0])
        except WaveformError as exc:
            raise WaveformError(f"--cycle: {exc}") from None
        most = max_cycles(hours)
        if most < 1:
            raise ValueError(f"--cycle: one cycle lasts {hours:g} h; a schedule lasts at most {MAX_DURATION_S:g} s "
                             f"({MAX_DURATION_S / 3600:g} h)")
        if not 1 <= args.cycles <= most:
            raise ValueError(f"--cycles = {args.cycles}: {hours:g} h cycles allow a value in [1, {most}] "
                             f"(schedules last at most {MAX_DURATION_S:g} s and hold at most {MAX_BREAKPOINTS} "
                             f"breakpoints)")
        if not BATH_RANGE_C[0] <= args.initial_temperature <= BATH_RANGE_C[1]:
            raise ValueError(f"--initial-temperature = {args.initial_temperature!r} degC is outside the liquid bath; "
                             f"expected a value in [{BATH_RANGE_C[0]:g}, {BATH_RANGE_C[1]:g}] degC")
        schedule = build_schedule([args.cycle] * args.cycles, args.parameterisation, args.initial_temperature)
        write_json_atomic(args.out, schedule.to_json_dict(), indent=None, sort_keys=False)
        log.info("wrote %s: %d cycles, %.2f h", args.out, args.cycles, schedule.duration_s / 3600)
    elif args.command == "features":
        from analysis.pipeline.steps.simulate import write_record_features  # deferred: as above

        features = write_record_features(args.record, args.out, args.sim_id, args.warmup_cycles,
                                         cutoff_harmonics=args.cutoff_harmonics, filter_order=args.filter_order,
                                         phase=args.phase, phaser_order=args.phaser_order)
        log.info("%s: displacement per cycle (%% body length): %s", args.record,
                 " ".join(f"{v:.4f}" for v in features.dx_percent))
    elif args.command == "simulation-job":
        from analysis.pipeline.steps.simulate import simulation_job  # deferred: as above

        check_output_file(args.features, "--features")
        if args.samples is None:
            check_input_file(args.schedule, "--schedule")
        else:
            check_output_file(args.schedule, "--schedule")
        return simulation_job(args.schedule, plant=args.plant, settings=args.settings, cache=args.cache,
                              record=args.record, note=args.provenance, features=args.features, sim_id=args.sim_id,
                              warmup_cycles=args.warmup_cycles, samples=args.samples,
                              cutoff_harmonics=args.cutoff_harmonics, filter_order=args.filter_order,
                              phase=args.phase, phaser_order=args.phaser_order,
                              max_dofs=args.max_dofs, max_memory_gib=args.max_memory_gib)
    elif args.command == "check-config":
        from analysis.pipeline.config import load_config_files, resolve_runs  # deferred: ~0.14 s (design.md, sec. 10)

        runs = resolve_runs(load_config_files(args.configfiles))
        print(json.dumps(runs, indent=2, sort_keys=True, allow_nan=False))
    elif args.command == "config-docs":
        return _config_docs(args)
    elif args.command == "schema":
        import yaml  # deferred: with the config checker below

        from analysis.pipeline.config import load_schema  # deferred: ~0.14 s (docs/design.md, section 10)

        print(yaml.safe_dump(load_schema(), sort_keys=False, width=110), end="")
    return 0


def _config_docs(args: argparse.Namespace) -> int:
    import yaml  # deferred: with the config checker below

    from analysis.pipeline.config import load_schema  # deferred: ~0.14 s (docs/design.md, section 10)
    from analysis.pipeline.config.docs import config_blocks, update_readme  # deferred: with the checker

    check_input_file(args.readme, "--readme")
    check_input_file(args.overlay, "--overlay")
    text = args.readme.read_text()
    overlay = yaml.safe_load(args.overlay.read_text()) or {}
    column = f"{args.overlay.resolve().parent.name}/{args.overlay.name}"  # config/swimmer.yaml from any cwd
    new = update_readme(text, config_blocks(load_schema(), overlay, column))
    if args.check:
        if new != text:
            log.error("%s: its key tables differ from the schema; run python -m analysis config-docs", args.readme)
            return 1
        log.info("%s: the key tables are the schema's", args.readme)
    elif new != text:
        write_text_atomic(args.readme, new)
        log.info("wrote %s", args.readme)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    configure_logging(args.verbose)
    try:
        return _run(args)
    except (ValueError, KeyError) as exc:  # analysis.pipeline.config.ConfigError is a ValueError
        log.error("bad input: %s", exc)
        return 2
    except OSError as exc:
        log.error("file error: %s", describe_os_error(exc))
        return 2
