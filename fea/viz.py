"""Pictures of a crawler record: deformed snapshots coloured by swelling, the area loop, displacement, the gait
diagram, animation.

``python -m fea figures R.h5 --out-dir D`` writes the four figures and
``python -m fea animate R.h5 --out crawler.gif`` an animation of one cycle
(GIF through Pillow; MP4 where ffmpeg exists). Everything here reads a
:class:`fea.core.record.Record` of the crawler plant: the layer contours
(``contours/A_passive`` ...) give each region's deformed shape, and its
swelling ratio ``J`` (current over cured area; the crawler is a 2-D body,
so the region's mean volume ratio) is the region's shoelace area over its
cured area from the record's settings. Files are written atomically.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np

from fea.core.atomic import atomic_path
from fea.core.record import Record
from fea.fem.mesh import polygon_area

__all__ = ["REGIONS", "region_swelling", "cycle_frames", "snapshots_figure", "area_loop_figure",
           "displacement_figure", "gait_figure", "animate_record", "save_figure", "write_figures"]

#: Regions drawn, with the settings that give their cured (length, thickness).
REGIONS = {"A_passive": ("length_A_m", "passive_A_m"), "A_active": ("length_A_m", "active_A_m"),
           "linker": ("linker_length_m", "linker_thickness_m"),
           "B_passive": ("length_B_m", "passive_B_m"), "B_active": ("length_B_m", "active_B_m")}


def _require_crawler(record: Record) -> None:
    missing = [name for name in REGIONS if name not in record.contours]
    if record.plant != "crawler" or missing:
        raise ValueError(f"expected a crawler record with layer contours {sorted(REGIONS)}; got plant "
                         f"{record.plant!r} with contours {sorted(record.contours)}")


def region_swelling(record: Record) -> dict[str, np.ndarray]:
    """Swelling ratio ``J`` (deformed over cured area) of every region at every output, shape (n,) each."""
    _require_crawler(record)
    out = {}
    for name, (length, thickness) in REGIONS.items():
        cured = float(record.settings[length]) * float(record.settings[thickness])
        out[name] = np.array([polygon_area(c) for c in record.contours[name]]) / cured
    return out


def cycle_frames(record: Record, cycle: int | None = None) -> np.ndarray:
    """Output indices of one cycle (default: the last complete one; the whole record without cycle metadata)."""
    starts = np.asarray(record.cycle_start_s, dtype=float)
    t = record.time_s
    if starts.size == 0:
        return np.arange(len(t))
    bounds = np.append(starts, t[-1])
    k = len(starts) - 1 if cycle is None else cycle
    if not 0 <= k < len(starts):
        raise ValueError(f"cycle {cycle} is not in the record: it has cycles 0 to {len(starts) - 1}")
    return np.flatnonzero((t >= bounds[k] - 1e-9) & (t <= bounds[k + 1] + 1e-9))


def _limits(record: Record, frames: np.ndarray) -> tuple:
    pts = np.concatenate([record.contours[name][frames].reshape(-1, 2) for name in REGIONS])
    pad = 0.05 * float(np.ptp(pts[:, 0]))
    return (pts[:, 0].min() - pad, pts[:, 0].max() + pad), (-0.2 * pad, pts[:, 1].max() + pad)


def _draw(ax, record: Record, i: int, swelling: dict, norm, cmap, limits) -> None:
    from matplotlib.patches import Polygon  # deferred: ~1.1 s (docs/design.md, section 10)

    ax.clear()
    for name in REGIONS:
        xy = record.contours[name][i] * 1e3
        ax.add_patch(Polygon(xy, closed=True, facecolor=cmap(norm(swelling[name][i])), edgecolor="k", lw=0.3))
    (x0, x1), (y0, y1) = limits
    ax.axhspan(y0 * 1e3 - 1.0, 0.0, color="0.8")  # the floor
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlim(x0 * 1e3, x1 * 1e3)
    ax.set_ylim(y0 * 1e3, y1 * 1e3)
    ax.set_aspect("equal")
    ax.set_title(f"t = {record.time_s[i] / 3600:.2f} h, {record.temperature_C[i]:.1f} C", fontsize=8)


def _swelling_scale(swelling: dict, frames: np.ndarray):
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)
    from matplotlib.colors import Normalize  # deferred: ~1.1 s (docs/design.md, section 10)

    values = np.concatenate([v[frames] for v in swelling.values()])
    return Normalize(float(values.min()), float(values.max())), plt.get_cmap("viridis")


def snapshots_figure(record: Record, cycle: int | None = None, n: int = 6):
    """``n`` deformed snapshots over one cycle, each region coloured by its ``J``, with the floor."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    frames = cycle_frames(record, cycle)
    swelling = region_swelling(record)
    norm, cmap = _swelling_scale(swelling, frames)
    limits = _limits(record, frames)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.1 * n + 0.6), sharex=True, constrained_layout=True)
    for ax, i in zip(np.atleast_1d(axes), frames[np.linspace(0, len(frames) - 1, n).round().astype(int)]):
        _draw(ax, record, int(i), swelling, norm, cmap, limits)
        ax.set_ylabel("y, mm", fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("x, mm")
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, label="swelling ratio J (area / cured)",
                 shrink=0.6)
    return fig


