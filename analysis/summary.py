"""Run and sweep summaries.

``summary.json`` has, per iteration, a ``results`` part (box, model scores,
sampled displacement, predicted and verified optimum) that depends only on
the config and seed, and an ``execution`` part (cache hits, wall time) that
depends on how the run went; ``final`` compares the last verified optimum
with the iteration-0 box centre and the best iteration-0 sampled cycle.
``summary.md`` shows the same as tables.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.features import Features
from fea.core.atomic import atomic_path

__all__ = ["iteration_summary", "final_summary", "render_markdown", "render_sweep", "write_text_atomic"]


def iteration_summary(features: list[Features], notes: list[dict], metrics: dict, box: dict, optimum: dict,
                      verify: dict) -> dict:
    """Summarise one iteration.

    Parameters
    ----------
    features : list of Features
        The sampled (training and test) simulations.
    notes : list of dict
        Provenance notes of every simulation of the iteration, verification runs included.
    metrics, box, optimum, verify : dict
        The iteration's ``metrics.json``, ``box.json``, ``optimum.json`` and ``verify.json``.
    """
    if not features:
        raise ValueError("an iteration summary needs at least one simulation")
    dx = np.concatenate([f.dx_percent[f.warmup_cycles:] for f in features])
    hits = sum(bool(n["cache_hit"]) for n in notes)
    o = verify["optimum"]
    results = {
        "box": {n: [lo, hi] for n, lo, hi in zip(box["names"], box["low"], box["high"])},
        "model": {"gamma_r_dot": metrics["gamma_r_dot"], "gamma_xi": metrics["gamma_xi"],
                  "free_run_dx_rel_error": metrics["free_run"]["rel_error"]},
        "sampled": {
            "simulations": len(features),
            "cycles_simulated": int(sum(f.cycle_params.shape[0] for f in features)),
            "cycles_measured": int(dx.size),
            "dx_percent_per_cycle": {"mean": float(dx.mean()), "min": float(dx.min()), "max": float(dx.max())},
            "best_F": optimum["sampled"]["best_F"],
            "best_params": optimum["sampled"]["best_params"],
        },
        "optimum": {"params": o["params"], "dx_pred_percent": o["dx_pred_percent"],
                    "dx_verified_percent": o["dx_verified_percent"], "dx_rel_error": o["dx_rel_error"],
                    "F_pred": o["F_pred"], "F_verified": o["F_verified"], "t_cycle_h": o["t_cycle_h"]},
    }
    if "centre" in verify:
        results["centre"] = {k: verify["centre"][k] for k in ("F_pred", "F_verified", "dx_verified_percent")}
    execution = {
        "simulations": len(notes),
        "cache": {"hits": hits, "misses": len(notes) - hits},
        "wall_time_s": float(sum(n.get("wall_time_s", 0.0) for n in notes) + metrics.get("fit_time_s", 0.0)
                             + optimum.get("wall_time_s", 0.0)),
    }
    return {"results": results, "execution": execution}


def final_summary(iterations: dict) -> dict:
    """The last iteration's verified optimum against the iteration-0 baselines."""
    first, last_key = iterations["0"]["results"], max(iterations, key=int)
    last = iterations[last_key]["results"]["optimum"]
    out = {"iteration": int(last_key), "params": last["params"], "F_verified": last["F_verified"],
           "F_pred": last["F_pred"], "dx_verified_percent": last["dx_verified_percent"],
           "dx_pred_percent": last["dx_pred_percent"], "dx_rel_error": last["dx_rel_error"],
           "margin_over_best_sampled_F": last["F_verified"] - first["sampled"]["best_F"]}
    if "centre" in first:
        out["margin_over_centre_F"] = last["F_verified"] - first["centre"]["F_verified"]
    best = max(iterations, key=lambda k: iterations[k]["results"]["optimum"]["F_verified"])
    out["best_verified"] = {"iteration": int(best), **{k: iterations[best]["results"]["optimum"][k]
                                                       for k in ("params", "F_verified", "dx_verified_percent")}}
    return out


