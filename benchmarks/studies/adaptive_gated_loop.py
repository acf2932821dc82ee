"""Sample efficiency of Gamma-gated sampling in the loop, on the swimmer (the dissertation's section 2.6).

Three arms, each the default config on the swimmer (``config/config.yaml`` +
``config/swimmer.yaml``: 4 iterations, 10 training and 2 test simulations of 1 + 10 cycles per iteration, periodic
verification of every optimum) run by the workflow itself (:func:`analysis.study.loop.run_loop`:
Snakemake in a copy of the workflow, every simulation through one shared cache):

``batch``
    the default loop (``model.estimator: batch``), every planned simulation;
``rls``
    ``model.estimator: rls`` (carried across iterations, exact rebase), every planned simulation;
``rls_gated``
    as ``rls`` with ``sampling.stop_at_gamma: 0.5`` (``gate_min_cycles`` 5);
``rls_gated_zeroth``, ``rls_gated_norebase`` (only with ``--arms``)
    as ``rls_gated`` with ``model.rebase: zeroth`` (eq. 2.8: only the intercepts move) or ``none``.

Each arm is charged every cycle it simulates (warm-ups, training, test and
verification). Reported per seed: the cycles, the final verified F (the
last iteration's optimum, the loop's answer) and the best verified F of any
iteration. Seeds ``20261214 + i``.

Run (one process; about 3.5 minutes per seed)::

    python -m benchmarks.studies.adaptive_gated_loop --seeds 10 --work results/adaptive_gated \\
        --out docs/figures/adaptive_gated_loop.json --figure docs/figures/adaptive_gated_loop.png

``--arms rls_gated --reuse docs/figures/adaptive_gated_loop.json`` runs only the gated arm and keeps the
earlier file's rows of the ``--reuse-arms`` (default: batch, which does not depend on any adaptive setting).
"""

from __future__ import annotations

import os

# one BLAS thread, as the workflow's jobs (threads: 1) and the sample-efficiency study: with threaded
# BLAS the fits differ in the last bits, and the loop's optima drift apart by the third iteration (seed
# 20261214's batch arm then ended at 0.4634 instead of the main job's 0.46669); set before numpy is imported
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import logging  # noqa: E402
import shutil  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from analysis.pipeline.config import deep_merge, resolve_runs  # noqa: E402
from analysis.pipeline.layout import RunLayout, trained_sims  # noqa: E402
from analysis.report.results import IterationMetrics, Verification  # noqa: E402
from analysis.study.bench import Bench, load_bench  # noqa: E402
from analysis.study.loop import loop_cost, run_loop  # noqa: E402
from benchmarks.studies.adaptive_common import bench_parser, machine, pyplot, save_figure, write_json  # noqa: E402
from fea.core.atomic import read_json  # noqa: E402

ARMS = {"batch": {}, "rls": {"model": {"estimator": "rls"}},
        "rls_gated": {"model": {"estimator": "rls"}, "sampling": {"stop_at_gamma": 0.5}},
        "rls_gated_zeroth": {"model": {"estimator": "rls", "rebase": "zeroth"}, "sampling": {"stop_at_gamma": 0.5}},
        "rls_gated_norebase": {"model": {"estimator": "rls", "rebase": "none"}, "sampling": {"stop_at_gamma": 0.5}}}
DEFAULT_ARMS = ("batch", "rls", "rls_gated")
LABELS = {"batch": "batch, every simulation (default loop)", "rls": "RLS, every simulation",
          "rls_gated": "RLS, gated at Gamma 0.5", "rls_gated_zeroth": "RLS, gated, zeroth-order rebase (eq. 2.8)",
          "rls_gated_norebase": "RLS, gated, no rebase"}
log = logging.getLogger("adaptive_gated_loop")


def arm_bench(arm: str, work: Path, cache: Path) -> Bench:
    """The swimmer's study setting with ``arm``'s overrides."""
    base = load_bench("swimmer", work / arm, cache)
    config = deep_merge(base.config, ARMS[arm])
    return Bench(config, resolve_runs(config)["main"], base.out, base.cache)


def one(arm: str, seed: int, work: Path, cache: Path, rerun: bool) -> dict:
    """Run (or reuse) one arm and seed; its cycles, final and best verified F and the per-iteration gate."""
    bench = arm_bench(arm, work, cache)
    folder = bench.out / f"seed{seed}"
    if rerun and folder.exists():
        shutil.rmtree(folder)
    start = time.perf_counter()
    if not (folder / "events.json").exists():
        events = run_loop(bench, seed, int(sum(loop_cost(bench.run))), folder)
        write_json(folder / "events.json", {"events": events})
    wall = time.perf_counter() - start
    events = read_json(folder / "events.json")["events"]
    layout = RunLayout.of("main", results=folder / "results")
    iters = range(bench.run["optimisation"]["iterations"])
    F = [Verification.read(layout.verify(k)).optimum.F_verified for k in iters]
    metrics = [IterationMetrics.read(layout.metrics(k)) for k in iters]
    return {"arm": arm, "seed": seed, "cycles": events[-1]["cumulative_cycles"], "final_F": F[-1], "best_F": max(F),
            "F_per_iteration": F, "train_simulations": [len(trained_sims(bench.run, layout, k)) for k in iters],
            "cumulative_cycles_at_verification": [e["cumulative_cycles"] for e in events
                                                  if e["kind"] == "verify" and e["sim"].endswith("optimum")],
            "free_run_error": [m.free_run_dx_rel_error for m in metrics],
            "gamma_xi": [m.gamma_xi for m in metrics], "wall_time_s": wall}


