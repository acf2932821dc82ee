"""Figures of a run (PNG). Each function takes plain data and a path; nothing here reads results.

Every axis carries its unit; legends sit outside the axes, so they never
cover data. ``box_and_optimum.png`` (formerly ``trajectory.png``) shows each
parameter's search box and optimum per iteration.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from analysis.cycle.waveforms import UNITS  # noqa: E402
from analysis.report.summary import RunSummary  # noqa: E402
from fea.core.atomic import atomic_path  # noqa: E402
from fea.core.schedule import Schedule  # noqa: E402

__all__ = ["PLOT_NAMES", "axis_unit", "plot_cycles", "plot_tube", "plot_phase_error", "plot_displacement",
           "plot_box_and_optimum"]

#: The figures of a run, in report order (file stems under ``results/{run}/plots/``).
PLOT_NAMES = ("cycles", "tube", "phase_error", "displacement", "box_and_optimum")

_UNIT_TEXT = {"degC": "°C", "1": "dimensionless", "rad": "rad", "h": "h"}


def axis_unit(unit: str) -> str:
    """The unit as written on an axis: ``degC`` becomes ``°C``, ``1`` becomes ``dimensionless``.

    Parameters
    ----------
    unit : str
        A unit as stored in records and features (``degC``, ``rad``, ``h``, ``1``, ...).

    Returns
    -------
    str
        The unit for a label, e.g. ``"°C"``.
    """
    return _UNIT_TEXT.get(unit, unit)


def _save(fig: Figure, path: str | Path) -> Figure:
    """Write ``fig`` to ``path`` atomically, release it from pyplot and return it (tests inspect its axes)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)
    return fig


def _legend_below(fig: Figure, ax, ncol: int = 2) -> None:
    """One figure legend under the axes (the figure needs a constrained layout)."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)


def plot_cycles(schedules: dict[str, Schedule], path: str | Path, max_cycles: int = 4) -> Figure:
    """Bath temperature against time for labelled schedules.

    Parameters
    ----------
    schedules : dict of str to Schedule
        Legend label to schedule; each is drawn over its first ``max_cycles`` cycles.
    path : str or Path
        The PNG to write.
    max_cycles : int
        Number of cycles drawn per schedule.

    Returns
    -------
    Figure
        The figure, already written to ``path`` and closed.
    """
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    for label, s in schedules.items():
        end = s.cycle_start_s[max_cycles] if len(s.cycle_start_s) > max_cycles else s.time_s[-1]
        keep = s.time_s <= end
        ax.plot(s.time_s[keep] / 3600, s.temperature_C[keep], lw=1.5, label=label)
    ax.set_xlabel("time (h)")
    ax.set_ylabel("bath temperature (°C)")
    ax.grid(alpha=0.3)
    _legend_below(fig, ax, ncol=max(1, len(schedules)))
    return _save(fig, path)


def plot_tube(tubes: list[tuple[int, np.ndarray, np.ndarray]], shape_names, path: str | Path,
              shape_units: str = "rad") -> Figure:
    """Sampled shapes around each iteration's limit cycle, in the plane of the first two shape variables.

    Parameters
    ----------
    tubes : list of (int, ndarray (n, d), ndarray (m, d))
        Per iteration: its number, the sampled training shapes and the fitted limit cycle.
    shape_names : sequence of str
        Names of the shape variables (the first two label the axes).
    path : str or Path
        The PNG to write.
    shape_units : str
        Unit of the shape variables (the swimmer's joint angles: rad).

    Returns
    -------
    Figure
        The figure, already written to ``path`` and closed.
    """
    fig, ax = plt.subplots(figsize=(6, 6), layout="constrained")
    for i, (k, r, lc) in enumerate(tubes):
        colour = f"C{i % 10}"
        ax.plot(r[:, 0], r[:, 1], ".", ms=1, alpha=0.15, color=colour)
        ax.plot(np.append(lc[:, 0], lc[0, 0]), np.append(lc[:, 1], lc[0, 1]), color=colour, lw=2,
                label=f"iteration {k} limit cycle")
    unit = axis_unit(shape_units)
    ax.set_xlabel(f"{shape_names[0]} ({unit})")
    ax.set_ylabel(f"{shape_names[1]} ({unit})")
    ax.grid(alpha=0.3)
    _legend_below(fig, ax, ncol=min(2, max(1, len(tubes))))
    return _save(fig, path)


def plot_phase_error(per_phase: list[tuple[int, dict]], path: str | Path, shape_units: str = "rad") -> Figure:
    """Mean one-step error norms against phase per iteration: the model (solid) and the phase average (dashed).

    Parameters
    ----------
    per_phase : list of (int, dict)
        Per iteration: its number and the ``per_phase`` part of its ``metrics.json``.
    path : str or Path
        The PNG to write.
    shape_units : str
        Unit of the shape variables; the shape velocity error is in this unit per second.

    Returns
    -------
    Figure
        The figure, already written to ``path`` and closed.
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), layout="constrained")
    for i, (k, p) in enumerate(per_phase):
        c = p["phase_bin_centres_rad"]
        for ax, key in zip(axes, ("r_dot", "xi")):
            ax.plot(c, p[f"{key}_model"], color=f"C{i}", label=f"iteration {k} model")
            ax.plot(c, p[f"{key}_baseline"], "--", color=f"C{i}", alpha=0.6, label=f"iteration {k} phase average")
    axes[0].set_title("shape velocity")
    axes[0].set_ylabel(f"mean one-step error |Δr_dot| ({axis_unit(shape_units)}/s)")
    axes[1].set_title("body velocity")
    axes[1].set_ylabel("mean one-step error |Δξ| (m/s and rad/s)")
    for ax in axes:
        ax.set_xlabel("phase (rad)")
        ax.set_xlim(0, 2 * np.pi)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    _legend_below(fig, axes[1], ncol=min(4, 2 * max(1, len(per_phase))))
    return _save(fig, path)


