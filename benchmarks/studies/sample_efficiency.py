"""Sample-efficiency study: the model-based loop against black-box optimisers, on one budget of cycles.

Every method gets the same budget of simulated cycles and is charged for every cycle it simulates
(warm-up, training, test and verification cycles); every simulation is the workflow's simulation job
through one shared HDF5 cache, and every method's result is the same ``F = dx - lambda t_cycle``
measured by the workflow's periodic verification. The methods and their accounting live in
:mod:`analysis.study`:

``loop``
    The project's loop as a user runs it: the Snakemake workflow in the task's folder
    (:func:`analysis.study.loop.run_loop`), with as many of its configured iterations as the budget
    pays for in full. Per iteration it is charged ``(train + test) x (warmup + cycles_per_simulation)``
    sampled cycles (only the streamed training simulations of a gated adaptive run) and ``warmup +
    verify_cycles`` per verification run (the optimum, and at iteration 0 the box centre too).
``random``, ``bo``, ``tpe``, ``cmaes``
    Random search, GP Bayesian optimisation (``bayesian-optimization``), Optuna's TPE and CMA-ES, with
    their defaults on the full box scaled to the unit cube (:mod:`analysis.study.peers`); each proposal
    is one periodic verification run.

The true optimum ``F*`` of the plant (the swimmer) comes from a dense grid over the full box, refined
by SLSQP on the simulator from the best few grid points (:func:`true_optimum`); it is stored in
``true_optimum.json`` and reused while the measurement (plant, waveform, features, verification cycles,
objective) and the search settings are unchanged: loop variants (``--configfile``) share it.
Regret = ``F* - F``.

Resumable: each (method, seed) writes ``trace.json`` when it has finished, and a rerun skips finished
ones (``--rerun`` recomputes them: every simulation is then a cache hit). A task killed half-way resumes
from its last evaluation (a peer's ``journal.json``; the loop's finished workflow jobs). Each evaluation
prints a progress line (``<out>/<plant>/logs/<method>_seed<k>.log`` has the full log).

Run from the repository root (2 worker processes; the peers need ``pip install -e '.[bench]'``)::

    python -m benchmarks.studies.sample_efficiency --jobs 2 --figure docs/figures/sample_efficiency_swimmer.png

(outputs in ``results/sample_efficiency/swimmer/``, the cache in ``results/sample_efficiency/cache``).
``--plant crawler`` selects the FE crawler with 3 seeds, a budget of 300 cycles and no true optimum
(no dense grid of FE simulations): its regret is against a reference, the best verified cycle of the
study refined by Nelder-Mead (:mod:`benchmarks.studies.reference`), passed as ``--true-optimum``.
"""

from __future__ import annotations

import os

# one thread per worker process: --jobs processes share the cores, and BLAS threads would make the
# GP fits of the BO peer compete with the other worker (set before numpy is imported)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from multiprocessing import get_context  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from analysis.pipeline.workdir import REPO  # noqa: E402
from analysis.study.bench import Bench, load_bench  # noqa: E402
from analysis.study.evaluator import periodic_F, progress, to_box  # noqa: E402
from analysis.study.peers import missing_packages  # noqa: E402
from analysis.study.reference import REFERENCE_FORMAT  # noqa: E402
from analysis.study.traces import FORMAT, LABELS, METHODS, TABLE_BUDGETS, run_method, summarise  # noqa: E402
from fea.core.atomic import atomic_path, read_json, write_json_atomic, write_text_atomic  # noqa: E402

log = logging.getLogger("sample_efficiency")

#: seeds and budget (cycles) per plant; the crawler's simulations cost about a minute each, not milliseconds
PLANT_DEFAULTS = {"swimmer": {"seeds": 10, "budget": 550, "grid_points": 11},
                  "crawler": {"seeds": 3, "budget": 300, "grid_points": 0}}  # no dense grid of FE runs


