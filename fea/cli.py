"""Command line: ``python -m fea simulate ...``.

Exit status: 0 on success, 2 for bad input (settings, schedule, record),
1 for a solver failure. Errors are logged on one line that names the value.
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
from fea.core.atomic import atomic_path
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
    chk = sub.add_parser("check-cache", help="verify every cache entry; exit 1 if any is invalid")
    chk.add_argument("--cache", type=Path, required=True, help="cache folder")
    chk.add_argument("--remove-stale", action="store_true",
                     help="delete temporary files left by killed writers")
    ver = sub.add_parser("verify", help="run the solver verification suite and print computed against analytic")
    ver.add_argument("--json", type=Path, default=None, help="also write the results as JSON")
    return parser


def _verify(args: argparse.Namespace) -> int:
    from fea.verify import run_all

    results = run_all()
    rows = [("check", "computed", "analytic / bound", "error")]
    for r in results["free_swelling"]:
        rows.append((f"free swelling J at {r['T_C']:g} C", f"{r['volume_ratio_fe']:.10f}",
                     f"{r['volume_ratio_analytic']:.10f}", f"{r['rel_error']:.1e}"))
    k = results["kinetics"]
    rows += [("kinetics vs plane-sheet series", f"max |diff| {k['max_abs_error']:.4f}", "<= 0.02", ""),
             ("half time, 2 x thickness", f"{k['half_time_ratio_double_thickness']:.4f}", "4", ""),
             ("half time, 10 x D", f"{k['half_time_ratio_tenfold_diffusivity']:.4f}", "10", "")]
    m = results["mass_conservation"]
    rows.append(("solvent gained vs boundary flux", f"{m['integrated_flux_mol_per_m']:.6e}",
                 f"{m['solvent_gained_mol_per_m']:.6e}", f"{m['rel_error']:.1e}"))
    rows.append(("tangent vs finite differences", f"{results['tangent_check']['max_rel_error']:.1e}", "<= 1e-6", ""))
    for o in results["oscillation"]:
        rows.append((f"mu excursion, first step {o['first_step_over_h2_per_Dc']:g} h^2/Dc",
                     f"{o['max_excursion_fraction']:.2e}", "<= 0.01 (steps >= 0.2 h^2/Dc)", ""))
    for b in results["bilayer"]:
        rows.append((f"bilayer curvature {b['T_C']:.2f} C, mesh {b['mesh'][0]}x{b['mesh'][1]}",
                     f"{b['curvature_fe_1_per_m']:.3f} 1/m", f"{b['curvature_timoshenko_1_per_m']:.3f} (Timoshenko)",
                     f"{b['rel_error']:.1e}" + ("" if b["small_mismatch"] else " (large)")))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
    if args.json is not None:
        with atomic_path(args.json) as tmp:
            tmp.write_text(json.dumps(results, indent=2) + "\n")
    return 0


def _check_cache(args: argparse.Namespace) -> int:
    if not args.cache.is_dir():
        raise ValueError(f"cache folder not found: {args.cache}")
    report = SimulationCache(args.cache).verify(remove_stale=args.remove_stale)
    print(json.dumps(report, indent=2))
    return 1 if report["invalid"] else 0


def _simulate(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    settings = load_settings_file(args.settings)
    schedule = load_schedule(args.schedule)
    cache = SimulationCache(args.cache) if args.cache is not None else None
    record, hit = simulate_cached(args.plant, settings, schedule, cache)
    publish(record, args.out, cache)
    wall = time.perf_counter() - start
    log.info("%s %s -> %s (%s, %.2f s)", args.plant, args.schedule, args.out,
             "cache hit" if hit else "simulated", wall)
    if args.provenance is not None:
        note = {"key": record.key, "cache_hit": hit, "plant": args.plant,
                "wall_time_s": wall, "solver_stats": record.solver_stats}
        with atomic_path(args.provenance) as tmp:
            tmp.write_text(json.dumps(note, indent=2, sort_keys=True) + "\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    configure_logging(args.verbose)
    try:
        commands = {"check-cache": _check_cache, "verify": _verify, "simulate": _simulate}
        return commands[args.command](args)
    except ConvergenceError as exc:
        log.error("simulation failed: %s", exc)
        return 1
    except ValueError as exc:
        log.error("bad input: %s", exc)
        return 2