def _fmt_params(params: dict) -> str:
    return ", ".join(f"{k}={v:.4g}" for k, v in params.items())


def render_markdown(summary: dict) -> str:
    """A Markdown page of a run summary."""
    its = summary["iterations"]
    lines = [
        f"# gelcrawl run `{summary['run']}` ({summary['plant']}, seed {summary['seed']})",
        "",
        f"Objective F = dx - lambda t_cycle with lambda = {summary['lambda_percent_per_h']} %BL/h; dx is the "
        "forward displacement per cycle in the body frame at each cycle's start, in per cent of body length. "
        "Gamma: one-step improvement over the phase average on held-out simulations (1 is perfect). "
        "Verified values come from simulating the optimum periodically after a warm-up.",
        "",
        "| iteration | Gamma r_dot | Gamma xi | free-run dx error | sampled dx mean | best sampled F "
        "| optimum dx pred | optimum dx verified | F pred | F verified |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, it in its.items():
        r = it["results"]
        m, s, o = r["model"], r["sampled"], r["optimum"]
        lines.append(
            f"| {k} | {m['gamma_r_dot']:.3f} | {m['gamma_xi']:.3f} | {100 * m['free_run_dx_rel_error']:.1f} % | "
            f"{s['dx_percent_per_cycle']['mean']:.4f} | {s['best_F']:.4f} | {o['dx_pred_percent']:.4f} | "
            f"{o['dx_verified_percent']:.4f} | {o['F_pred']:.4f} | {o['F_verified']:.4f} |")
    lines += ["", "| iteration | box | optimum |", "|---|---|---|"]
    for k, it in its.items():
        box = ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in it["results"]["box"].items())
        lines.append(f"| {k} | {box} | {_fmt_params(it['results']['optimum']['params'])} |")
    lines += ["", "| iteration | simulations | cache hits | cache misses | wall time (s) |", "|---|---|---|---|---|"]
    for k, it in its.items():
        e = it["execution"]
        lines.append(f"| {k} | {e['simulations']} | {e['cache']['hits']} | {e['cache']['misses']} | "
                     f"{e['wall_time_s']:.1f} |")
    f = summary["final"]
    lines += ["", "## Final optimum", "",
              f"- iteration {f['iteration']}: {_fmt_params(f['params'])}",
              f"- verified F = {f['F_verified']:.4f} (predicted {f['F_pred']:.4f}); verified dx = "
              f"{f['dx_verified_percent']:.4f} %BL per cycle (predicted {f['dx_pred_percent']:.4f}, "
              f"{100 * f['dx_rel_error']:.1f} % apart)",
              f"- margin over the best iteration-0 sampled cycle: {f['margin_over_best_sampled_F']:+.4f}"]
    if "margin_over_centre_F" in f:
        lines.append(f"- margin over the verified iteration-0 box centre: {f['margin_over_centre_F']:+.4f}")
    b = f["best_verified"]
    lines.append(f"- best verified optimum of any iteration: iteration {b['iteration']}, F = {b['F_verified']:.4f}, "
                 f"dx = {b['dx_verified_percent']:.4f} %BL ({_fmt_params(b['params'])})")
    return "\n".join(lines) + "\n"


def render_sweep(summaries: list[dict]) -> tuple[dict, str]:
    """Compare the final optimum of several runs: JSON mapping and Markdown table."""
    doc = {s["run"]: s["final"] for s in summaries}
    lines = ["# gelcrawl sweep", "", "| run | lambda | final F verified | dx verified (%BL) | dx predicted | optimum |",
             "|---|---|---|---|---|---|"]
    for s in summaries:
        f = s["final"]
        lines.append(f"| {s['run']} | {s['lambda_percent_per_h']} | {f['F_verified']:.4f} | "
                     f"{f['dx_verified_percent']:.4f} | {f['dx_pred_percent']:.4f} | {_fmt_params(f['params'])} |")
    return doc, "\n".join(lines) + "\n"


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json_atomic(path: str | Path, doc: dict) -> None:
    write_text_atomic(path, json.dumps(doc, indent=2, sort_keys=True) + "\n")