def _task(args: tuple) -> dict:
    """Worker entry point: one (method, seed) task, logged to ``<out>/logs/<method>_seed<k>.log``."""
    plant, out, cache, configfiles, method, seed, budget, rerun = args
    bench = load_bench(plant, out, cache, configfiles)
    log_path = bench.out / "logs" / f"{method}_seed{seed}.log"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    logging.basicConfig(filename=log_path, filemode="a", level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.captureWarnings(True)
    if not any(getattr(h, "study_console", False) for h in progress.handlers):  # once per worker process
        console = logging.StreamHandler(sys.stderr)  # one progress line per evaluation on the console too
        console.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
        console.study_console = True
        progress.addHandler(console)
    return run_method(bench, method, seed, budget, rerun)


# --- the true optimum ---------------------------------------------------------------------------------------------


def _grid_chunk(args: tuple) -> list[float]:
    plant, out, cache, configfiles, points = args
    bench = load_bench(plant, out, cache, configfiles)
    return [periodic_F(bench, p) for p in points]


def true_optimum(bench: Bench, configfiles: tuple[str, ...] = (), grid_points: int = 11, refine: int = 5,
                 jobs: int = 1) -> dict:
    """``F*``: the best of a dense grid over the full box, refined by SLSQP on the simulator (cached).

    Parameters
    ----------
    bench : Bench
    configfiles : tuple of str
        The extra config files of ``bench`` (for the worker processes).
    grid_points : int
        Grid points per parameter (``grid_points ** p`` simulations).
    refine : int
        SLSQP starts: the best ``refine`` grid points.
    jobs : int
        Worker processes for the grid.

    Returns
    -------
    dict
        ``F_star``, ``x_star``, the grid (points per parameter, spacing, best values) and every
        refinement (start, end, F, nfev, message); also written to ``true_optimum.json``.
    """
    path = bench.out / "true_optimum.json"
    key = hashlib.sha256(json.dumps([bench.measure_key(), grid_points, refine]).encode()).hexdigest()
    if path.exists():
        doc = read_json(path)
        if doc.get("key") == key:
            log.info("true optimum: reusing %s (F* = %.6f)", path, doc["F_star"])
            return doc
    box = bench.box
    start = time.perf_counter()
    axes = [np.linspace(lo, hi, grid_points) for lo, hi in zip(box.low, box.high)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    chunks = np.array_split(points, max(1, 8 * jobs))
    args = [(bench.plant, bench.out.parent, bench.cache, configfiles, c) for c in chunks]
    if jobs > 1:
        with ProcessPoolExecutor(jobs, mp_context=get_context("fork")) as pool:
            F = np.concatenate([np.array(r) for r in pool.map(_grid_chunk, args)])
    else:
        F = np.concatenate([np.array(_grid_chunk(a)) for a in args])
    grid_s = time.perf_counter() - start
    order = np.argsort(-F)
    refinements = []
    for i in order[:refine]:
        u0 = (points[i] - box.low) / box.width
        # the finite-difference step (1 % of the box width) is larger than the output grid's ripple of the
        # measured F (about 1e-3 within 0.05 h of t_cycle: cycle starts fall between the 120 s samples)
        res = minimize(lambda u: -periodic_F(bench, to_box(bench, u)), u0, method="SLSQP",
                       bounds=[(0.0, 1.0)] * len(u0), options={"ftol": 1e-10, "maxiter": 100, "eps": 1e-2})
        x = to_box(bench, res.x)
        refinements.append({"x0": points[i].tolist(), "F0": float(F[i]), "x": x.tolist(),
                            "F": periodic_F(bench, x), "nfev": int(res.nfev), "nit": int(res.nit),
                            "success": bool(res.success), "message": str(res.message)})
        log.info("true optimum: SLSQP from grid point %s (F %.6f) -> %s, F %.6f (%d evaluations)",
                 np.round(points[i], 4).tolist(), F[i], np.round(x, 4).tolist(), refinements[-1]["F"], res.nfev)
    best = max(refinements, key=lambda r: r["F"])
    ends = np.array([(np.array(r["x"]) - box.low) / box.width for r in refinements])
    # the ripple: a fine scan through the best end along every parameter (+-2 % of the width, 41 points)
    scan, x_star, F_star = {}, np.array(best["x"]), best["F"]
    for j, name in enumerate(box.names):
        values = np.clip(x_star[j] + np.linspace(-0.02, 0.02, 41) * box.width[j], box.low[j], box.high[j])
        Fs = []
        for v in values:
            x = x_star.copy()
            x[j] = v
            Fs.append(periodic_F(bench, x))
        k = int(np.argmax(Fs))
        scan[name] = {"values": values.tolist(), "F": Fs, "best_value": float(values[k]), "best_F": float(Fs[k])}
    j_best = max(scan, key=lambda n: scan[n]["best_F"])
    if scan[j_best]["best_F"] > F_star:
        x_star[box.names.index(j_best)] = scan[j_best]["best_value"]
        F_star = scan[j_best]["best_F"]
    doc = {"key": key, "measure_key": bench.measure_key(), "plant": bench.plant, "names": list(box.names),
           "F_star": float(F_star),
           "x_star": x_star.tolist(), "F_slsqp": best["F"],
           "grid": {"points_per_parameter": grid_points, "simulations": int(points.shape[0]),
                    "spacing": dict(zip(box.names, (box.width / (grid_points - 1)).tolist())),
                    "best_F": float(F[order[0]]), "best_x": points[order[0]].tolist(),
                    "top": [{"x": points[i].tolist(), "F": float(F[i])} for i in order[:10]],
                    "wall_time_s": grid_s},
           "refinements": refinements,
           "refined_spread_unit_cube": float(np.max(np.ptp(ends, axis=0))) if len(ends) > 1 else 0.0,
           "scan": {n: {"best_value": d["best_value"], "best_F": d["best_F"]} for n, d in scan.items()},
           "scan_points": scan,
           "wall_time_s": time.perf_counter() - start}
    write_json_atomic(path, doc, indent=1)
    return doc


# --- results: curves, table, figure -------------------------------------------------------------------------------


def plot(summary: dict, F_star: float | None, out: str | Path, title: str) -> None:
    """Best verified F and regret against simulated cycles: median line and interquartile band per method.

    Without ``F_star`` (the crawler) only the best verified F is drawn.
    """
    fig, axes = plt.subplots(1, 2 if F_star is not None else 1, figsize=(11 if F_star is not None else 6, 4.2),
                             constrained_layout=True, squeeze=False)
    ax1, ax2 = axes[0, 0], (axes[0, 1] if F_star is not None else None)
    c = summary["cycles"]
    colours = {"loop": "C3", "random": "C7", "bo": "C0", "tpe": "C2", "cmaes": "C1"}
    for m in summary["methods"]:
        q = summary["curves"][m]
        n = summary["table"][m][next(iter(summary["table"][m]))]["seeds"] if summary["table"][m] else 0
        panels = [(ax1, lambda v: v)] + ([(ax2, lambda v: np.maximum(F_star - v, 1e-6))] if ax2 else [])
        for ax, f in panels:
            ax.plot(c, f(q["median"]), color=colours[m], lw=2 if m == "loop" else 1.4,
                    label=f"{LABELS[m]} ({n} seeds)", drawstyle="steps-post")
            ax.fill_between(c, f(q["q25"]), f(q["q75"]), color=colours[m], alpha=0.18, step="post", lw=0)
    ax1.set_ylabel("best verified F (% body length per cycle)")
    if ax2 is not None:
        ax1.axhline(F_star, color="k", ls=":", lw=1, label=f"F* = {F_star:.4f}")
        ax2.set_yscale("log")
        ax2.set_ylabel("regret F* - F (log scale)")
    for ax in [a for a in (ax1, ax2) if a is not None]:
        ax.set_xlabel("simulated cycles (warm-up, training, test and verification)")
        for b in summary["budgets"]:
            ax.axvline(b, color="0.6", lw=0.6, ls="--")
        ax.grid(alpha=0.3)
    lo = np.nanmin([np.nanmin(summary["curves"][m]["q25"]) for m in summary["methods"]])
    hi = F_star if F_star is not None else np.nanmax([np.nanmax(summary["curves"][m]["q75"])
                                                       for m in summary["methods"]])
    ax1.set_ylim(max(lo, hi - 0.6), hi + 0.03)
    ax1.legend(loc="lower right", fontsize=8)
    fig.suptitle(title, fontsize=10)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def render_table(summary: dict) -> str:
    """The Markdown table: per budget and method, median [IQR] best verified F and median regret."""
    lines = ["| budget (cycles) | method | cycles used (max over seeds) | best verified F, median [IQR] | "
             "median regret F* - F |", "|---|---|---|---|---|"]
    for b in summary["budgets"]:
        for m in summary["methods"]:
            r = summary["table"][m].get(str(b))
            if r is None:
                continue
            if r["F_median"] is None:
                lines.append(f"| {b} | {LABELS[m]} | {r['cycles_used_max']} | no verified result in "
                             f"{r['seeds'] - r['seeds_with_result']} of {r['seeds']} seeds | - |")
                continue
            win = " **(best)**" if summary["winners"].get(str(b), {}).get("winner") == m else ""
            regret = "-" if r["regret_median"] is None else f"{r['regret_median']:.5f}"
            lines.append(f"| {b} | {LABELS[m]}{win} | {r['cycles_used_max']} | {r['F_median']:.5f} "
                         f"[{r['F_q25']:.5f}, {r['F_q75']:.5f}] | {regret} |")
    return "\n".join(lines) + "\n"


def _machine() -> dict:
    info = {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count()}
    try:
        model = [ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                 if ln.startswith("model name")]
        info["cpu"] = model[0] if model else platform.processor()
    except OSError:
        info["cpu"] = platform.processor()
    info["load_average_start"] = list(os.getloadavg())
    try:
        info["commit"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True,
                                        check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        info["commit"] = None
    return info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="swimmer", help="swimmer (default) or crawler")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--seeds", type=int, default=None, help="seeds per method (default: 10 swimmer, 3 crawler)")
    parser.add_argument("--method-seeds", nargs="*", default=[], metavar="METHOD=N",
                        help="seeds of single methods, overriding --seeds (e.g. tpe=3 cmaes=3 random=3)")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--budget", type=int, default=None, help="cycles per method and seed (550 swimmer, "
                        "300 crawler)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("results/sample_efficiency"), help="output folder")
    parser.add_argument("--true-optimum", type=Path, default=None,
                        help="reuse this true_optimum.json (another folder's, same measurement) instead of searching")
    parser.add_argument("--cache", type=Path, default=None, help="simulation cache (default <out>/cache)")
    parser.add_argument("--configfile", nargs="*", default=[], help="config files merged onto config/config.yaml")
    parser.add_argument("--grid-points", type=int, default=None,
                        help="true optimum: grid points per parameter (11 swimmer; 0: no true optimum, crawler)")
    parser.add_argument("--refine", type=int, default=5, help="true optimum: SLSQP starts from the best grid points")
    parser.add_argument("--figure", type=Path, default=None, help="figure (PNG); default <out>/<plant>/figure.png")
    parser.add_argument("--rerun", action="store_true", help="recompute finished traces (through the cache)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    wall0 = time.perf_counter()
    cache = args.cache if args.cache is not None else args.out / "cache"
    configfiles = tuple(args.configfile)
    bench = load_bench(args.plant, args.out, cache, configfiles)
    defaults = PLANT_DEFAULTS.get(args.plant, PLANT_DEFAULTS["crawler"])
    seeds = range(args.first_seed, args.first_seed + (args.seeds or defaults["seeds"]))
    seeds_of = {m: seeds for m in METHODS}
    for item in args.method_seeds:
        name, _, count = item.partition("=")
        if name not in METHODS or not count.isdigit() or int(count) < 1:
            raise SystemExit(f"--method-seeds {item!r}: expected METHOD=N with METHOD one of {list(METHODS)} and N >= 1")
        seeds_of[name] = range(args.first_seed, args.first_seed + int(count))
    budget = args.budget or defaults["budget"]
    methods = [m for m in args.methods if not missing_packages(m)]
    for m in sorted(set(args.methods) - set(methods)):
        log.warning("skipping %s: it needs %s (pip install -e '.[bench]')", m, missing_packages(m))
    machine = _machine()
    t0 = time.perf_counter()
    grid_points = defaults["grid_points"] if args.grid_points is None else args.grid_points
    if args.true_optimum is not None:
        star = read_json(args.true_optimum)
        if star.get("measure_key") != bench.measure_key():
            raise SystemExit(f"--true-optimum {args.true_optimum}: it was searched for another plant, waveform, "
                             "features, verification or objective than this run's")
        log.info("F* = %.6f from %s%s", star["F_star"], args.true_optimum,
                 " (a reference: the best verified cycle of the study, refined locally)"
                 if star.get("format") == REFERENCE_FORMAT else "")
    elif grid_points:
        star = true_optimum(bench, configfiles, grid_points, args.refine, args.jobs)
        log.info("F* = %.6f at %s", star["F_star"], np.round(star["x_star"], 4).tolist())
    else:
        star = {"F_star": None, "x_star": None}
        log.info("no true optimum (--grid-points 0): no regret is reported")
    star_wall = time.perf_counter() - t0
    # the slowest methods first, so that the two workers finish together
    order = sorted(methods, key=("bo", "loop", "tpe", "cmaes", "random").index)
    tasks = [(args.plant, args.out, cache, configfiles, m, s, budget, args.rerun) for m in order for s in seeds_of[m]]
    traces = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, mp_context=get_context("fork")) as pool:
        futures = [pool.submit(_task, t) for t in tasks]
        for fut in as_completed(futures):
            tr = fut.result()
            traces.append(tr)
            best = max(e["F"] for e in tr["events"] if e["F"] is not None)
            print(f"{tr['method']:>6s} seed {tr['seed']:2d}: {tr['simulations']:3d} simulations, "
                  f"{tr['cycles_charged']} cycles, best verified F {best:.4f}, {tr['wall_time_s']:.1f} s, "
                  f"{tr['cache_hits']} cache hits ({len(traces)}/{len(tasks)})", flush=True)
    methods_wall = time.perf_counter() - t0
    # the table's budgets up to this run's, and the run's own budget
    summary = summarise(traces, star["F_star"], budget,
                        tuple(sorted({b for b in TABLE_BUDGETS if b <= budget} | {budget})))
    figure = args.figure or bench.out / "figure.png"
    counts = (f"{len(seeds)} seeds per method" if all(len(seeds_of[m]) == len(seeds) for m in methods)
              else "seeds: " + ", ".join(f"{LABELS[m]} {len(seeds_of[m])}" for m in methods))
    plot(summary, star["F_star"], figure,
         f"{args.plant}: best verified F and regret vs simulated cycles; median and interquartile band, {counts}"
         + (f"; F* = {star['F_star']:.4f}" if star["F_star"] is not None else ""))
    table = render_table(summary)
    write_text_atomic(bench.out / "table.md", table)
    per_method = {m: {"wall_time_s_per_seed_median": float(np.median([t["wall_time_s"] for t in traces
                                                                        if t["method"] == m])),
                      "wall_time_s_total": float(sum(t["wall_time_s"] for t in traces if t["method"] == m)),
                      "cycles_charged": [t["cycles_charged"] for t in traces if t["method"] == m],
                      "cache_hits": int(sum(t["cache_hits"] for t in traces if t["method"] == m)),
                      "simulations": int(sum(t["simulations"] for t in traces if t["method"] == m))}
                  for m in summary["methods"]}
    results = {"format": FORMAT, "plant": args.plant, "budget": budget, "seeds": list(seeds),
               "seeds_per_method": {m: list(seeds_of[m]) for m in methods},
               "command": " ".join([Path(sys.executable).name, *sys.argv]), "machine": machine,
               "load_average_end": list(os.getloadavg()), "F_star": star["F_star"], "x_star": star["x_star"],
               "F_star_kind": ("reference" if star.get("format") == REFERENCE_FORMAT
                               else None if star["F_star"] is None else "true optimum"),
               "true_optimum_wall_time_s": star_wall, "methods_wall_time_s": methods_wall,
               "total_wall_time_s": time.perf_counter() - wall0, "jobs": args.jobs, "per_method": per_method,
               "table": summary["table"], "winners": summary["winners"],
               "curves": {m: {k: [None if np.isnan(v) else float(v) for v in q[k]] for k in q}
                          for m, q in summary["curves"].items()},
               "figure": str(figure)}
    write_json_atomic(bench.out / "results.json", results, indent=1)
    print(table)
    for b, w in summary["winners"].items():
        margin = f", ahead of {w['runner_up']} by {w['margin']:.4f}" if w["runner_up"] else ""
        print(f"budget {b}: {w['winner']} wins (median best verified F {w['F_median']:.4f}{margin})")
    print(f"F* = {star['F_star']}; wall time {results['total_wall_time_s']:.0f} s "
          f"(true optimum {star_wall:.0f} s, methods {methods_wall:.0f} s) on {args.jobs} workers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
