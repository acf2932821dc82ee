"""The crawler's gait read from its contact state: which segment touches, carries the weight, sticks or slips.

A crawler record (:mod:`fea.plants.crawler`) holds, at every output, each segment's contact length,
floor normal force and sliding fraction (of the time step ending there). This module turns them into
the footfall diagram of legged locomotion (:func:`fea.viz.gait_figure`) and into a table per
half-cycle (:func:`half_cycle_gait`): a half-cycle is cooling from where the bath starts to cool to
where it starts to warm (its ramp and the hold after it), heating the rest. The body's net motion is
read from the same record, so a statement such as "B anchors while A slides" can be checked against
the contact state rather than inferred from centroid moves::

    python -m fea gait R.h5            # the table of the last cycle
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.core.record import Record
from fea.plants.crawler_geometry import SEGMENTS

__all__ = ["SEGMENT_NAMES", "SegmentContact", "segment_contact", "temperature_trend", "half_cycle_gait",
           "gait_table"]

#: the segments, in the order of the record's ``segment_*`` statistics (the crawler mesh's segment tags)
SEGMENT_NAMES = SEGMENTS

#: a segment touches the floor when it carries more than this share of the weight (the floor's own 1 %
#: threshold is on the traction; a point under a few nanometres of penalty carries next to nothing)
TOUCH_SHARE = 1e-3


@dataclass(frozen=True)
class SegmentContact:
    """Each segment's contact state at every output of a crawler record.

    Attributes
    ----------
    time_s : (n,) array
    contact_length_m : (n, 3) array
        Reference length of the segment's edges in contact (m), segments as :data:`SEGMENT_NAMES`.
    weight_share : (n, 3) array
        The segment's share of the floor's normal force (the rows sum to 1).
    sliding_fraction : (n, 3) array
        The part of its contact length at the friction limit (0 where it does not touch).
    touching : (n, 3) bool array
        Whether it carries more than :data:`TOUCH_SHARE` of the weight.
    """

    time_s: np.ndarray
    contact_length_m: np.ndarray
    weight_share: np.ndarray
    sliding_fraction: np.ndarray
    touching: np.ndarray


def segment_contact(record: Record) -> SegmentContact:
    """The contact state of every segment at every output of ``record`` (a crawler record)."""
    stats = record.solver_stats
    keys = ("segment_contact_length_m", "segment_normal_force_N_per_m", "segment_sliding_fraction")
    missing = [key for key in keys if key not in stats]
    if record.plant != "crawler" or missing:
        raise ValueError(f"expected a crawler record with per-segment floor statistics {list(keys)}; got plant "
                         f"{record.plant!r} without {missing} (records of crawler revision 8 on have them)")
    length, force, sliding = (np.asarray(stats[key], dtype=float) for key in keys)
    n = len(record.time_s)
    if not length.shape == force.shape == sliding.shape == (n, len(SEGMENT_NAMES)):
        raise ValueError(f"per-segment floor statistics of shapes {length.shape}, {force.shape}, {sliding.shape}; "
                         f"expected ({n}, {len(SEGMENT_NAMES)}) each")
    total = force.sum(axis=1, keepdims=True)
    share = np.divide(force, total, out=np.zeros_like(force), where=total > 0)
    return SegmentContact(record.time_s, length, share, sliding, share > TOUCH_SHARE)


def temperature_trend(temperature_C: np.ndarray) -> np.ndarray:
    """``-1`` where the bath is cooling or holding after a cooling ramp, ``+1`` heating or holding after it.

    Parameters
    ----------
    temperature_C : (n,) array

    Returns
    -------
    (n,) int array
        The sign of the last non-zero change up to each sample (the first sample takes the first change's).
    """
    change = np.sign(np.diff(np.asarray(temperature_C, dtype=float)))
    if not change.any():
        return np.full(len(temperature_C), -1)
    index = np.where(change != 0, np.arange(len(change)), -1)
    last = np.maximum.accumulate(index)  # the last non-zero change at or before each step
    first = int(np.flatnonzero(change)[0])
    trend = change[np.where(last >= 0, last, first)]
    return np.concatenate([[trend[0]], trend]).astype(int)


def half_cycle_gait(record: Record, frames: np.ndarray) -> list[dict]:
    """The gait of the outputs ``frames`` (one cycle: :func:`fea.viz.cycle_frames`), per half-cycle.

    Parameters
    ----------
    record : Record
        A crawler record with per-segment floor statistics.
    frames : (m,) int array
        Consecutive output indices, e.g. one cycle's.

    Returns
    -------
    list of dict
        One per half-cycle in order (``"cooling"``, ``"heating"``), with ``duration_h``, the body's
        centroid move ``dx_um`` over it (+x from B towards A) and per segment (``segments[name]``)
        the share of the half's time it touches (``touching``), its mean share of the weight
        (``weight_share``), its mean sliding fraction while it touches (``sliding_while_touching``)
        and its largest contact length (``max_contact_um``).
    """
    frames = np.asarray(frames, dtype=int)
    if frames.size < 2 or np.any(np.diff(frames) != 1):
        raise ValueError(f"frames must be at least 2 consecutive output indices; got {frames.size} "
                         f"from {frames[:1].tolist()} to {frames[-1:].tolist()}")
    contact = segment_contact(record)
    trend = temperature_trend(record.temperature_C[frames])
    t = record.time_s[frames]
    x = record.pose[frames, 0]
    # each interval between outputs belongs to the half its end sample is in (the contact figures are
    # those of the step ending at the output)
    halves = []
    for name, sign in (("cooling", -1), ("heating", 1)):
        ends = np.flatnonzero(trend[1:] == sign) + 1
        if ends.size == 0:
            continue
        dt = t[ends] - t[ends - 1]
        at = frames[ends]
        segments = {}
        for k, seg in enumerate(SEGMENT_NAMES):
            touch = contact.touching[at, k]
            segments[seg] = {
                "touching": float(dt @ touch / dt.sum()),
                "weight_share": float(dt @ contact.weight_share[at, k] / dt.sum()),
                "sliding_while_touching": (float(dt[touch] @ contact.sliding_fraction[at[touch], k]
                                                 / dt[touch].sum()) if touch.any() else 0.0),
                "max_contact_um": float(contact.contact_length_m[at, k].max() * 1e6),
            }
        halves.append({"half": name, "duration_h": float(dt.sum() / 3600.0),
                       "dx_um": float((x[ends] - x[ends - 1]).sum() * 1e6), "segments": segments})
    return halves


def gait_table(halves: list[dict]) -> str:
    """:func:`half_cycle_gait`'s result as a Markdown table, one row per half-cycle and segment."""
    lines = ["| half | h | body dx, um | segment | touching, % of time | weight, % | sliding while touching, % "
             "| longest contact, um |", "|---|---|---|---|---|---|---|---|"]
    for half in halves:
        for seg, s in half["segments"].items():
            lines.append(f"| {half['half']} | {half['duration_h']:.2f} | {half['dx_um']:+.2f} | {seg} | "
                         f"{100 * s['touching']:.0f} | {100 * s['weight_share']:.0f} | "
                         f"{100 * s['sliding_while_touching']:.0f} | {s['max_contact_um']:.0f} |")
    return "\n".join(lines)
