"""The sampling plan of one iteration: which cycles each simulation runs.

Each simulation is a warm-up (``warmup_cycles`` cycles at the box centre,
which bring the body from its as-cured state onto the orbit and are never
fitted) followed by ``cycles`` cycles, each drawn uniformly from the box.
Every simulation draws from its own generator seeded by
``(seed, iteration, role, index)``, so adding test simulations never changes
the training cycles, and the same config always gives the same plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box, sample_cycles
from analysis.cycle.waveforms import WaveformError, build_schedule
from fea.core.atomic import write_json_atomic
from fea.core.errors import ScheduleError
from fea.core.schedule import Schedule

__all__ = ["SimulationPlan", "simulation_ids", "plan_iteration", "write_plan", "schedule_from_samples"]

_ROLES = {"train": 0, "test": 1}


@dataclass(frozen=True)
class SimulationPlan:
    """One planned simulation: its id, role and per-cycle parameters (k, p)."""

    sim_id: str
    role: str
    params: np.ndarray
    warmup_cycles: int
    schedule: Schedule


def simulation_ids(n_train: int, n_test: int) -> list[str]:
    """Ids ``train00, train01, ..., test00, ...`` in plan order."""
    return [f"train{j:02d}" for j in range(n_train)] + [f"test{j:02d}" for j in range(n_test)]


def plan_iteration(box: Box, *, parameterisation: str, seed: int, iteration: int, n_train: int,
                   n_test: int, cycles: int, warmup_cycles: int,
                   initial_temperature_C: float) -> list[SimulationPlan]:
    """Plan the simulations of one iteration (see module docstring)."""
    plans = []
    for sim_id in simulation_ids(n_train, n_test):
        role = sim_id.rstrip("0123456789")
        index = int(sim_id[len(role):])
        rng = np.random.default_rng([int(seed), int(iteration), _ROLES[role], index])
        warm = np.tile(box.centre, (warmup_cycles, 1))
        params = np.vstack([warm, sample_cycles(box, cycles, rng)])
        schedule = build_schedule(params, parameterisation, initial_temperature_C)
        plans.append(SimulationPlan(sim_id, role, params, warmup_cycles, schedule))
    return plans


def write_plan(plans: list[SimulationPlan], box: Box, samples_path: str | Path, *,
               parameterisation: str, initial_temperature_C: float, **meta) -> None:
    """Write ``samples.json`` atomically: the box and every simulation's cycle parameters."""
    doc = {
        **meta,
        "parameterisation": parameterisation,
        "initial_temperature_C": float(initial_temperature_C),
        "param_names": list(box.names),
        "box": box.to_mapping(),
        "simulations": [
            {"id": p.sim_id, "role": p.role, "warmup_cycles": p.warmup_cycles,
             "cycle_params": p.params.tolist()}
            for p in plans
        ],
    }
    write_json_atomic(samples_path, doc, indent=1, sort_keys=False)


def schedule_from_samples(samples: dict, sim_id: str, source: str = "samples.json") -> Schedule:
    """The schedule of simulation ``sim_id`` in a ``samples.json`` document.

    Parameters
    ----------
    samples : dict
        The document :func:`write_plan` writes.
    sim_id : str
        The simulation id, e.g. ``train03``.
    source : str
        Where the document came from (its path), for the messages.

    Raises
    ------
    WaveformError
        On one line naming ``source``: not a samples document (a missing or
        mistyped key), an unknown ``sim_id``, or invalid cycle parameters.
    """
    if not isinstance(samples, dict):
        raise WaveformError(f"{source}: a samples file holds a JSON object, got {type(samples).__name__}")
    missing = [k for k in ("simulations", "parameterisation", "initial_temperature_C") if k not in samples]
    if missing:
        raise WaveformError(f"{source}: not a samples file: key(s) {missing} missing")
    sims = samples["simulations"]
    if not isinstance(sims, list) or not all(isinstance(s, dict) and isinstance(s.get("id"), str) for s in sims):
        raise WaveformError(f"{source}: 'simulations' must be a list of objects with a string 'id'")
    T0 = samples["initial_temperature_C"]
    if isinstance(T0, bool) or not isinstance(T0, (int, float)):
        raise WaveformError(f"{source}: 'initial_temperature_C' = {T0!r:.40} is not a number")
    for sim in sims:
        if sim["id"] == sim_id:
            params = sim.get("cycle_params")
            if not isinstance(params, list) or not params or not all(
                    isinstance(row, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                  for v in row) for row in params):
                raise WaveformError(f"{source}: simulation {sim_id!r}: 'cycle_params' must be a non-empty list "
                                    f"of rows of numbers")
            try:
                return build_schedule(params, samples["parameterisation"], float(T0))
            except (WaveformError, ScheduleError) as exc:
                raise WaveformError(f"{source}: simulation {sim_id!r}: {exc}") from None
    known = [s["id"] for s in sims]
    shown = known if len(known) <= 20 else known[:20] + [f"... ({len(known)} in all)"]
    raise WaveformError(f"{source}: simulation {sim_id!r} is not in the samples; known ids are {shown}")