def area_loop_figure(record: Record):
    """Area of bilayer B against area of bilayer A (each over its value at t = 0), every cycle."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    a, b = record.shape[:, 0] / record.shape[0, 0], record.shape[:, 1] / record.shape[0, 1]
    fig, ax = plt.subplots(figsize=(4.5, 4.2), constrained_layout=True)
    points = ax.scatter(a, b, c=record.time_s / 3600, s=4, cmap="plasma")
    ax.plot(a, b, color="0.6", lw=0.5, zorder=0)
    ax.set_xlabel("area A / area A at t = 0")
    ax.set_ylabel("area B / area B at t = 0")
    ax.set_title("segment areas: a loop means a lag between the segments", fontsize=8)
    fig.colorbar(points, ax=ax, label="t, h")
    return fig


def displacement_figure(record: Record):
    """Centroid displacement (um and % of the body length) above the bath temperature, against time."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    dx = record.pose[:, 0] - record.pose[0, 0]
    fig, (ax, temp) = plt.subplots(2, 1, figsize=(7, 3.8), sharex=True, height_ratios=(3, 1),
                                   constrained_layout=True)
    ax.plot(record.time_s / 3600, dx * 1e6, color="C0")
    ax.set_ylabel("centroid x, um\n(+: from B towards A)")
    pct = ax.secondary_yaxis("right", functions=(lambda v: 1e-4 * v / record.body_length_m,
                                                 lambda p: 1e4 * p * record.body_length_m))
    pct.set_ylabel("% of body length")
    for start in np.asarray(record.cycle_start_s, dtype=float):
        for a in (ax, temp):
            a.axvline(start / 3600, color="0.85", lw=0.8, zorder=0)
    temp.plot(record.time_s / 3600, record.temperature_C, color="C3")
    temp.set_ylabel("bath, C")
    temp.set_xlabel("t, h")
    return fig


