"""Command line: ``python -m fea simulate ...``.

Exit status: 0 on success, 2 for bad input (settings, schedule, record, or a
file or folder that cannot be read or written), 1 for a solver failure. Errors
are logged on one line that names the value or the path. ``simulate`` checks
its output paths (``--out``, ``--provenance``) and ``--cache`` (an existing
folder must be readable; writable only to store a miss) before simulating.
``check-cache`` exits 1 if any entry is invalid and lists each with its path
and the reason.

Resource limits: ``simulate`` rejects settings whose estimated mesh unknowns
or peak memory (:mod:`fea.core.resources`, from the settings and the
schedule's number of outputs alone) exceed ``--max-dofs`` or
``--max-memory-gib``, with exit 2, before any mesh is built.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from fea.cache import SimulationCache, publish, simulate_cached
from fea.core.errors import ConvergenceError
from fea.plants.registry import PLANTS
from fea.core.clitools import base_parser, configure_logging
from fea.core.atomic import write_json_atomic
from fea.core.paths import (PathError, check_cache_folder, check_output_file, check_output_folder,
                            describe_os_error)
from fea.core.resources import (DEFAULT_MAX_DOFS, DEFAULT_MAX_MEMORY_GIB, MAX_DOFS_RANGE, MAX_MEMORY_GIB_RANGE,
                                ResourceLimits)
from fea.core.schedule import load_schedule
from fea.core.settings import load_settings_file

log = logging.getLogger("fea")


def _parser() -> argparse.ArgumentParser:
    parser, sub = base_parser("python -m fea", "gelcrawl forward simulators")
    sim = sub.add_parser("simulate", help="simulate one temperature schedule and write a record")
    sim.add_argument("--plant", required=True, choices=sorted(PLANTS), help="which simulator")
    sim.add_argument("--settings", required=True, type=Path, help="plant settings (YAML mapping)")
    sim.add_argument("--schedule", required=True, type=Path, help="schedule W.json (breakpoints)")
    sim.add_argument("--out", required=True, type=Path, help="record to write (HDF5)")
    sim.add_argument("--cache", type=Path, default=None, help="content-addressed cache folder")
    sim.add_argument("--provenance", type=Path, default=None,
                     help="also write a JSON note of the key, cache hit and wall time")
    # resource limits (fea/core/resources.py): checked on the estimate from the settings before anything runs
    sim.add_argument("--max-dofs", type=int, default=DEFAULT_MAX_DOFS,
                     help=f"most unknowns of a finite-element mesh (default {DEFAULT_MAX_DOFS}; range "
                          f"{list(MAX_DOFS_RANGE)})")
    sim.add_argument("--max-memory-gib", type=float, default=DEFAULT_MAX_MEMORY_GIB,
                     help=f"most estimated peak memory of the simulation, GiB (default {DEFAULT_MAX_MEMORY_GIB}; "
                          f"range {list(MAX_MEMORY_GIB_RANGE)})")
    chk = sub.add_parser("check-cache", help="verify every cache entry; exit 1 if any is invalid")
    chk.add_argument("--cache", type=Path, required=True, help="cache folder")
    chk.add_argument("--remove-stale", action="store_true",
                     help="delete temporary files left by killed writers")
    ver = sub.add_parser("verify", help="run the solver verification suite; exit 1 if any check fails")
    ver.add_argument("--json", type=Path, default=None, help="also write the results as JSON")
    ver.add_argument("--only", nargs="+", default=None, metavar="NAME",
                     help="run only these check groups (mms, free_swelling, kinetics, mass_conservation, "
                          "tangent_check, oscillation, bilayer)")
    ver.add_argument("--quick", action="store_true", help="cheaper settings (fewer meshes and temperatures)")
    fig = sub.add_parser("figures", help="crawler record: snapshots coloured by swelling, area loop, displacement")
    fig.add_argument("record", type=Path, help="a crawler record (HDF5)")
    fig.add_argument("--out-dir", type=Path, required=True, help="folder for the PNG files")
    fig.add_argument("--cycle", type=int, default=None, help="cycle of the snapshots (default: the last)")
    gait = sub.add_parser("gait", help="crawler record: each segment's contact, weight and sliding per half-cycle")
    gait.add_argument("record", type=Path, help="a crawler record (HDF5)")
    gait.add_argument("--cycle", type=int, default=None, help="which cycle (default: the last)")
    gait.add_argument("--json", type=Path, default=None, help="also write the table as JSON")
    ani = sub.add_parser("animate", help="crawler record: an animation of one cycle (.gif, or .mp4 with ffmpeg)")
    ani.add_argument("record", type=Path, help="a crawler record (HDF5)")
    ani.add_argument("--out", type=Path, required=True, help="animation file (.gif or .mp4)")
    ani.add_argument("--cycle", type=int, default=None, help="which cycle (default: the last)")
    ani.add_argument("--fps", type=int, default=12, help="frames per second")
    ver.add_argument("--tolerance-scale", type=float, default=1.0, metavar="FACTOR",
                     help="multiply every tolerance (0 makes every inexact check fail; for testing the exit status)")
    return parser


def _verify(args: argparse.Namespace) -> int:
    from fea.verify import CHECKS, format_table, run  # deferred: ~0.5 s (docs/design.md, section 10)

    if args.only is not None:
        unknown = sorted(set(args.only) - set(CHECKS))
        if unknown:
            raise ValueError(f"--only: unknown check group(s) {unknown}; choose from {list(CHECKS)}")
    if not args.tolerance_scale >= 0:
        raise ValueError(f"--tolerance-scale must be >= 0, got {args.tolerance_scale!r}")
    if args.json is not None:
        check_output_file(args.json, "--json")
    start = time.perf_counter()
    results = run(args.only, quick=args.quick, tolerance_scale=args.tolerance_scale)
    wall = time.perf_counter() - start
    results["summary"]["wall_time_s"] = round(wall, 1)
    print(format_table(results["checks"]))
    s = results["summary"]
    print(f"\nverification: {s['verification']['passed']} passed, {s['verification']['failed']} failed; "
          f"identities (not verification): {s['identity']['passed']} passed, {s['identity']['failed']} failed; "
          f"{s['reports']} reports, {len(s['skipped'])} skipped; {wall:.0f} s")
    for name in s["failed_checks"]:
        print(f"FAILED: {name}")
    if args.json is not None:
        write_json_atomic(args.json, results, sort_keys=False)
    return 0 if s["all_passed"] else 1


def _check_cache(args: argparse.Namespace) -> int:
    if args.cache.exists() and not args.cache.is_dir():
        raise PathError(f"--cache {args.cache} is a file, not a cache folder")
    if not args.cache.is_dir():
        raise PathError(f"--cache {args.cache}: cache folder not found")
    report = SimulationCache(args.cache).verify(remove_stale=args.remove_stale)
    print(json.dumps(report, indent=2))
    return 1 if report["invalid"] else 0


def _check_resources(args: argparse.Namespace, settings: dict, schedule) -> None:
    """Reject settings whose estimated DOFs or peak memory exceed ``--max-dofs`` / ``--max-memory-gib``.

    The estimate (:meth:`fea.plants.registry.Plant.check_resources`) comes
    from the settings and the schedule's number of outputs alone, before any
    mesh is built or the cache is looked up; a :class:`SettingsError` (exit 2).
    """
    limits = ResourceLimits(args.max_dofs, args.max_memory_gib, names=("--max-dofs", "--max-memory-gib"))
    plant = PLANTS[args.plant]
    dt = plant.canonical_settings(settings).get("output_dt_s")
    if dt is not None:
        plant.check_resources(settings, len(schedule.output_grid(dt, key=f"{args.plant} setting 'output_dt_s'")),
                              limits)


def _simulate(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    settings = load_settings_file(args.settings)
    schedule = load_schedule(args.schedule)
    check_output_file(args.out, "--out")
    if args.provenance is not None:
        check_output_file(args.provenance, "--provenance")
    if args.cache is not None:
        check_cache_folder(args.cache, "--cache")  # read-only is fine: its hits are served, misses not stored
    _check_resources(args, settings, schedule)
    cache = SimulationCache(args.cache) if args.cache is not None else None
    record, hit = simulate_cached(args.plant, settings, schedule, cache)
    publish(record, args.out, cache)
    wall = time.perf_counter() - start
    log.info("%s %s -> %s (%s, %.2f s)", args.plant, args.schedule, args.out,
             "cache hit" if hit else "simulated", wall)
    if args.provenance is not None:
        note = {"key": record.key, "cache_hit": hit, "plant": args.plant,
                "wall_time_s": wall, "solver_stats": record.solver_stats}
        write_json_atomic(args.provenance, note)
    return 0


def _figures(args: argparse.Namespace) -> int:
    from fea.core.record import read_record  # deferred: with fea.viz
    from fea.viz import write_figures  # deferred: the plotting command only (docs/design.md, section 10)

    check_output_folder(args.out_dir, "--out-dir")
    for path in write_figures(read_record(args.record), args.out_dir, args.cycle):
        log.info("wrote %s", path)
    return 0


def _gait(args: argparse.Namespace) -> int:
    from fea.core.record import read_record  # deferred: with fea.viz
    from fea.gait import gait_table, half_cycle_gait  # deferred: the gait command only
    from fea.viz import cycle_frames  # deferred: the gait command only

    if args.json is not None:
        check_output_file(args.json, "--json")
    record = read_record(args.record)
    halves = half_cycle_gait(record, cycle_frames(record, args.cycle))
    print(gait_table(halves))
    if args.json is not None:
        write_json_atomic(args.json, {"record": str(args.record), "cycle": args.cycle, "halves": halves})
    return 0


def _animate(args: argparse.Namespace) -> int:
    from fea.core.record import read_record  # deferred: with fea.viz
    from fea.viz import animate_record  # deferred: the plotting command only (docs/design.md, section 10)

    check_output_file(args.out, "--out")
    log.info("wrote %s", animate_record(read_record(args.record), args.out, args.cycle, args.fps))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    configure_logging(args.verbose)
    try:
        commands = {"check-cache": _check_cache, "verify": _verify, "simulate": _simulate, "figures": _figures,
                    "gait": _gait, "animate": _animate}
        return commands[args.command](args)
    except ConvergenceError as exc:
        log.error("simulation failed: %s", exc)
        return 1
    except ValueError as exc:
        log.error("bad input: %s", exc)
        return 2
    except OSError as exc:
        log.error("file error: %s", describe_os_error(exc))
        return 2
