"""The crawler's displacement per cycle against its mesh: the convergence table and a Richardson estimate.

Each case is one cycle simulated periodically as the workflow verifies it (the warm-up cycle, then
``verify_cycles`` cycles; ``dx`` is their mean, % of the body length) on one mesh: ``element_length_m``
along x, ``elements_per_layer`` through each layer, ``contact_points_per_edge`` on the floor. The cycles
are the nominal one (3 h ramp to 25 C, 3 h hold, 3 h ramp to 55 C, 3 h hold) and seeded uniform draws
from the config's full box. The Richardson estimate uses the three nested meshes of the refinement
path (each halving the element length and doubling the elements per layer), the observed order from
them, and every mesh's error against it::

    python -m benchmarks.studies.mesh_convergence --cycles nominal random:1 random:2 random:3 --jobs 2 \\
        --out results/mesh_convergence

``--set KEY=VALUE`` changes other crawler settings for every case of the run (its cases are filed apart:
``<out>/<cycle>/<mesh>_<KEY>=<VALUE>.json``), e.g. ``--set time_rtol=1.25e-3`` for the time error.

Resumable: each case is its own JSON file under ``<out>/<cycle>/``, written when it has finished; a
rerun skips finished cases. ``<out>/table.md`` and ``<out>/results.json`` are rewritten from all of
them at the end. One failed case is recorded with its error and does not stop the others.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread per worker process

import argparse  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from multiprocessing import get_context  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from analysis.report.convergence import richardson  # noqa: E402
from fea.core.atomic import read_json, write_json_atomic, write_text_atomic  # noqa: E402

log = logging.getLogger("mesh_convergence")

#: the nominal cycle in the six parameters (T_low, t_cool, eta_cool, T_high, t_heat, eta_heat)
NOMINAL = (25.0, 6.0, 0.5, 55.0, 6.0, 0.5)
#: meshes as (element length in um, elements per layer, contact points per edge)
DEFAULT_MESHES = ((200, 1, 5), (100, 1, 5), (100, 2, 5), (100, 4, 5), (50, 1, 5), (50, 2, 5), (50, 4, 5),
                  (25, 1, 5), (25, 2, 5), (25, 4, 5))
#: the nested refinement path of the Richardson estimate
PATH = ((100, 1, 5), (50, 2, 5), (25, 4, 5))


def cycle_params(name: str, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The six parameters of ``nominal`` or ``random:<seed>`` (uniform in the box ``[low, high]``)."""
    if name == "nominal":
        return np.array(NOMINAL)
    kind, _, seed = name.partition(":")
    if kind != "random" or not seed.isdigit():
        raise ValueError(f"cycle {name!r}: expected 'nominal' or 'random:<seed>' (e.g. random:1)")
    return low + np.random.default_rng(int(seed)).random(len(low)) * (high - low)


def mesh_name(mesh: tuple[int, int, int], extra: dict | None = None) -> str:
    """``h<um>um_n<layers>_c<points>``, with ``_<key>=<value>`` for every other setting changed."""
    return f"h{mesh[0]}um_n{mesh[1]}_c{mesh[2]}" + "".join(f"_{k}={v}" for k, v in sorted((extra or {}).items()))


def run_case(params: list[float], mesh: tuple[int, int, int], eval_cycles: int, parameterisation: str,
             initial_C: float, base: dict, features: dict) -> dict:
    """Simulate one cycle periodically on one mesh; its mean verified ``dx`` (% BL), cost and size."""
    from analysis.cycle.waveforms import build_schedule
    from analysis.features.extract import extract_features
    from fea.plants.crawler import CrawlerSettings, simulate_crawler

    settings = CrawlerSettings(**{**base, "element_length_m": mesh[0] * 1e-6, "elements_per_layer": mesh[1],
                                  "contact_points_per_edge": mesh[2]})
    schedule = build_schedule(np.tile(np.asarray(params), (eval_cycles, 1)), parameterisation, initial_C)
    cpu = time.process_time()
    record = simulate_crawler(schedule, settings)
    cpu = time.process_time() - cpu
    warmup = features["warmup_cycles"]
    dx = extract_features(record, **features).dx_percent[warmup:]
    stats = record.solver_stats
    return {"mesh": list(mesh), "dx_percent": float(np.mean(dx)), "dx_per_cycle_percent": dx.tolist(),
            "dof": stats["dof"], "cpu_s": cpu, "steps": stats["steps"],
            "newton_iterations": stats["newton_iterations"], "factorisations": stats["factorisations"]}


