"""Design study of the hydrogel crawler: displacement per cycle of geometry variants at the nominal cycle.

Run:  python -m benchmarks.studies.crawler_design [--cycles 3] [--variants NAME ...] [--jobs 2] [--json out.json]

The nominal cycle: a 3 h ramp from 50 to 25 C, a 3 h hold, a 3 h ramp to 55 C
and a 3 h hold (the first cycle starts at 50 C in drained equilibrium).
For each variant (a few settings changed from the plant's defaults) it
reports the centroid's displacement in every cycle (um and % of the cured
body length; positive towards +x, i.e. from A towards B), the swing of the
two segment areas, the loop they trace (the signed area enclosed by the
(A, B) area curve, normalised by the swings: 0 for a line), the contact
length range, the mechanism read from the contact state of the last cycle
(:func:`fea.gait.half_cycle_gait`: per half-cycle, each segment's share of the
time on the floor, of the weight and of its contact that slides; the segment
that carries the most sticking weight holds the body) and the solver cost. The material, friction and gravity values are
never changed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from fea.core.atomic import write_json_atomic
from fea.core.errors import ConvergenceError
from fea.core.schedule import Schedule
from fea.fem.mesh import polygon_area
from fea.gait import half_cycle_gait
from fea.plants.crawler import CrawlerSettings, simulate_crawler
from fea.viz import cycle_frames

HOUR = 3600.0
UM = 1e-6
#: Changes from the plant's defaults (bilayer A 1.6 mm of 200 um pAAm on 125 um pNIPAM, bilayer B 0.8 mm of
#: 200 um pAAm on 100 um pNIPAM, the pNIPAM facing the floor, a 0.5 mm x 50 um linker 50 um above it).
VARIANTS = {
    "default": {},
    "pAAm_down": {"floor_layer": "passive"},
    "equal_pNIPAM": {"active_A_m": 100 * UM},
    "thicker_pNIPAM_B": {"active_A_m": 100 * UM, "active_B_m": 125 * UM},
    "thin_pAAm": {"passive_A_m": 150 * UM, "passive_B_m": 150 * UM},
    "thin_pAAm_100": {"passive_A_m": 100 * UM, "passive_B_m": 100 * UM},
    "short_A": {"length_A_m": 1.2e-3},
    "equal_lengths": {"length_A_m": 0.8e-3},
    "high_linker": {"linker_height_m": 150 * UM},
    "thick_linker": {"linker_thickness_m": 100 * UM},
    "first_cut": {"length_A_m": 1.2e-3, "passive_A_m": 100 * UM, "active_A_m": 100 * UM, "passive_B_m": 100 * UM,
                  "floor_layer": "passive"},
}


def parse_value(text: str):
    """A number or a string from the command line (``1`` -> 1, ``2.5e-4`` -> 0.00025, ``active``)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def nominal_schedule(cycles: int) -> Schedule:
    times, temps = [0.0], [50.0]
    for k in range(cycles):
        t0 = 12 * HOUR * k
        times += [t0 + 3 * HOUR, t0 + 6 * HOUR, t0 + 9 * HOUR, t0 + 12 * HOUR]
        temps += [25.0, 25.0, 55.0, 55.0]
    return Schedule(times, temps, cycle_start_s=[12 * HOUR * k for k in range(cycles)],
                    cycle_params=np.zeros((cycles, 0)), param_names=())


def study(name: str, cycles: int, common: dict | None = None) -> dict:
    settings = CrawlerSettings(**{"output_dt_s": 600.0, **(common or {}), **VARIANTS[name]})
    start = time.process_time()
    try:
        rec = simulate_crawler(nominal_schedule(cycles), settings)
    except ConvergenceError as exc:  # one failed variant must not lose the others
        return {"variant": name, "changes": VARIANTS[name], "error": str(exc)[:500],
                "cpu_s": time.process_time() - start}
    cpu = time.process_time() - start
    x = rec.pose[:, 0]
    per_cycle = int(round(12 * HOUR / settings.output_dt_s))
    ends = np.arange(0, len(x), per_cycle)
    dx = np.diff(x[ends])
    a, b = rec.shape[:, 0] / rec.shape[0, 0], rec.shape[:, 1] / rec.shape[0, 1]
    last = slice(ends[-2], ends[-1] + 1)
    swing_a, swing_b = float(np.ptp(a[last])), float(np.ptp(b[last]))
    loop = polygon_area(np.column_stack([a[last], b[last]])) / max(swing_a * swing_b, 1e-30)
    # mechanism, last cycle, from the contact state: per half-cycle, which segment carries the weight and
    # how much of its contact sticks (fea.gait); the holding segment carries the most sticking weight
    halves = half_cycle_gait(rec, cycle_frames(rec))
    gait = {h["half"]: {seg: {k: round(v, 3) for k, v in state.items()} for seg, state in h["segments"].items()}
            for h in halves}
    holds = {h["half"]: max(h["segments"], key=lambda seg: h["segments"][seg]["weight_share"]
                            * (1 - h["segments"][seg]["sliding_while_touching"])) for h in halves}
    half_dx = {h["half"]: h["dx_um"] for h in halves}
    return {"variant": name, "changes": VARIANTS[name], "body_length_m": settings.body_length_m,
            "dx_per_cycle_um": (dx * 1e6).tolist(), "dx_per_cycle_percent": (100 * dx / settings.body_length_m).tolist(),
            "area_swing_A": swing_a, "area_swing_B": swing_b, "loop": float(loop),
            "contact_length_mm": [1e3 * min(rec.solver_stats["contact_length_m"]),
                                  1e3 * max(rec.solver_stats["contact_length_m"])],
            "gait": gait, "holds": holds, "half_cycle_dx_um": half_dx,
            "steps": rec.solver_stats["steps"], "newton_iterations": rec.solver_stats["newton_iterations"],
            "cpu_s": cpu}


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.crawler_design",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=3)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--json", default=None, help="write the results here (atomically)")
    parser.add_argument("--jobs", type=int, default=1, help="variants simulated at once (one process each)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="settings changed for every variant (e.g. a coarser mesh for a screen)")
    args = parser.parse_args()
    common = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(study, name, args.cycles, common) for name in args.variants]
        for name, future in zip(args.variants, futures):
            row = future.result()
            rows.append(row)
            if "error" in row:
                print(f"{name:>20}: FAILED after {row['cpu_s']:.0f} s CPU: {row['error'][:300]}", flush=True)
                if args.json:
                    write_json_atomic(args.json, {"cycles": args.cycles, "common_settings": common, "variants": rows})
                continue
            print(f"{name:>20}: dx per cycle {', '.join(f'{v:+.2f}' for v in row['dx_per_cycle_um'])} um "
                  f"({row['dx_per_cycle_percent'][-1]:+.3f} % of L in the last), area swing A "
                  f"{row['area_swing_A']:.3f} B {row['area_swing_B']:.3f}, loop {row['loop']:+.3f}, contact "
                  f"{row['contact_length_mm'][0]:.3f}-{row['contact_length_mm'][1]:.3f} mm, held by "
                  + ", ".join(f"{seg} in {half} ({row['half_cycle_dx_um'][half]:+.1f} um)"
                              for half, seg in row["holds"].items())
                  + f", {row['steps']} steps, "
                  f"{row['cpu_s']:.0f} s CPU", flush=True)
            if args.json:
                write_json_atomic(args.json, {"cycles": args.cycles, "common_settings": common, "variants": rows})
    return 1 if any("error" in row for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