def summarise(rows: list[dict]) -> dict:
    out = {}
    for arm in ARMS:
        r = [x for x in rows if x["arm"] == arm]
        if not r:
            continue
        out[arm] = {k: float(np.median([x[k] for x in r])) for k in ("cycles", "final_F", "best_F")}
        out[arm]["seeds"] = len(r)
        out[arm]["final_F_range"] = [float(min(x["final_F"] for x in r)), float(max(x["final_F"] for x in r))]
    if "batch" in out and "rls_gated" in out:
        b, g = out["batch"], out["rls_gated"]
        out["gated_vs_batch"] = {"cycles_ratio": g["cycles"] / b["cycles"],
                                 "final_F_rel_diff": g["final_F"] / b["final_F"] - 1,
                                 "best_F_rel_diff": g["best_F"] / b["best_F"] - 1}
    return out


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()
    colours = {"batch": "tab:green", "rls": "tab:blue", "rls_gated": "tab:red", "rls_gated_zeroth": "tab:grey",
               "rls_gated_norebase": "tab:purple"}
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
    for arm in ARMS:
        r = [x for x in rows if x["arm"] == arm]
        for j, x in enumerate(r):
            axes[0].plot(x["cumulative_cycles_at_verification"], x["F_per_iteration"], "o-", color=colours[arm],
                         alpha=0.35, ms=3, label=LABELS[arm] if j == 0 else None)
    axes[0].set_xlabel("cycles simulated (all kinds) at each verification")
    axes[0].set_ylabel("verified F of the iteration's optimum")
    axes[0].set_title("Every seed's iterations")
    axes[0].legend(loc="lower right")
    arms = [a for a in ARMS if any(x["arm"] == a for x in rows)]
    ax = axes[1]
    data = [[x["final_F"] for x in rows if x["arm"] == a] for a in arms]
    ax.boxplot(data, whis=(5, 95), showfliers=True)
    ax.set_xticks(range(1, len(arms) + 1),
                  [f"{a}\n{np.median([x['cycles'] for x in rows if x['arm'] == a]):.0f} cycles" for a in arms])
    ax.set_ylabel("final verified F")
    ax.set_title(f"Final verified F and median cycles, {len(data[0])} seeds")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__, "docs/figures/adaptive_gated_loop.json", "docs/figures/adaptive_gated_loop.png")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--arms", nargs="+", default=list(DEFAULT_ARMS), choices=list(ARMS))
    parser.add_argument("--work", type=Path, default=Path("results/adaptive_gated"),
                        help="the loops' folders and their cache")
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from --out")
    parser.add_argument("--rerun", action="store_true", help="recompute finished (arm, seed) folders")
    parser.add_argument("--reuse", type=Path, default=None,
                        help="an earlier --out whose rows of the --reuse-arms are kept")
    parser.add_argument("--reuse-arms", nargs="+", default=["batch"], choices=list(ARMS),
                        help="the arms taken from --reuse (default: batch, which no adaptive setting changes)")
    args = parser.parse_args(argv)
    if args.plot_only:
        plot(read_json(args.out)["rows"], args.figure)
        return 0
    for name in ("analysis", "fea"):
        logging.getLogger(name).setLevel(logging.WARNING)
    cache = args.work / "cache"
    rows = []
    start = time.perf_counter()
    for i in range(args.seeds):
        for arm in args.arms:
            rows.append(one(arm, 20261214 + i, args.work, cache, args.rerun))
            x = rows[-1]
            log.info("%s seed %d: %d cycles, final F %.4f, best F %.4f, train sims %s (%.0f s)", arm, x["seed"],
                     x["cycles"], x["final_F"], x["best_F"], x["train_simulations"], x["wall_time_s"])
    reused = []
    if args.reuse is not None:
        reused = [x for x in read_json(args.reuse)["rows"] if x["arm"] in args.reuse_arms
                  and x["arm"] not in args.arms and x["seed"] in {20261214 + i for i in range(args.seeds)}]
        rows = reused + rows
    arms = sorted({x["arm"] for x in rows}, key=list(ARMS).index)
    doc = {"arms": {a: ARMS[a] for a in arms}, "rows": rows, "summary": summarise(rows),
           "reused": {"from": str(args.reuse), "arms": sorted({x["arm"] for x in reused})} if reused else None,
           "wall_time_s": time.perf_counter() - start, "machine": machine()}
    write_json(args.out, doc)
    plot(rows, args.figure)
    log.info("summary: %s", doc["summary"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
