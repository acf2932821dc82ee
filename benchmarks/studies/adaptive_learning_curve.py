"""Learning curve of the batch and adaptive (RLS) models on the swimmer (the dissertation's figure 2-1).

For each seed pair ``i``: a training trial and a held-out trial of 40 perturbed
cycles each (:func:`benchmarks.studies.adaptive_common.trial`, the loop's iteration-0 box, plan
seeds ``1000 + i``, roles train and test). Each model is trained on the first
``n = 5, 10, ..., 40`` training cycles: the batch model is fitted on them (its
10 cross-validation folds capped at ``n``); each RLS model (``lambda_rls``
0.99 and 0.7) streams them once, from no history, and is read after every 5
cycles. Every model is scored on the 40 held-out cycles: Gamma of the body
velocity from the measured shape rate (``LocomotionModel.score``, eq. 2.5)
and Gamma of the shape rate (``ActuatorModel.score``). The online Gamma of the
RLS models (eq. 2.6) is recorded beside them.

Run (one process, about 5 minutes for 20 pairs)::

    python -m benchmarks.studies.adaptive_learning_curve --pairs 20 --out docs/figures/adaptive_learning_curve.json \\
        --figure docs/figures/adaptive_learning_curve.png
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np

from analysis.model.data import PhaseSamples
from benchmarks.studies.adaptive_common import (bench_parser, default_run, first_cycles, machine, model_for, pyplot,
                                                save_figure, trial, write_json)

SIZES = tuple(range(5, 45, 5))
LAMBDAS = (0.99, 0.7)
log = logging.getLogger("adaptive_learning_curve")


def one_pair(run: dict, i: int) -> dict:
    """Scores of every model and training size on seed pair ``i`` (see the module docstring)."""
    train = PhaseSamples.from_features([trial(run, 1000 + i, 40, role="train")])
    test = PhaseSamples.from_features([trial(run, 1000 + i, 40, role="test")])
    out = {"pair": i, "batch": {"gamma_xi": [], "gamma_r_dot": []}}
    for n in SIZES:
        model = model_for(run, "batch", n).fit(first_cycles(train, n))
        out["batch"]["gamma_xi"].append(model.locomotion_.score(test))
        out["batch"]["gamma_r_dot"].append(model.actuator_.score(test))
    for lam in LAMBDAS:
        key = f"rls_{lam:g}"
        out[key] = {"gamma_xi": [], "gamma_r_dot": [], "online_gamma_xi": [], "online_gamma_r_dot": []}
        model = model_for(run, "rls", 40, lambda_rls=lam)
        seen = 0
        for n in SIZES:
            chunk = first_cycles(train, n)
            new = chunk.subset(np.arange(chunk.n) >= seen)
            seen = chunk.n
            model.partial_fit(new)
            out[key]["gamma_xi"].append(model.locomotion_.score(test))
            out[key]["gamma_r_dot"].append(model.actuator_.score(test))
            out[key]["online_gamma_xi"].append(model.locomotion_.online_gamma_)
            out[key]["online_gamma_r_dot"].append(model.actuator_.online_gamma_)
    log.info("pair %d: batch %s; rls 0.99 %s", i, np.round(out["batch"]["gamma_xi"], 3),
             np.round(out["rls_0.99"]["gamma_xi"], 3))
    return out


def summarise(pairs: list[dict]) -> dict:
    """Percentiles (5, 25, 50, 75, 95) per model and size, and the acceptance fraction (RLS Gamma >= 0.4 at 10)."""
    keys = ["batch"] + [f"rls_{lam:g}" for lam in LAMBDAS]
    out = {}
    for key in keys:
        for metric in ("gamma_xi", "gamma_r_dot"):
            a = np.array([p[key][metric] for p in pairs])  # (pairs, sizes)
            out.setdefault(key, {})[metric] = {str(n): np.percentile(a[:, j], [5, 25, 50, 75, 95]).tolist()
                                               for j, n in enumerate(SIZES)}
    j10 = SIZES.index(10)
    for lam in LAMBDAS:
        key = f"rls_{lam:g}"
        both = np.array([min(p[key]["gamma_xi"][j10], p[key]["gamma_r_dot"][j10]) for p in pairs])
        xi = np.array([p[key]["gamma_xi"][j10] for p in pairs])
        out[key]["fraction_gamma_xi_ge_0.4_at_10"] = float(np.mean(xi >= 0.4))
        out[key]["fraction_both_ge_0.4_at_10"] = float(np.mean(both >= 0.4))
    return out


def plot(pairs: list[dict], path: Path) -> None:
    plt = pyplot()
    keys = [("batch", "batch", "tab:green"), ("rls_0.99", "RLS, lambda 0.99", "tab:blue"),
            ("rls_0.7", "RLS, lambda 0.7", "tab:orange")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharex=True)
    for ax, metric, title in ((axes[0], "gamma_xi", "body velocity (measured shape rate)"),
                              (axes[1], "gamma_r_dot", "shape rate (actuator model)")):
        for j, (key, label, colour) in enumerate(keys):
            data = [1.0 - np.array([p[key][metric][s] for p in pairs]) for s in range(len(SIZES))]
            pos = np.array(SIZES) + (j - 1) * 1.3
            ax.boxplot(data, positions=pos, widths=1.1, whis=(5, 95), showfliers=False, patch_artist=True,
                       boxprops={"facecolor": colour, "alpha": 0.6}, medianprops={"color": "k"})
            ax.plot([], [], color=colour, lw=6, alpha=0.6, label=label)
        ax.axhline(0.6, color="grey", ls=":", lw=1)
        ax.text(SIZES[-1], 0.6, "Gamma = 0.4", va="bottom", ha="right", fontsize=8, color="grey")
        ax.set_yscale("log")
        ax.set_xticks(SIZES, [str(s) for s in SIZES])
        ax.set_xlabel("training cycles")
        ax.set_ylabel("1 - held-out Gamma (40 cycles), log scale")
        ax.set_title(f"Gamma of the {title}")
        ax.legend(loc="upper right", bbox_to_anchor=(1.0, 0.88))
    fig.suptitle(f"Swimmer learning curve, {len(pairs)} seed pairs (boxes 25-75 %, whiskers 5-95 %)")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__, "docs/figures/adaptive_learning_curve.json",
                          "docs/figures/adaptive_learning_curve.png",
                          prog="python -m benchmarks.studies.adaptive_learning_curve")
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from --out")
    args = parser.parse_args(argv)
    if args.plot_only:
        plot(json.loads(args.out.read_text())["pairs"], args.figure)
        return 0
    run = default_run()
    start = time.perf_counter()
    pairs = [one_pair(run, i) for i in range(args.pairs)]
    doc = {"sizes": list(SIZES), "lambdas": list(LAMBDAS), "pairs": pairs, "summary": summarise(pairs),
           "wall_time_s": time.perf_counter() - start, "machine": machine()}
    write_json(args.out, doc)
    plot(pairs, args.figure)
    for key, s in doc["summary"].items():
        log.info("%s: median Gamma xi %s", key, {n: round(v[2], 3) for n, v in s["gamma_xi"].items()})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