def gait_figure(record: Record, cycle: int | None = None):
    """The footfall diagram of one cycle (default the last): which segment touches, sticks or slips, and carries
    the weight, above the bath temperature and the body's move (:mod:`fea.gait`)."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    from fea.gait import SEGMENT_NAMES, half_cycle_gait, segment_contact, temperature_trend  # deferred: this figure only

    frames = cycle_frames(record, cycle)
    contact = segment_contact(record)
    t = (record.time_s[frames] - record.time_s[frames[0]]) / 3600
    fig, axes = plt.subplots(4, 1, figsize=(7, 6.2), sharex=True, height_ratios=(1, 1.3, 1.3, 1.3),
                             constrained_layout=True)
    temp, feet, weight, move = axes
    temp.plot(t, record.temperature_C[frames], color="C3")
    temp.set_ylabel("bath, C")
    heating = temperature_trend(record.temperature_C[frames]) > 0
    for ax in axes:
        ax.fill_between(t, 0, 1, where=heating, step="pre", color="C3", alpha=0.07, lw=0,
                        transform=ax.get_xaxis_transform())
    # one band per segment: grey where it is off the floor, coloured by its sliding fraction where it touches
    state = np.where(contact.touching[frames], contact.sliding_fraction[frames], np.nan).T  # (segments, m)
    edges_t = np.concatenate([t[:1], 0.5 * (t[1:] + t[:-1]), t[-1:]])
    feet.pcolormesh(edges_t, np.arange(len(SEGMENT_NAMES) + 1), np.zeros_like(state), cmap="Greys", vmin=0, vmax=8)
    mesh = feet.pcolormesh(edges_t, np.arange(len(SEGMENT_NAMES) + 1), state, cmap="viridis", vmin=0, vmax=1)
    feet.set_yticks(np.arange(len(SEGMENT_NAMES)) + 0.5, SEGMENT_NAMES)
    feet.set_ylabel("on the floor\n(white: off it)")
    fig.colorbar(mesh, ax=feet, label="sliding\nfraction", shrink=0.9)
    for k, name in enumerate(SEGMENT_NAMES):
        weight.plot(t, 100 * contact.weight_share[frames, k], label=name, color=f"C{k}")
    weight.set_ylabel("weight carried, %")
    weight.legend(fontsize=7, ncol=3, loc="upper right")
    move.plot(t, 1e6 * (record.pose[frames, 0] - record.pose[frames[0], 0]), color="k")
    move.set_ylabel("centroid x, um")
    move.set_xlabel("t in the cycle, h (shaded: heating)")
    dx = ", ".join(f"{h['half']} {h['dx_um']:+.1f} um" for h in half_cycle_gait(record, frames))
    temp.set_title(f"gait of cycle {cycle if cycle is not None else len(record.cycle_start_s) - 1}: {dx}",
                   fontsize=8)
    return fig


def save_figure(fig, path: Path) -> None:
    """Write ``fig`` to ``path`` atomically (its format from the suffix, 150 dpi) and close it."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=150)
    plt.close(fig)


def write_figures(record: Record, out_dir: str | Path, cycle: int | None = None) -> list[Path]:
    """Write ``snapshots.png``, ``area_loop.png``, ``displacement.png`` and ``gait.png`` into ``out_dir``; return
    the paths."""
    out_dir = Path(out_dir)
    paths = []
    for name, fig in (("snapshots.png", snapshots_figure(record, cycle)), ("area_loop.png", area_loop_figure(record)),
                      ("displacement.png", displacement_figure(record)), ("gait.png", gait_figure(record, cycle))):
        save_figure(fig, out_dir / name)
        paths.append(out_dir / name)
    return paths


def animate_record(record: Record, out: str | Path, cycle: int | None = None, fps: int = 12,
                   max_frames: int = 120) -> Path:
    """An animation of one cycle (snapshots coloured by ``J``): ``.gif`` through Pillow, ``.mp4`` with ffmpeg."""
    import matplotlib.pyplot as plt  # deferred: ~1.1 s (docs/design.md, section 10)

    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ValueError(f"--out {out}: expected a .gif or .mp4 file name")
    if out.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(f"--out {out}: writing MP4 needs ffmpeg, which is not on the PATH; use a .gif name")
    frames = cycle_frames(record, cycle)
    frames = frames[np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int)]
    swelling = region_swelling(record)
    norm, cmap = _swelling_scale(swelling, frames)
    limits = _limits(record, frames)
    fig, ax = plt.subplots(figsize=(7, 2.4), constrained_layout=True)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="J", shrink=0.8)
    if out.suffix == ".gif":
        from PIL import Image  # deferred: ~0.02 s, with matplotlib (docs/design.md, section 10)

        images = []
        for i in frames:
            _draw(ax, record, int(i), swelling, norm, cmap, limits)
            fig.canvas.draw()
            images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("P", palette=Image.ADAPTIVE))
        buffer = io.BytesIO()
        images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)
        with atomic_path(out) as tmp:
            tmp.write_bytes(buffer.getvalue())
    else:
        from matplotlib.animation import FFMpegWriter, FuncAnimation  # deferred: ~1.1 s (docs/design.md, section 10)

        animation = FuncAnimation(fig, lambda k: _draw(ax, record, int(frames[k]), swelling, norm, cmap, limits),
                                  frames=len(frames))
        with atomic_path(out) as tmp:
            animation.save(str(tmp), writer=FFMpegWriter(fps=fps, extra_args=["-f", "mp4"]))
    plt.close(fig)
    return out