def plot_displacement(summary: RunSummary, path: str | Path) -> Figure:
    """Displacement per cycle per iteration: sampled (mean, min-max), predicted and verified optimum.

    Parameters
    ----------
    summary : RunSummary
        A run's summary.
    path : str or Path
        The PNG to write.

    Returns
    -------
    Figure
        The figure, already written to ``path`` and closed.
    """
    its = [it.results for _, it in sorted(summary.iterations.items())]
    k = np.array(sorted(summary.iterations))
    s = [r.sampled.dx_percent_per_cycle for r in its]
    mean = np.array([v.mean for v in s])
    fig, ax = plt.subplots(figsize=(6.5, 4.6), layout="constrained")
    ax.errorbar(k - 0.1, mean, yerr=[mean - [v.min for v in s], np.array([v.max for v in s]) - mean],
                fmt="o", capsize=3, label="sampled cycles (mean, min-max)")
    ax.plot(k, [r.optimum.dx_pred_percent for r in its], "s-", label="optimum, predicted")
    ax.plot(k + 0.1, [r.optimum.dx_verified_percent for r in its], "D-", label="optimum, verified")
    ax.set_xticks(k)
    ax.set_xlabel("iteration")
    ax.set_ylabel("displacement per cycle (% body length)")
    ax.grid(alpha=0.3)
    _legend_below(fig, ax, ncol=3)
    return _save(fig, path)


def _padded(low: float, high: float, pad: float = 0.08) -> tuple[float, float]:
    """``[low, high]`` widened by ``pad`` of its width on both sides (markers on an edge stay whole)."""
    width = (high - low) or max(abs(low), 1.0)
    return low - pad * width, high + pad * width


def plot_box_and_optimum(summary: RunSummary, full_ranges: dict, path: str | Path) -> Figure:
    """Each parameter's search box (bar) and optimum (marker) per iteration, inside its full range (dotted).

    Parameters
    ----------
    summary : RunSummary
        A run's summary.
    full_ranges : dict of str to [float, float]
        The config's ``waveform.full_ranges``; the y axes span them with a margin, so optima on an edge
        are drawn whole.
    path : str or Path
        The PNG to write.

    Returns
    -------
    Figure
        The figure, already written to ``path`` and closed.
    """
    its = [it.results for _, it in sorted(summary.iterations.items())]
    box0 = its[0].box
    names = [n for n in full_ranges if n in box0] + [n for n in box0 if n not in full_ranges]
    k = np.array(sorted(summary.iterations))
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 4), layout="constrained", squeeze=False)
    for ax, name in zip(axes[0], names):
        lo = np.array([r.box[name][0] for r in its])
        hi = np.array([r.box[name][1] for r in its])
        ax.bar(k, hi - lo, bottom=lo, width=0.5, alpha=0.3, color="C0", label="search box")
        ax.plot(k, [r.optimum.params[name] for r in its], "o-", color="C3", ms=6,
                label="optimum", clip_on=False, zorder=3)
        full = full_ranges[name]
        ax.axhline(full[0], color="k", lw=0.8, ls=":", label="full range")
        ax.axhline(full[1], color="k", lw=0.8, ls=":")
        ax.set_ylim(*_padded(min(full[0], lo.min()), max(full[1], hi.max())))
        ax.set_xlim(k.min() - 0.5, k.max() + 0.5)
        ax.set_title(name)
        ax.set_xticks(k)
        ax.set_xlabel("iteration")
        ax.set_ylabel(f"{name} ({axis_unit(UNITS.get(name, '1'))})")
    _legend_below(fig, axes[0][0], ncol=3)
    return _save(fig, path)
