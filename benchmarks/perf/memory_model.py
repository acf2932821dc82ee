"""Peak memory of one simulation against its mesh: the measurements behind fea.core.resources' memory model.

Run:  python -m benchmarks.perf.memory_model [--json docs/memory_model.json] [--only NAME ...]
      python -m benchmarks.perf.memory_model --rescore docs/memory_model.json --json docs/memory_model.json

Each case runs in its own fresh process (one core): the simulation of
``python -m fea simulate`` (:func:`fea.cache.simulate_cached` into a
temporary cache, then :func:`fea.cache.publish` of the record), after which
the child reports its peak resident set (``resource.getrusage``,
``ru_maxrss``), the mesh counts of :func:`fea.core.resources.block_grid_size`,
the real mesh's DOF count (the record's ``solver_stats``) and the model's
estimate (:meth:`fea.plants.registry.Plant.estimate_resources`).

The mesh cases run a short ramp (50 to 45 C in 60 s, about 15-25 time steps
with the drained start): the peak is reached at the first factorisations and
does not grow with more steps. The record cases hold 50 C for hours with
outputs every second, so the record's contours dominate. The swimmer case
runs the most pose steps the swimmer allows (``MAX_POSE_STEPS``).

The fit: non-negative least squares of the peak over the model's terms
(:func:`fea.core.resources.fe_peak_memory_gib`: a base, per element, per DOF
and node line across, per contour node and output), reported with the
ratio of each measurement to the model's shipped coefficients (all must be
below 1: the shipped model is conservative).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
HOLD = "hold"
RAMP = "ramp"

#: name -> (plant, settings, schedule kind, duration s, output_dt_s)
CASES = {
    "crawler_default": ("crawler", {}, RAMP, 60.0, 30.0),
    "crawler_el50": ("crawler", {"element_length_m": 5e-5}, RAMP, 60.0, 30.0),
    "crawler_el25": ("crawler", {"element_length_m": 2.5e-5}, RAMP, 60.0, 30.0),
    "crawler_el10": ("crawler", {"element_length_m": 1e-5}, RAMP, 60.0, 30.0),
    "crawler_el5": ("crawler", {"element_length_m": 5e-6}, RAMP, 60.0, 30.0),
    "crawler_epl4": ("crawler", {"elements_per_layer": 4}, RAMP, 60.0, 30.0),
    "crawler_epl16": ("crawler", {"elements_per_layer": 16}, RAMP, 60.0, 30.0),
    "crawler_epl64": ("crawler", {"elements_per_layer": 64}, RAMP, 60.0, 30.0),
    "bilayer_16x4x4": ("hydrogel", {"problem": "bilayer"}, RAMP, 60.0, 30.0),
    "bilayer_64x8x8": ("hydrogel", {"problem": "bilayer", "nx": 64, "ny_active": 8, "ny_passive": 8},
                       RAMP, 60.0, 30.0),
    "bilayer_256x8x8": ("hydrogel", {"problem": "bilayer", "nx": 256, "ny_active": 8, "ny_passive": 8},
                        RAMP, 60.0, 30.0),
    "bilayer_64x32x32": ("hydrogel", {"problem": "bilayer", "nx": 64, "ny_active": 32, "ny_passive": 32},
                         RAMP, 60.0, 30.0),
    "bilayer_512x8x8": ("hydrogel", {"problem": "bilayer", "nx": 512, "ny_active": 8, "ny_passive": 8},
                        RAMP, 60.0, 30.0),
    "bilayer_128x32x32": ("hydrogel", {"problem": "bilayer", "nx": 128, "ny_active": 32, "ny_passive": 32},
                          RAMP, 60.0, 30.0),
    "crawler_default_record": ("crawler", {}, HOLD, 40000.0, 1.0),
    "crawler_el25_record": ("crawler", {"element_length_m": 2.5e-5}, HOLD, 10000.0, 1.0),
    "bilayer_512x2x2_record": ("hydrogel", {"problem": "bilayer", "nx": 512, "ny_active": 2, "ny_passive": 2},
                               HOLD, 20000.0, 1.0),
}


def schedule_of(kind: str, duration_s: float):
    from fea.core.schedule import Schedule

    end = 45.0 if kind == RAMP else 50.0
    return Schedule(np.array([0.0, duration_s]), np.array([50.0, end]))


def swimmer_case() -> tuple:
    """The swimmer at its most pose steps: 64 substeps per 120 s output over MAX_POSE_STEPS / 64 intervals."""
    from fea.plants.swimmer import MAX_POSE_STEPS

    intervals = MAX_POSE_STEPS // 64
    return "swimmer", {"substeps": 64, "output_dt_s": 120.0}, HOLD, 120.0 * intervals, 120.0


def one_case(name: str) -> dict:
    """Run one case in this process and report its peak resident memory and its counts."""
    from fea.cache import SimulationCache, publish, simulate_cached
    from fea.core.resources import ResourceLimits
    from fea.plants.registry import get_plant

    plant_name, overrides, kind, duration_s, output_dt_s = swimmer_case() if name == "swimmer_max" else CASES[name]
    settings = {**overrides, "output_dt_s": output_dt_s}
    schedule = schedule_of(kind, duration_s)
    plant = get_plant(plant_name)
    points = len(schedule.output_grid(output_dt_s))
    estimate = plant.estimate_resources(settings, points)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    wall = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cache = SimulationCache(Path(tmp) / "cache")
        record, _ = simulate_cached(plant_name, settings, schedule, cache)
        publish(record, Path(tmp) / "record.h5", cache)
    wall = time.perf_counter() - wall
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1024**3
    stats = record.solver_stats
    out = {"case": name, "plant": plant_name, "settings": overrides, "schedule": kind, "duration_s": duration_s,
           "output_points": points, "peak_rss_gib": round(peak, 4),
           "rss_before_gib": round(before * 1024 / 1024**3, 4), "wall_s": round(wall, 1),
           "model_gib": None if estimate is None else round(estimate.memory_gib, 4),
           "estimated_dofs": None if estimate is None else estimate.dofs,
           "default_limits_pass": estimate is None or estimate.within(ResourceLimits())}
    if plant_name != "swimmer":
        size = estimate.mesh
        out.update({"dof": int(stats["dof"]), "elements": size.elements, "lines_across": size.lines_across,
                    "contour_nodes": size.contour_nodes, "steps": stats["steps"],
                    "newton_iterations": stats["newton_iterations"], "factorisations": stats["factorisations"]})
    else:
        out["pose_steps"] = int(stats["pose_steps"])
    return out


def rescore(row: dict) -> dict:
    """``row`` with the model's estimate and the default limits' verdict recomputed by the current code."""
    from fea.core.resources import ResourceLimits
    from fea.plants.registry import get_plant

    plant = get_plant(row["plant"])
    settings = {**row["settings"], "output_dt_s": swimmer_case()[4] if row["case"] == "swimmer_max" else
                CASES[row["case"]][4]}
    estimate = plant.estimate_resources(settings, row["output_points"])
    return {**row, "model_gib": None if estimate is None else round(estimate.memory_gib, 4),
            "estimated_dofs": None if estimate is None else estimate.dofs,
            "default_limits_pass": estimate is None or estimate.within(ResourceLimits())}


def fit(rows: list[dict]) -> dict:
    """Non-negative least squares of the FE peaks (GiB) over the model's four terms."""
    from scipy.optimize import nnls

    from fea.core.resources import fe_memory_terms

    fe = [r for r in rows if r["plant"] != "swimmer"]
    A = np.array([fe_memory_terms(r["elements"], r["dof"], r["lines_across"], r["output_points"],
                                  r["contour_nodes"]) for r in fe])
    y = np.array([r["peak_rss_gib"] for r in fe])
    coef, _ = nnls(A, y)
    names = ("base_gib", "gib_per_element", "gib_per_dof_line", "gib_per_contour_point")
    return {"coefficients": dict(zip(names, coef.tolist())),
            "fitted_over_measured": (A @ coef / y).round(3).tolist(), "cases": [r["case"] for r in fe]}


