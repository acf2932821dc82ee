"""The bilayer's curvature history against a converged reference: the time tolerance and the mesh, one at a time.

Runs the hydrogel bilayer (``problem: bilayer``) over one nominal cycle (3 h ramp from 50 to 25 C, 3 h
hold, 3 h ramp to 55 C, 3 h hold) at its defaults, with ``time_rtol`` divided by 4, 16 and 64, with the
mesh refined 2x, and with both (the reference). For each it reports the largest difference of the
curvature history from the reference's, in % of the reference's peak curvature, the time at which the
curvature first turns negative, and the range of the out-of-plane stretch::

    python -m benchmarks.studies.bilayer_convergence --json results/bilayer_convergence.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.studies.crawler_design import nominal_schedule
from fea.core.atomic import write_json_atomic

#: (name, settings changed from the bilayer's defaults); the last is the reference
CASES = (("default", {}), ("time_rtol / 4", {"time_rtol": 2.5e-3}), ("time_rtol / 16", {"time_rtol": 6.25e-4}),
         ("time_rtol / 64", {"time_rtol": 1.5625e-4}), ("mesh 2x", {"nx": 32, "ny_active": 8, "ny_passive": 8}),
         ("mesh 2x, time_rtol / 64", {"nx": 32, "ny_active": 8, "ny_passive": 8, "time_rtol": 1.5625e-4}))


def first_sign_change_min(t_s: np.ndarray, curvature: np.ndarray) -> float | None:
    """Minutes at which ``curvature`` first crosses from positive to non-positive (linear between outputs)."""
    i = np.flatnonzero((curvature[:-1] > 0) & (curvature[1:] <= 0))
    if i.size == 0:
        return None
    i = int(i[0])
    return float(t_s[i] + (t_s[i + 1] - t_s[i]) * curvature[i] / (curvature[i] - curvature[i + 1])) / 60.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args(argv)
    from fea.plants.hydrogel import HydrogelSettings, simulate_hydrogel

    runs = {}
    for name, changes in CASES:
        cpu = time.process_time()
        record = simulate_hydrogel(nominal_schedule(1), HydrogelSettings(problem="bilayer", **changes))
        stretch = np.asarray(record.solver_stats["stretch_z"])
        runs[name] = {"changes": changes, "curvature": record.shape[:, 2], "time_s": record.time_s,
                      "stretch_z": [float(stretch.min()), float(stretch.max())],
                      "steps": record.solver_stats["steps"], "cpu_s": time.process_time() - cpu}
        print(f"{name}: {runs[name]['steps']} steps, {runs[name]['cpu_s']:.1f} s CPU", flush=True)
    ref = runs[CASES[-1][0]]
    peak = float(np.max(np.abs(ref["curvature"])))
    rows = []
    print("\n| case | error of the curvature history, % of the peak | first negative, min | stretch_z range | steps |")
    print("|---|---|---|---|---|")
    for name, run in runs.items():
        error = 100 * float(np.max(np.abs(run["curvature"] - ref["curvature"]))) / peak
        turn = first_sign_change_min(run["time_s"], run["curvature"])
        rows.append({"case": name, "changes": run["changes"], "error_percent_of_peak": error,
                     "first_negative_min": turn, "stretch_z": run["stretch_z"], "steps": run["steps"],
                     "cpu_s": run["cpu_s"]})
        print(f"| {name} | {error:.2f} | {turn:.1f} | {run['stretch_z'][0]:.4f}-{run['stretch_z'][1]:.4f} | "
              f"{run['steps']} |")
    print(f"\nreference peak curvature {peak:.1f} 1/m")
    if args.json is not None:
        write_json_atomic(args.json, {"peak_curvature_per_m": peak, "cases": rows}, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
