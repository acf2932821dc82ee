"""One method with one seed on a budget, resumable, and the summary of many such traces."""

from __future__ import annotations

import logging
import shutil
import time

import numpy as np

from analysis.study.bench import Bench
from analysis.study.evaluator import PeriodicEvaluator
from analysis.study.loop import run_loop
from analysis.study.peers import PEERS, missing_packages
from fea.core.atomic import read_json, write_json_atomic

__all__ = ["METHODS", "LABELS", "TABLE_BUDGETS", "FORMAT", "run_method", "best_curve", "summarise"]

log = logging.getLogger(__name__)

METHODS = ("loop", "random", "bo", "tpe", "cmaes")
LABELS = {"loop": "model-based loop (default)", "random": "random search", "bo": "GP Bayesian optimisation",
          "tpe": "Optuna TPE", "cmaes": "Optuna CMA-ES"}
TABLE_BUDGETS = (150, 300, 550)
FORMAT = "gelcrawl-sample-efficiency/2"
#: a task folder's key and budget: an unfinished task with the same ones resumes
TASK = "task.json"


def run_method(bench: Bench, method: str, seed: int, budget: int, rerun: bool = False) -> dict:
    """Run one method with one seed (or reuse its finished trace) and write ``trace.json``.

    Parameters
    ----------
    bench : Bench
    method : str
        One of :data:`METHODS`.
    seed : int
    budget : int
        Cycles the method may simulate.
    rerun : bool
        Recompute a finished trace (through the cache) instead of reusing it.

    Notes
    -----
    An unfinished task (killed) with the same study key and budget resumes in its folder: a peer from
    its per-evaluation journal (:class:`analysis.study.evaluator.PeriodicEvaluator`), the loop by
    Snakemake's own bookkeeping (finished jobs are not rerun).

    Returns
    -------
    dict
        ``method``, ``seed``, ``budget``, ``events`` (every simulation: record, cycles charged, cumulative
        cycles, verified F or None), ``cycles_charged``, ``wall_time_s``, ``cache_hits``, ``simulations``,
        ``replayed`` (a resumed peer's evaluations answered from its journal).
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {list(METHODS)}")
    folder = bench.out / method / f"seed{seed}"
    trace = folder / "trace.json"
    # a peer's trace depends on the measurement only; the loop's on its settings too
    key = bench.key() if method == "loop" else bench.measure_key()
    if trace.exists() and not rerun:
        doc = read_json(trace)
        if doc.get("key") == key and doc.get("budget") == budget and doc.get("format") == FORMAT:
            log.info("%s seed %d: reusing %s", method, seed, trace)
            return doc
    task = folder / TASK
    if folder.exists() and (rerun or not task.exists() or read_json(task) != {"key": key, "budget": budget}):
        shutil.rmtree(folder)  # outdated, or --rerun: start again (its simulations are in the cache)
    elif folder.exists():
        log.info("%s seed %d: resuming the unfinished task in %s", method, seed, folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(task, {"key": key, "budget": budget})
    start = time.perf_counter()
    label = f"{method} seed {seed}"
    if method == "loop":
        events, replayed = run_loop(bench, seed, budget, folder, label=label), 0
    else:
        missing = missing_packages(method)
        if missing:
            raise RuntimeError(f"method {method} needs {missing}: pip install -e '.[bench]'")
        ev = PeriodicEvaluator(bench, folder, budget, label=label)
        PEERS[method](ev, seed)
        events, replayed = ev.events, ev.replayed
    wall = time.perf_counter() - start
    notes = [read_json(folder / e["record"].replace(".h5", ".json")) for e in events]
    doc = {"format": FORMAT, "key": key, "method": method, "seed": int(seed), "budget": int(budget),
           "plant": bench.plant, "events": events, "cycles_charged": int(sum(e["cycles"] for e in events)),
           "simulations": len(events), "cache_hits": int(sum(bool(n["cache_hit"]) for n in notes)),
           "replayed": int(replayed), "wall_time_s": wall}
    write_json_atomic(trace, doc, indent=1)
    log.info("%s seed %d: %d simulations, %d cycles, best F %.4f, %.1f s (%d cache hits)", method, seed,
             len(events), doc["cycles_charged"], max(e["F"] for e in events if e["F"] is not None), wall,
             doc["cache_hits"])
    return doc
def best_curve(events: list[dict], cycles: np.ndarray) -> np.ndarray:
    """Best verified F known after each number of simulated cycles in ``cycles`` (NaN before the first).

    Parameters
    ----------
    events : list of dict
        A trace's events (``cumulative_cycles`` and ``F``, None for a non-verification run).
    cycles : ndarray of int

    Returns
    -------
    ndarray
        Same shape as ``cycles``.
    """
    out = np.full(len(cycles), np.nan)
    best, done = -np.inf, []
    for e in events:
        if e["F"] is not None:
            best = max(best, e["F"])
            done.append((e["cumulative_cycles"], best))
    for c, b in done:
        out[cycles >= c] = b
    return out


def summarise(traces: list[dict], F_star: float | None, budget: int, table_budgets=TABLE_BUDGETS) -> dict:
    """Median and quartiles per method of the best verified F (and the regret, if ``F_star`` is known).

    Parameters
    ----------
    traces : list of dict
        :func:`run_method` results, any methods and seeds.
    F_star : float or None
        The true optimum (None: no regret).
    budget : int
        The curves run from 0 to ``budget`` cycles.
    table_budgets : tuple of int
        The table's budgets (those above ``budget`` are left out).

    Returns
    -------
    dict
        ``cycles``, ``curves`` (per method ``q25``, ``median``, ``q75``), ``table`` (per method and
        budget: seeds, cycles used, median and quartiles of the best F, median regret, F per seed),
        ``winners`` (per budget: the method with the highest median, the runner-up and the margin)
        and ``methods``.
    """
    cycles = np.arange(budget + 1)
    methods = [m for m in METHODS if any(t["method"] == m for t in traces)]
    curves, table = {}, {}
    for m in methods:
        tr = sorted((t for t in traces if t["method"] == m), key=lambda t: t["seed"])
        B = np.vstack([best_curve(t["events"], cycles) for t in tr])
        ok = ~np.isnan(B).any(axis=0)
        q = np.full((3, len(cycles)), np.nan)
        if ok.any():
            q[:, ok] = np.percentile(B[:, ok], [25, 50, 75], axis=0)
        curves[m] = {"q25": q[0], "median": q[1], "q75": q[2]}
        table[m] = {}
        for b in table_budgets:
            if b > budget:
                continue
            vals = B[:, b]
            used = [max([e["cumulative_cycles"] for e in t["events"] if e["cumulative_cycles"] <= b], default=0)
                    for t in tr]
            table[m][str(b)] = {
                "seeds": len(tr), "seeds_with_result": int(np.sum(~np.isnan(vals))),
                "cycles_used_max": int(max(used)),
                "F_median": float(np.median(vals)) if not np.isnan(vals).any() else None,
                "F_q25": float(np.percentile(vals, 25)) if not np.isnan(vals).any() else None,
                "F_q75": float(np.percentile(vals, 75)) if not np.isnan(vals).any() else None,
                "regret_median": (float(F_star - np.median(vals)) if F_star is not None
                                  and not np.isnan(vals).any() else None),
                "F_per_seed": [None if np.isnan(v) else float(v) for v in vals]}
    winners = {}
    for b in table_budgets:
        cands = {m: table[m][str(b)]["F_median"] for m in methods
                 if str(b) in table[m] and table[m][str(b)]["F_median"] is not None}
        if cands:
            ranked = sorted(cands, key=cands.get, reverse=True)
            winners[str(b)] = {"winner": ranked[0], "F_median": cands[ranked[0]],
                               "runner_up": ranked[1] if len(ranked) > 1 else None,
                               "margin": cands[ranked[0]] - cands[ranked[1]] if len(ranked) > 1 else None}
    return {"cycles": cycles, "curves": curves, "table": table, "winners": winners, "methods": methods,
            "budgets": [b for b in table_budgets if b <= budget]}
