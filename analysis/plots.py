"""Figures of a run (PNG). Each function takes plain data and a path; nothing here reads results."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fea.core.schedule import Schedule  # noqa: E402

__all__ = ["plot_cycles", "plot_tube", "plot_phase_error", "plot_displacement", "plot_trajectory"]


def _save(fig, path: str | Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_cycles(schedules: dict[str, Schedule], path: str | Path, max_cycles: int = 4) -> None:
    """Temperature against time for labelled schedules (their first ``max_cycles`` cycles)."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for label, s in schedules.items():
        end = s.cycle_start_s[max_cycles] if len(s.cycle_start_s) > max_cycles else s.time_s[-1]
        keep = s.time_s <= end
        ax.plot(s.time_s[keep] / 3600, s.temperature_C[keep], lw=1.5, label=label)
    ax.set_xlabel("time (h)")
    ax.set_ylabel("bath temperature (C)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_tube(tubes: list[tuple[int, np.ndarray, np.ndarray]], shape_names, path: str | Path) -> None:
    """Sampled shapes around each iteration's limit cycle.

    ``tubes``: (iteration, sampled shapes (n, d), limit cycle (m, d)); the first two shape variables are drawn.
    """
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for i, (k, r, lc) in enumerate(tubes):
        colour = f"C{i % 10}"
        ax.plot(r[:, 0], r[:, 1], ".", ms=1, alpha=0.15, color=colour)
        ax.plot(np.append(lc[:, 0], lc[0, 0]), np.append(lc[:, 1], lc[0, 1]), color=colour, lw=2,
                label=f"iteration {k} limit cycle")
    ax.set_xlabel(shape_names[0])
    ax.set_ylabel(shape_names[1])
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_phase_error(per_phase: list[tuple[int, dict]], path: str | Path) -> None:
    """Mean one-step error norms against phase for each iteration (model solid, phase average dashed)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for i, (k, p) in enumerate(per_phase):
        c = p["phase_bin_centres_rad"]
        for ax, key in zip(axes, ("r_dot", "xi")):
            ax.plot(c, p[f"{key}_model"], color=f"C{i}", label=f"iteration {k} model")
            ax.plot(c, p[f"{key}_baseline"], "--", color=f"C{i}", alpha=0.6, label=f"iteration {k} phase average")
    axes[0].set_title("shape velocity error")
    axes[1].set_title("body velocity error")
    for ax in axes:
        ax.set_xlabel("phase (rad)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    _save(fig, path)


def plot_displacement(summary: dict, path: str | Path) -> None:
    """Displacement per cycle per iteration: sampled (mean, min-max), predicted and verified optimum."""
    its = summary["iterations"]
    k = np.array([int(i) for i in its])
    s = [its[i]["results"]["sampled"]["dx_percent_per_cycle"] for i in its]
    mean = np.array([v["mean"] for v in s])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(k - 0.1, mean, yerr=[mean - [v["min"] for v in s], np.array([v["max"] for v in s]) - mean],
                fmt="o", capsize=3, label="sampled cycles (mean, min-max)")
    ax.plot(k, [its[i]["results"]["optimum"]["dx_pred_percent"] for i in its], "s-", label="optimum, predicted")
    ax.plot(k + 0.1, [its[i]["results"]["optimum"]["dx_verified_percent"] for i in its], "D-",
            label="optimum, verified")
    ax.set_xticks(k)
    ax.set_xlabel("iteration")
    ax.set_ylabel("displacement per cycle (% body length)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_trajectory(summary: dict, full_ranges: dict, path: str | Path) -> None:
    """Each parameter's box per iteration (bars) and the optimum (line), inside the full range."""
    its = summary["iterations"]
    names = list(its["0"]["results"]["box"])
    k = np.array([int(i) for i in its])
    fig, axes = plt.subplots(1, len(names), figsize=(3 * len(names), 3.6))
    for ax, name in zip(np.atleast_1d(axes), names):
        lo = np.array([its[i]["results"]["box"][name][0] for i in its])
        hi = np.array([its[i]["results"]["box"][name][1] for i in its])
        ax.bar(k, hi - lo, bottom=lo, width=0.5, alpha=0.3, color="C0", label="box")
        ax.plot(k, [its[i]["results"]["optimum"]["params"][name] for i in its], "o-", color="C3", label="optimum")
        ax.axhline(full_ranges[name][0], color="k", lw=0.8, ls=":")
        ax.axhline(full_ranges[name][1], color="k", lw=0.8, ls=":")
        ax.set_title(name)
        ax.set_xticks(k)
        ax.set_xlabel("iteration")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    _save(fig, path)