def table(cycle: str, cases: dict[str, dict]) -> str:
    """The convergence table of one cycle: dx per element length and elements per layer, then the estimate."""
    meshes = [c["mesh"] for c in cases.values() if "dx_percent" in c]
    lengths = sorted({m[0] for m in meshes}, reverse=True)
    layers = sorted({m[1] for m in meshes})
    points = sorted({m[2] for m in meshes})
    lines = [f"### {cycle}", ""]
    path = [cases.get(mesh_name(m), {}).get("dx_percent") for m in PATH]
    estimate = richardson(path) if None not in path else {"order": math.nan, "extrapolated": math.nan}
    for c in points:
        lines += [f"dx per cycle, % of the body length ({c} contact points per edge; CPU s in brackets):", "",
                  "| element length \\ elements per layer | " + " | ".join(map(str, layers)) + " |",
                  "|---" * (len(layers) + 1) + "|"]
        for h in lengths:
            cells = []
            for n in layers:
                case = cases.get(mesh_name((h, n, c)))
                cells.append("" if case is None else ("failed" if "dx_percent" not in case else
                                                      f"{case['dx_percent']:.4f} ({case['cpu_s']:.0f})"))
            lines.append(f"| {h} um | " + " | ".join(cells) + " |")
        lines.append("")
    if math.isfinite(estimate["extrapolated"]):
        lines.append(f"Richardson from {', '.join(mesh_name(m) for m in PATH)}: observed order "
                     f"{estimate['order']:.2f}, extrapolated dx {estimate['extrapolated']:.4f} %.")
        lines += ["", "| mesh | DOF | CPU s | dx, % | error against the estimate |", "|---|---|---|---|---|"]
        for name, case in sorted(cases.items(), key=lambda kv: kv[1].get("cpu_s", 0)):
            if "dx_percent" in case:
                error = case["dx_percent"] / estimate["extrapolated"] - 1
                lines.append(f"| {name} | {case['dof']} | {case['cpu_s']:.0f} | {case['dx_percent']:.4f} | "
                             f"{100 * error:+.2f} % |")
    else:
        lines.append("No Richardson estimate: the refinement path is incomplete or does not converge "
                     "monotonically.")
    return "\n".join(lines + [""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", nargs="+", default=["nominal"], help="nominal and/or random:<seed>")
    parser.add_argument("--meshes", nargs="*", default=None, metavar="H,N[,C]",
                        help="element length in um, elements per layer, contact points per edge (default 5); "
                             "default: a 200-25 um x 1-4 grid")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="other crawler settings for every case (filed apart)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("results/mesh_convergence"))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    from analysis.pipeline.layout import feature_options
    from analysis.study.bench import load_bench

    meshes = DEFAULT_MESHES
    if args.meshes:
        try:
            meshes = tuple(tuple(int(v) for v in (m.split(",") + ["5"])[:3]) for m in args.meshes)
        except ValueError:
            parser.error(f"--meshes {args.meshes}: expected H,N or H,N,C integers, e.g. 50,2")
    from benchmarks.studies.crawler_design import parse_value

    bad = [item for item in args.set if "=" not in item]
    if bad:
        parser.error(f"--set {bad[0]!r}: expected KEY=VALUE")
    extra = {k: parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    bench = load_bench("crawler", args.out / "bench", args.out / "bench" / "cache")
    box = bench.box
    wave = bench.run["waveform"]
    base = {**bench.run["crawler"], **extra}
    todo = []
    for cycle in args.cycles:
        try:
            params = cycle_params(cycle, box.low, box.high)
        except ValueError as exc:
            parser.error(str(exc))
        for mesh in meshes:
            path = args.out / cycle.replace(":", "_") / f"{mesh_name(mesh, extra)}.json"
            if not path.exists():
                todo.append((cycle, params, mesh, path))
    log.info("%d cases to run (%d finished), %d jobs", len(todo),
             len(args.cycles) * len(meshes) - len(todo), args.jobs)
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_case, params.tolist(), mesh, bench.eval_cycles, wave["parameterisation"],
                               wave["initial_temperature_C"], base, feature_options(bench.run)):
                   (cycle, params, mesh, path)
                   for cycle, params, mesh, path in todo}
        for future in as_completed(futures):
            cycle, params, mesh, path = futures[future]
            try:
                case = future.result()
            except Exception as exc:  # one failed mesh must not lose the others
                case = {"mesh": list(mesh), "error": f"{type(exc).__name__}: {exc}"}
                log.error("%s %s failed: %s", cycle, mesh_name(mesh), case["error"])
            else:
                log.info("%s %s: dx %.4f %% (%d DOF, %.0f CPU s)", cycle, mesh_name(mesh), case["dx_percent"],
                         case["dof"], case["cpu_s"])
            write_json_atomic(path, {"cycle": cycle, "params": params.tolist(), **case})
    results, text = {}, ["# The crawler's mesh convergence", ""]
    for cycle in args.cycles:
        folder = args.out / cycle.replace(":", "_")
        cases = {p.stem: read_json(p) for p in sorted(folder.glob("*.json"))}
        path = [cases.get(mesh_name(m), {}).get("dx_percent") for m in PATH]
        results[cycle] = {"cases": cases, "richardson": richardson(path) if None not in path else None}
        text.append(table(cycle, cases))
    write_json_atomic(args.out / "results.json", results, indent=1)
    write_text_atomic(args.out / "table.md", "\n".join(text))
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    sys.exit(main())