def _number(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.memory_model", description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="write the measurements and the fit here")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME",
                        help=f"run only these cases (of {sorted(CASES) + ['swimmer_max']})")
    parser.add_argument("--rescore", type=Path, default=None, metavar="JSON",
                        help="measure nothing: recompute the model's columns and the fit of the rows in JSON "
                             "(after a change of fea.core.resources.MEMORY_MODEL)")
    parser.add_argument("--one", default=None, help=argparse.SUPPRESS)  # a single case (a child process)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(one_case(args.one)))
        return 0
    if args.rescore is not None:
        rows = [rescore(row) for row in json.loads(args.rescore.read_text())["rows"]]
    else:
        rows = []
        for name in args.only or [*CASES, "swimmer_max"]:
            out = subprocess.run([sys.executable, "-m", __spec__.name, "--one", name], capture_output=True, text=True,
                                 cwd=REPO)
            if out.returncode != 0:
                print(f"{name}: failed\n{out.stderr[-2000:]}", file=sys.stderr)
                return 1
            row = json.loads(out.stdout.splitlines()[-1])
            rows.append(row)
            print(json.dumps(row), flush=True)
    result = {"rows": rows}
    if sum(r["plant"] != "swimmer" for r in rows) >= 4:
        result["fit"] = fit(rows)
        print(json.dumps(result["fit"], indent=1))
    print("\n| case | DOF | elements | lines across | contour nodes x outputs | peak GiB | model GiB | "
          "measured / model | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        contour = f"{r['contour_nodes']} x {r['output_points']}" if "contour_nodes" in r else \
            f"{r['pose_steps']} pose steps"
        print(f"| {r['case']} | {r.get('dof', '-')} | {r.get('elements', '-')} | {r.get('lines_across', '-')} | "
              f"{contour} | {r['peak_rss_gib']:.3f} | {_number(r['model_gib'], '.3f')} | "
              f"{_number(r['model_gib'] and r['peak_rss_gib'] / r['model_gib'], '.2f')} | {r['wall_s']:.0f} |")
    if args.json is not None:
        from fea.core.atomic import write_json_atomic

        write_json_atomic(args.json, result, sort_keys=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
