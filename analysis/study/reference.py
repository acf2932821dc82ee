"""A reference optimum for a plant without a known one: the best verified cycle of every run, refined locally.

The crawler has no closed-form or grid optimum (a dense grid of FE runs is unaffordable). Its regret is
measured against a reference: the best verified ``F`` any study run found (:func:`best_verified`), then
a bounded Nelder-Mead search from it in the unit cube of the full box (:func:`refine`), every point a
periodic verification run through :class:`analysis.study.evaluator.PeriodicEvaluator` (same cache,
same score, a resumable journal). The starting cycle is measured again as the first evaluation, so the
reference never rests on a number from another run's files.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from analysis.study.bench import Bench, BudgetExhausted
from analysis.study.evaluator import PeriodicEvaluator, progress, to_box

__all__ = ["Candidate", "best_verified", "refine", "REFERENCE_FORMAT"]

REFERENCE_FORMAT = "gelcrawl-reference/1"

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Candidate:
    """A verified cycle from a study file: its parameters (box units), ``F`` and where it was read."""

    params: np.ndarray
    F: float
    source: str


def best_verified(folders: list[Path], names: list[str]) -> tuple[Candidate, int]:
    """The best verified cycle in every study file under ``folders`` and how many cycles were read.

    Study files are ``trace.json``, ``journal.json`` and ``*interim*.json`` (:mod:`benchmarks.tools.loop_interim`):
    mappings whose ``events`` hold ``F`` and ``params``; events without an ``F`` (sampled simulations) are skipped.

    Parameters
    ----------
    folders : list of Path
        Searched recursively.
    names : list of str
        The box's parameter names; an event with another number of parameters is skipped.

    Raises
    ------
    ValueError
        If no verified cycle is found.
    """
    best, read = None, 0
    for folder in folders:
        files = sorted(set(Path(folder).rglob("trace.json")) | set(Path(folder).rglob("journal.json"))
                       | set(Path(folder).rglob("*interim*.json")))
        for path in files:
            try:
                events = json.loads(path.read_text()).get("events", [])
            except (OSError, ValueError, AttributeError) as exc:
                log.warning("skipping %s: %s", path, exc)
                continue
            for e in events:
                F, params = e.get("F"), e.get("params")
                if F is None or params is None or len(params) != len(names) or not np.isfinite(F):
                    continue
                read += 1
                if best is None or F > best.F:
                    best = Candidate(np.asarray(params, dtype=float), float(F), f"{path}:{e.get('sim', '?')}")
    if best is None:
        raise ValueError(f"no verified cycle with {len(names)} parameters in {[str(f) for f in folders]}")
    return best, read


def refine(bench: Bench, start: Candidate, budget: int, folder: Path, step: float = 0.05) -> dict:
    """Nelder-Mead from ``start`` in the unit cube of ``bench``'s full box, to the end of ``budget`` cycles.

    Parameters
    ----------
    bench : Bench
    start : Candidate
        The best verified cycle so far (:func:`best_verified`); measured again as evaluation 1.
    budget : int
        Cycles the refinement may simulate (``bench.eval_cycles`` per evaluation).
    folder : Path
        The refinement's folder (records, journal): a rerun replays its journal.
    step : float
        The initial simplex's edge along each parameter, unit-cube fraction (towards the inside at a bound).

    Returns
    -------
    dict
        ``F_star`` and ``x_star`` (the best evaluation), the start (as read and as measured again),
        ``moved_F`` (``F_star`` minus the start's measured ``F``), ``moved_unit_cube`` (largest change of
        any parameter, box fractions), and every evaluation.
    """
    box = bench.box
    u0 = np.clip((start.params - box.low) / box.width, 0.0, 1.0)
    simplex = [u0]
    for j in range(len(u0)):
        v = u0.copy()
        v[j] = v[j] + step if v[j] + step <= 1.0 else v[j] - step
        simplex.append(v)
    ev = PeriodicEvaluator(bench, folder, budget, label="reference")
    if ev.affordable < len(u0) + 2:
        raise ValueError(f"a budget of {budget} cycles affords {ev.affordable} evaluations; Nelder-Mead needs at "
                         f"least {len(u0) + 2} ({len(u0) + 2} x {bench.eval_cycles} cycles)")
    try:
        res = minimize(lambda u: -ev(to_box(bench, u)), u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(u0),
                       options={"initial_simplex": np.array(simplex), "maxfev": ev.affordable, "xatol": 1e-4,
                                "fatol": 1e-5})
        message = str(res.message)
    except BudgetExhausted as exc:  # its last simplex step asked for more than the budget
        message = f"budget spent: {exc}"
    events = ev.events
    k = int(np.argmax([e["F"] for e in events]))
    x_star = np.asarray(events[k]["params"])
    F_start = events[0]["F"]
    doc = {"format": REFERENCE_FORMAT, "measure_key": bench.measure_key(), "plant": bench.plant,
           "names": list(box.names), "F_star": float(events[k]["F"]), "x_star": x_star.tolist(),
           "start": {"source": start.source, "F_read": start.F, "F_measured": F_start,
                     "params": start.params.tolist()},
           "moved_F": float(events[k]["F"] - F_start),
           "moved_unit_cube": float(np.max(np.abs((x_star - start.params) / box.width))),
           "evaluations": len(events), "cycles": ev.spent, "replayed": ev.replayed, "message": message,
           "events": events}
    progress.info("reference: F* %.4f after %d evaluations (%d cycles), %+.4f over the start's %.4f",
                  doc["F_star"], len(events), ev.spent, doc["moved_F"], F_start)
    return doc
