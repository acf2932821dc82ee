"""Run summaries: what each iteration simulated and how far the body moved.

``summary.json`` holds, per iteration, the simulation and cycle counts, the
forward displacement per cycle (per cent of body length, cycles after the
warm-up, training and test simulations together: mean, min, max) and the
cache hits. ``summary.md`` shows the same as a table.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.features import Features
from fea.record import atomic_path

__all__ = ["iteration_summary", "render_markdown", "write_summary"]


def iteration_summary(features: list[Features], notes: list[dict], metrics: dict | None = None) -> dict:
    """Summarise one iteration.

    Parameters
    ----------
    features : list of Features
        One per simulation of the iteration.
    notes : list of dict
        The provenance notes of the same simulations (``cache_hit``, ``wall_time_s``).
    metrics : dict, optional
        The iteration's ``metrics.json`` (model scores on the test simulations).
    """
    if not features:
        raise ValueError("an iteration summary needs at least one simulation")
    dx = np.concatenate([f.dx_percent[f.warmup_cycles:] for f in features])
    turn = np.concatenate([f.cycle_displacement[f.warmup_cycles:, 2] for f in features])
    hits = sum(bool(n["cache_hit"]) for n in notes)
    model = {}
    if metrics is not None:
        model = {"model": {"gamma_r_dot": metrics["gamma_r_dot"], "gamma_xi": metrics["gamma_xi"],
                           "free_run_dx_rel_error": metrics["free_run"]["rel_error"]}}
    return {
        **model,
        "simulations": len(features),
        "train_simulations": sum(f.sim_id.startswith("train") for f in features),
        "test_simulations": sum(f.sim_id.startswith("test") for f in features),
        "cycles_simulated": int(sum(f.cycle_params.shape[0] for f in features)),
        "cycles_measured": int(dx.size),
        "dx_percent_per_cycle": {"mean": float(dx.mean()), "min": float(dx.min()), "max": float(dx.max())},
        "turn_rad_per_cycle_mean": float(turn.mean()),
        "cache": {"hits": hits, "misses": len(notes) - hits},
        "simulation_wall_time_s": float(sum(n.get("wall_time_s", 0.0) for n in notes)),
    }


def render_markdown(summary: dict) -> str:
    """A Markdown page of a run summary."""
    lines = [
        f"# gelcrawl run `{summary['run']}` ({summary['plant']})",
        "",
        "Displacement per cycle is forward motion in the body frame at the start of each cycle, "
        "in per cent of body length, over all cycles after the warm-up.",
        "",
        "Gamma: one-step improvement over the phase average on the test simulations (1 is perfect); "
        "free-run error: sum |dx_pred - dx_true| / sum |dx_true| per test cycle.",
        "",
        "| iteration | simulations | cycles simulated | cycles measured | dx mean (%BL) | dx min | dx max "
        "| Gamma r_dot | Gamma xi | free-run dx error | cache hits | cache misses |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, it in summary["iterations"].items():
        dx = it["dx_percent_per_cycle"]
        m = it.get("model")
        model = (f"{m['gamma_r_dot']:.3f} | {m['gamma_xi']:.3f} | {100 * m['free_run_dx_rel_error']:.1f} %"
                 if m else "- | - | -")
        lines.append(
            f"| {k} | {it['simulations']} | {it['cycles_simulated']} | {it['cycles_measured']} | "
            f"{dx['mean']:.4f} | {dx['min']:.4f} | {dx['max']:.4f} | {model} | "
            f"{it['cache']['hits']} | {it['cache']['misses']} |"
        )
    return "\n".join(lines) + "\n"


def write_summary(summary: dict, json_path: str | Path, md_path: str | Path) -> None:
    """Write the summary as JSON and Markdown, each atomically."""
    with atomic_path(json_path) as tmp:
        tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    with atomic_path(md_path) as tmp:
        tmp.write_text(render_markdown(summary))
