"""Adaptation to a changed environment on the swimmer (the dissertation's figure 2-2).

For each seed ``s``: three trials of 40 perturbed cycles each (the loop's
iteration-0 box, plan seeds ``2000 + 10 s + e``), simulated at the swimmer's
``drag_ratio`` setting 2, 3 and 4 (environments 1, 2, 3), joined into one
stream of 120 cycles. The batch model is fitted on environment 1 and frozen.
The two RLS models (``lambda_rls`` 0.99 and 0.7) start from no history and
stream every cycle. The error of cycle ``c`` is the relative error
``sum ||xi_pred - xi|| / sum ||xi||`` over its samples (body velocity from the
measured shape rate, the locomotion model) with the model as it stands
*before* the cycle updates it (a-priori; the batch model's environment-1
errors are in-sample). The first cycle has no RLS prediction. (Relative, so
that cycles of different amplitude, drawn from the whole box, compare.)

Recovery after a change: the pre-change error is the median over the 10
cycles before the change; the model has recovered at the first cycle ``c``
after the change from which the median error of cycles ``c .. c + 4`` is
below twice that (a rolling median, so one lucky cycle does not count).

Run (one process, about 6 minutes with three lambdas)::

    python -m benchmarks.studies.adaptive_environment --seeds 10 --lambdas 0.99 0.97 0.7 \\
        --out docs/figures/adaptive_environment.json --figure docs/figures/adaptive_environment.png

The RLS models use the config's ``model`` section; ``--samples-per-cycle N`` (or ``null``) overrides its
``rls_samples_per_cycle`` (docs/adaptive.md compares null, 480 and 960).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from analysis.model.data import PhaseSamples
from benchmarks.studies.adaptive_common import (bench_parser, default_run, machine, model_for, pyplot, save_figure,
                                                trial, write_json)

DRAG_RATIOS = (2.0, 3.0, 4.0)
CYCLES = 40
LAMBDAS = (0.99, 0.7)
log = logging.getLogger("adaptive_environment")


def _cycle_error(model, s: PhaseSamples) -> float:
    """Relative error of one cycle: ``sum ||xi_pred - xi|| / sum ||xi||`` over its samples."""
    return float(np.sum(np.linalg.norm(model.locomotion_.predict(s) - s.xi, axis=1))
                 / np.sum(np.linalg.norm(s.xi, axis=1)))


def one_seed(run: dict, seed: int, lambdas: tuple[float, ...] = LAMBDAS) -> dict:
    """Per-cycle errors of the frozen batch model and the RLS models (``lambdas``) over the three environments.

    The RLS models take every other setting from ``run["model"]`` (``rls_samples_per_cycle`` included).
    """
    envs = [PhaseSamples.from_features([trial(run, 2000 + 10 * seed + e, CYCLES, drag_ratio=dr)])
            for e, dr in enumerate(DRAG_RATIOS)]
    cycles = [env.subset(env.group == g) for env in envs for g in np.unique(env.group)]
    batch = model_for(run, "batch", CYCLES).fit(envs[0])
    out = {"seed": seed, "batch": [_cycle_error(batch, c) for c in cycles]}
    for lam in lambdas:
        model = model_for(run, "rls", CYCLES, lambda_rls=lam).fit(cycles[0])
        errors = [float("nan")]
        for c in cycles[1:]:
            errors.append(_cycle_error(model, c))
            model.partial_fit(c)
        out[f"rls_{lam:g}"] = errors
    return out


def recovery(errors: np.ndarray, change: int, before: int = 10, horizon: int = CYCLES) -> dict:
    """Pre-change error (median of ``before`` cycles) and the cycles until the error is below twice it."""
    pre = float(np.nanmedian(errors[change - before:change]))
    after = errors[change:change + horizon]
    rolling = np.array([np.median(after[c:c + 5]) for c in range(len(after) - 4)])
    below = np.flatnonzero(rolling < 2 * pre)
    return {"pre_change_error": pre, "cycles_to_recover": int(below[0]) + 1 if below.size else None,
            "peak_error": float(np.nanmax(after))}


def summarise(seeds: list[dict], lambdas: tuple[float, ...] = LAMBDAS) -> dict:
    """Recovery of every RLS model after each change, and the frozen batch model against RLS 0.99."""
    out = {}
    for change in (CYCLES, 2 * CYCLES):
        label = f"drag {DRAG_RATIOS[change // CYCLES - 1]:g} -> {DRAG_RATIOS[change // CYCLES]:g}"
        rows = {}
        for key in [f"rls_{lam:g}" for lam in lambdas]:
            rec = [recovery(np.array(s[key]), change) for s in seeds]
            cyc = [r["cycles_to_recover"] for r in rec]
            rows[key] = {"cycles_to_recover": cyc,
                         "recovered_within_15": int(sum(c is not None and c <= 15 for c in cyc)),
                         "median_cycles_to_recover": float(np.median([c if c is not None else np.inf for c in cyc]))}
        if "rls_0.99" not in seeds[0]:
            out[label] = rows
            continue
        ratio = [np.array(s["batch"][change:change + CYCLES]) / np.array(s["rls_0.99"][change:change + CYCLES])
                 for s in seeds]
        after15 = np.concatenate([r[15:] for r in ratio])
        rows["batch_over_rls_0.99"] = {"median_ratio_cycles_16_40": float(np.median(after15)),
                                       "fraction_batch_above_cycles_16_40": float(np.mean(after15 > 1))}
        out[label] = rows
    return out


def plot(seeds: list[dict], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
    x = np.arange(1, 3 * CYCLES + 1)
    for key, label, colour in (("batch", "batch (frozen after env 1)", "tab:green"),
                               ("rls_0.99", "RLS, lambda 0.99", "tab:blue"),
                               ("rls_0.97", "RLS, lambda 0.97", "tab:purple"),
                               ("rls_0.7", "RLS, lambda 0.7", "tab:orange")):
        if key not in seeds[0]:
            continue
        a = np.log10(np.array([s[key] for s in seeds]))
        ax.plot(x, np.nanmedian(a, axis=0), color=colour, label=label)
        ax.fill_between(x, np.nanpercentile(a, 25, axis=0), np.nanpercentile(a, 75, axis=0), color=colour,
                        alpha=0.2, lw=0)
    for e, dr in enumerate(DRAG_RATIOS):
        ax.axvline(e * CYCLES + 0.5, color="grey", lw=0.8)
        ax.text(e * CYCLES + 2, ax.get_ylim()[1], f"env {e + 1}: drag ratio {dr:g}", va="top", fontsize=9)
    ax.set_xlabel("cycle")
    ax.set_ylabel("log10 relative error of xi per cycle")
    ax.set_title(f"Swimmer, drag ratio 2 -> 3 -> 4: median over {len(seeds)} seeds, band 25-75 %")
    ax.legend(loc="lower right")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = bench_parser(__doc__, "docs/figures/adaptive_environment.json", "docs/figures/adaptive_environment.png",
                          prog="python -m benchmarks.studies.adaptive_environment")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--lambdas", type=float, nargs="+", default=list(LAMBDAS),
                        help="lambda_rls of the RLS models (0.99 is the acceptance's and the ratio's reference)")
    parser.add_argument("--samples-per-cycle", default=None,
                        help="model.rls_samples_per_cycle of the RLS models: an integer or 'null' (default: the "
                             "config's)")
    args = parser.parse_args(argv)
    lambdas = tuple(args.lambdas)
    run = default_run()
    if args.samples_per_cycle is not None:
        spc = args.samples_per_cycle
        run["model"]["rls_samples_per_cycle"] = None if spc in ("null", "none") else int(spc)
    start = time.perf_counter()
    seeds = []
    for s in range(args.seeds):
        seeds.append(one_seed(run, s, lambdas))
        log.info("seed %d done", s)
    doc = {"drag_ratios": list(DRAG_RATIOS), "cycles_per_environment": CYCLES, "seeds": seeds,
           "lambdas": list(lambdas), "rls_samples_per_cycle": run["model"]["rls_samples_per_cycle"],
           "summary": summarise(seeds, lambdas), "wall_time_s": time.perf_counter() - start, "machine": machine()}
    write_json(args.out, doc)
    plot(seeds, args.figure)
    for label, rows in doc["summary"].items():
        log.info("%s: %s", label, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
