"""A cycle's ``F`` by the workflow's periodic verification, charged to a budget of simulated cycles."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import logging

from analysis.cycle.waveforms import build_schedule
from analysis.features.extract import extract_features, read_features
from analysis.pipeline.layout import feature_options, limit_options
from analysis.pipeline.steps.simulate import simulation_job
from analysis.pipeline.steps.verify import verified_objective, write_cycle_schedule
from analysis.study.bench import Bench, BudgetExhausted
from fea.cache import simulate_cached
from fea.core.atomic import read_json, write_json_atomic
from fea.core.record import read_record

__all__ = ["JOURNAL", "PeriodicEvaluator", "periodic_F", "progress", "record_cycles", "to_box"]

#: the per-evaluation journal of an unfinished task, in its folder
JOURNAL = "journal.json"

progress = logging.getLogger("analysis.study.progress")
"""One line per evaluation (the study's console shows it; the task's log file too)."""


def record_cycles(path: str | Path) -> int:
    """Cycles simulated in the record at ``path`` (the length of its ``cycle_start_s``)."""
    return int(read_record(path).cycle_start_s.shape[0])


def to_box(bench: Bench, u) -> np.ndarray:
    """Unit-cube coordinates ``u`` (clipped to [0, 1]) as cycle parameters in the full box, shape ``(p,)``."""
    box = bench.box
    return box.low + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * box.width


class PeriodicEvaluator:
    """``F`` of a cycle by the workflow's periodic verification, charged to a budget of cycles.

    Each call writes ``evals/eval{i}.json`` (the candidate, ``x`` in the box's units), its periodic
    schedule (:func:`analysis.pipeline.steps.verify.write_periodic_schedule`), runs the workflow's
    simulation job on it (through the shared cache, with the run's feature options and limits), scores
    it with the verification's function and appends an event to :attr:`events`.

    Parameters
    ----------
    bench : Bench
    folder : Path
        The task's folder.
    budget : int
        Cycles this method may simulate.
    label : str
        The task's name in progress lines (``method seed k``).

    Notes
    -----
    Resumable: after each evaluation the events so far are written to ``<folder>/journal.json`` with
    the measurement's key (:meth:`analysis.study.bench.Bench.measure_key`). A new evaluator on the same folder and key replays them: while the optimiser asks
    for the journal's points in the journal's order (a seeded optimiser does), each is answered from the
    journal without a simulation; at the first other point the rest of the journal is dropped.
    """

    def __init__(self, bench: Bench, folder: Path, budget: int, label: str = ""):
        self.bench, self.folder, self.budget, self.label = bench, Path(folder), int(budget), label
        self.events: list[dict] = []
        self.spent = 0
        self.replayed = 0
        self._journal = self._read_journal()

    def _read_journal(self) -> list[dict]:
        path = self.folder / JOURNAL
        if not path.exists():
            return []
        doc = read_json(path)
        if doc.get("key") != self.bench.measure_key() or doc.get("budget") != self.budget:
            return []
        return list(doc["events"])

    def _write_journal(self) -> None:
        write_json_atomic(self.folder / JOURNAL, {"key": self.bench.measure_key(), "budget": self.budget,
                                                  "events": self.events})

    def _replay(self, params: np.ndarray) -> dict | None:
        """The journal's event for this evaluation, if it asked for the same point (else drop the rest)."""
        i = len(self.events)
        if i >= len(self._journal):
            return None
        event = self._journal[i]
        if np.array_equal(np.asarray(event["params"]), params):
            return event
        progress.warning("%s: evaluation %d asks for %s, not the journal's %s; simulating from here", self.label,
                         i, params.tolist(), event["params"])
        self._journal = self._journal[:i]
        return None

    @property
    def affordable(self) -> int:
        """How many more evaluations the remaining budget pays for."""
        return (self.budget - self.spent) // self.bench.eval_cycles

    def __call__(self, params: np.ndarray) -> float:
        b = self.bench
        cost = b.eval_cycles
        if self.spent + cost > self.budget:
            raise BudgetExhausted(f"evaluation {len(self.events)} needs {cost} cycles; {self.budget - self.spent} "
                                  f"of {self.budget} are left")
        params = np.clip(np.asarray(params, dtype=float), b.box.low, b.box.high)
        event = self._replay(params)
        if event is not None:
            self.replayed += 1
            return self._record(event, "replayed")
        sim = f"eval{len(self.events):04d}"
        candidate = self.folder / "evals" / f"{sim}.json"
        write_json_atomic(candidate, {"x": params.tolist(), "params": dict(zip(b.box.names, params.tolist()))})
        paths = {name: self.folder / name / f"{sim}{ext}" for name, ext in
                 (("schedules", ".json"), ("records", ".h5"), ("features", ".h5"))}
        for p in paths.values():
            p.parent.mkdir(parents=True, exist_ok=True)
        write_cycle_schedule(params, b.run["waveform"], b.eval_cycles, paths["schedules"])
        code = simulation_job(paths["schedules"], plant=b.plant, settings=b.settings_path, cache=b.cache,
                              record=paths["records"], note=self.folder / "records" / f"{sim}.json",
                              features=paths["features"], sim_id=sim, **limit_options(b.run),
                              **feature_options(b.run))
        if code != 0:
            raise RuntimeError(f"the simulation job of {candidate} failed with exit code {code}")
        F = verified_objective(read_features(paths["features"]), b.objective).F_verified
        event = {"sim": sim, "kind": "verify", "record": f"records/{sim}.h5", "cycles": cost,
                 "cumulative_cycles": self.spent + cost, "F": F, "params": params.tolist()}
        F = self._record(event, "simulated")
        self._write_journal()
        return F

    def _record(self, event: dict, how: str) -> float:
        self.spent += event["cycles"]
        self.events.append(event)
        best = max(e["F"] for e in self.events)
        progress.info("%s: evaluation %d %s, %d/%d cycles, F %.4f, best %.4f", self.label, len(self.events), how,
                      self.spent, self.budget, event["F"], best)
        return event["F"]


def periodic_F(bench: Bench, params: np.ndarray) -> float:
    """The verified ``F`` of ``params`` in memory (no files, no cache): the true-optimum search's objective.

    The same schedule as :func:`analysis.pipeline.steps.verify.write_cycle_schedule`, the same simulator,
    features and score as :class:`PeriodicEvaluator` (a test checks that both give the same value).
    """
    b = bench
    schedule = build_schedule(np.tile(np.asarray(params, dtype=float), (b.eval_cycles, 1)),
                              b.run["waveform"]["parameterisation"], b.run["waveform"]["initial_temperature_C"])
    record, _ = simulate_cached(b.plant, b.run[b.plant], schedule, None)
    features = extract_features(record, **feature_options(b.run))
    return verified_objective(features, b.objective).F_verified
