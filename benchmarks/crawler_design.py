"""Design study of the hydrogel crawler: displacement per cycle of geometry variants at the nominal cycle.

Run:  python benchmarks/crawler_design.py [--cycles 3] [--variants NAME ...] [--json out.json]

The nominal cycle: a 3 h ramp from 50 to 25 C, a 3 h hold, a 3 h ramp to 55 C
and a 3 h hold (the first cycle starts at 50 C in drained equilibrium).
For each variant (a few settings changed from the plant's defaults) it
reports the centroid's displacement in every cycle (um and % of the cured
body length; positive towards +x, i.e. from A towards B), the swing of the
two segment areas, the loop they trace (the signed area enclosed by the
(A, B) area curve, normalised by the swings: 0 for a line), the contact
length range and the solver cost. The material, friction and gravity values
are never changed.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from fea.core.atomic import write_json_atomic
from fea.core.schedule import Schedule
from fea.fem.mesh import polygon_area
from fea.plants.crawler import CrawlerSettings, simulate_crawler

HOUR = 3600.0
VARIANTS = {
    "default": {},
    "thin_B": {"passive_B_m": 5e-5, "active_B_m": 5e-5, "linker_height_m": 2e-5, "linker_thickness_m": 3e-5},
    "thin_A": {"passive_A_m": 5e-5, "active_A_m": 5e-5, "linker_height_m": 2e-5, "linker_thickness_m": 3e-5},
    "active_down": {"floor_layer": "active"},
    "thin_B_active_down": {"passive_B_m": 5e-5, "active_B_m": 5e-5, "linker_height_m": 2e-5,
                           "linker_thickness_m": 3e-5, "floor_layer": "active"},
    "long_A": {"length_A_m": 1.6e-3, "length_B_m": 0.6e-3},
    "active_down_thin_A": {"passive_A_m": 5e-5, "active_A_m": 5e-5, "linker_height_m": 2e-5,
                           "linker_thickness_m": 3e-5, "floor_layer": "active"},
    "active_down_long_A": {"length_A_m": 1.6e-3, "length_B_m": 0.6e-3, "floor_layer": "active"},
}


def nominal_schedule(cycles: int) -> Schedule:
    times, temps = [0.0], [50.0]
    for k in range(cycles):
        t0 = 12 * HOUR * k
        times += [t0 + 3 * HOUR, t0 + 6 * HOUR, t0 + 9 * HOUR, t0 + 12 * HOUR]
        temps += [25.0, 25.0, 55.0, 55.0]
    return Schedule(times, temps)


def study(name: str, cycles: int) -> dict:
    settings = CrawlerSettings(output_dt_s=600.0, **VARIANTS[name])
    start = time.process_time()
    rec = simulate_crawler(nominal_schedule(cycles), settings)
    cpu = time.process_time() - start
    x = rec.pose[:, 0]
    per_cycle = int(round(12 * HOUR / settings.output_dt_s))
    ends = np.arange(0, len(x), per_cycle)
    dx = np.diff(x[ends])
    a, b = rec.shape[:, 0] / rec.shape[0, 0], rec.shape[:, 1] / rec.shape[0, 1]
    last = slice(ends[-2], ends[-1] + 1)
    swing_a, swing_b = float(np.ptp(a[last])), float(np.ptp(b[last]))
    loop = polygon_area(np.column_stack([a[last], b[last]])) / max(swing_a * swing_b, 1e-30)
    return {"variant": name, "changes": VARIANTS[name], "body_length_m": settings.body_length_m,
            "dx_per_cycle_um": (dx * 1e6).tolist(), "dx_per_cycle_percent": (100 * dx / settings.body_length_m).tolist(),
            "area_swing_A": swing_a, "area_swing_B": swing_b, "loop": float(loop),
            "contact_length_mm": [1e3 * min(rec.solver_stats["contact_length_m"]),
                                  1e3 * max(rec.solver_stats["contact_length_m"])],
            "steps": rec.solver_stats["steps"], "newton_iterations": rec.solver_stats["newton_iterations"],
            "cpu_s": cpu}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=3)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--json", default=None, help="write the results here (atomically)")
    args = parser.parse_args()
    rows = []
    for name in args.variants:
        row = study(name, args.cycles)
        rows.append(row)
        print(f"{name:>20}: dx per cycle {', '.join(f'{v:+.2f}' for v in row['dx_per_cycle_um'])} um "
              f"({row['dx_per_cycle_percent'][-1]:+.3f} % of L in the last), area swing A {row['area_swing_A']:.3f} "
              f"B {row['area_swing_B']:.3f}, loop {row['loop']:+.3f}, contact {row['contact_length_mm'][0]:.3f}-"
              f"{row['contact_length_mm'][1]:.3f} mm, {row['steps']} steps, {row['cpu_s']:.0f} s CPU", flush=True)
        if args.json:
            write_json_atomic(args.json, {"cycles": args.cycles, "variants": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
