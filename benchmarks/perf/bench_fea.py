"""Gel solver benchmark: one Newton iteration's cost against DOF, split into its parts.

Run:  python -m benchmarks.perf.bench_fea [--repeats N] [--cycle-only]

For bilayer meshes of increasing size: element work (material law and
element matrices) with the compiled kernel and with the NumPy reference
kernel, scatter into the fixed CSR pattern, sparse LU factorisation of the
scaled free system (COLAMD column order, the solver's pivot threshold) by
SuperLU and by ``fea.fem.sparse_lu`` (a full factorisation, and the
refactorisation of new values on the same pattern, which is what Newton
mostly does), and the triangular solves of both. Then the nominal bilayer cycle (3 h ramp to 25 C, 3 h
ramp to 55 C) at the default settings: one untimed warm-up run (numba's
cache), then the median wall and CPU time of the repeats, all in one
process. On a shared machine the CPU time is the single-core cost; the wall
time includes waiting for the other jobs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fea.fem.assembly import assemble, gel_kernel
from fea.fem.newton import PIVOT_THRESHOLD
from fea.fem.pattern_lu import fill_reducing_order
from fea.fem.sparse_lu import lu_factor, lu_refactor, lu_solve
from fea.plants.hydrogel import HydrogelSettings, build_problem
from fea.fem.newton import residual_scales as _scales


def measure(nx: int, ny: int, repeats: int) -> dict:
    settings = HydrogelSettings(problem="bilayer", nx=nx, ny_active=ny, ny_passive=ny)
    problem = build_problem(settings)
    mesh, disc, fixed = problem.mesh, problem.disc, problem.fixed
    rng = np.random.default_rng(0)
    U = np.zeros(disc.n_dof)
    U[: 2 * mesh.n_nodes] = 1e-3 * mesh.nodes.ravel() + 1e-8 * rng.normal(size=2 * mesh.n_nodes)
    # without the out-of-plane stretch: the Newton solver eliminates it around this block's LU
    free = np.setdiff1d(np.arange(mesh.n_dof), fixed)
    scale, L = _scales(disc, 320.0, 60.0)
    cols = np.where(free < 2 * mesh.n_nodes, L, 8.314 * 320.0)
    parts = {"element_s": [], "element_numpy_s": [], "scatter_s": [], "factor_s": [], "solve_s": [],
             "full_s": [], "refactor_s": [], "own_solve_s": []}
    assemble(disc, U, U, 320.0, 60.0)  # compile or load the kernel
    for _ in range(repeats):
        t = {}
        assemble(disc, U, U, 320.0, 60.0, timings=t, bulk=gel_kernel)
        parts["element_numpy_s"].append(t["element_s"])
        R, K = assemble(disc, U, U, 320.0, 60.0, timings=t)
        parts["element_s"].append(t["element_s"])
        parts["scatter_s"].append(t["scatter_s"])
        Kff = (sp.diags(1 / scale[free]) @ K[free][:, free] @ sp.diags(cols)).tocsc()
        start = time.perf_counter()
        lu = spla.splu(Kff, permc_spec="COLAMD", diag_pivot_thresh=PIVOT_THRESHOLD)
        parts["factor_s"].append(time.perf_counter() - start)
        start = time.perf_counter()
        lu.solve(R[free] / scale[free])
        parts["solve_s"].append(time.perf_counter() - start)
        order = fill_reducing_order(Kff.indptr, Kff.indices, Kff.data, "COLAMD")
        start = time.perf_counter()
        factors = lu_factor(Kff.indptr, Kff.indices, Kff.data, order, PIVOT_THRESHOLD)
        parts["full_s"].append(time.perf_counter() - start)
        perturbed = 1.001 * Kff.data  # new values, the same pivot ratios: the refactorisation's work
        start = time.perf_counter()
        factors = lu_refactor(factors, perturbed, Kff.indptr, Kff.indices)
        parts["refactor_s"].append(time.perf_counter() - start)
        start = time.perf_counter()
        lu_solve(factors, R[free] / scale[free])
        parts["own_solve_s"].append(time.perf_counter() - start)
    return {"dof": mesh.n_dof, **{k: statistics.median(v) for k, v in parts.items()}}


def nominal_cycle(repeats: int) -> dict:
    """Wall and CPU time of the default bilayer through 3 h ramped cooling to 25 C and 3 h ramped heating to 55 C."""
    from fea.plants.hydrogel import simulate_hydrogel
    from fea.core.schedule import Schedule

    schedule = Schedule([0.0, 3 * 3600.0, 6 * 3600.0], [50.0, 25.0, 55.0])
    settings = HydrogelSettings(problem="bilayer")
    simulate_hydrogel(schedule, settings)  # warm-up: numba's cache, imports
    wall, cpu, stats = [], [], None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        stats = simulate_hydrogel(schedule, settings).solver_stats
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return {"median_s": statistics.median(wall), "median_cpu_s": statistics.median(cpu), **stats}


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf.bench_fea", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cycle-only", action="store_true", help="skip the per-iteration split")
    args = parser.parse_args()
    print(f"{'dof':>7} {'element ms':>11} {'numpy ms':>9} {'scatter ms':>11} {'SuperLU ms':>11} {'solve ms':>9} "
          f"{'full LU ms':>11} {'refactor ms':>12} {'solve ms':>9}")
    for nx, ny in (() if args.cycle_only else ((16, 2), (16, 4), (40, 4), (80, 8), (128, 12))):
        r = measure(nx, ny, args.repeats)
        print(f"{r['dof']:>7} {1e3 * r['element_s']:>11.1f} {1e3 * r['element_numpy_s']:>9.1f} "
              f"{1e3 * r['scatter_s']:>11.1f} {1e3 * r['factor_s']:>11.1f} {1e3 * r['solve_s']:>9.1f} "
              f"{1e3 * r['full_s']:>11.1f} {1e3 * r['refactor_s']:>12.1f} {1e3 * r['own_solve_s']:>9.1f}")
    c = nominal_cycle(max(3, args.repeats // 2))
    print(f"bilayer nominal cycle ({c['dof']} DOF, default settings): median wall {c['median_s']:.2f} s, "
          f"CPU {c['median_cpu_s']:.2f} s, {c['steps']} steps, "
          f"{c['newton_iterations']} Newton iterations, {c['factorisations']} factorisations, "
          f"{c['rejected_error'] + c['rejected_newton']} rejected")


if __name__ == "__main__":
    main()
