"""The sample rule's step: the iteration's planned simulations and their seeded cycles."""

from __future__ import annotations

import logging
from pathlib import Path

from analysis.cycle.box import Box
from analysis.cycle.plan import plan_iteration, write_plan

__all__ = ["write_samples"]

log = logging.getLogger(__name__)


def write_samples(box_path: str | Path, out: str | Path, *, seed: int, sampling: dict, waveform: dict,
                  iteration: int, run: str) -> None:
    """Plan the iteration's simulations and write ``samples.json``."""
    box = Box.from_json(box_path)
    plans = plan_iteration(
        box, parameterisation=waveform["parameterisation"], seed=seed, iteration=iteration,
        n_train=sampling["train_simulations"], n_test=sampling["test_simulations"],
        cycles=sampling["cycles_per_simulation"], warmup_cycles=sampling["warmup_cycles"],
        initial_temperature_C=waveform["initial_temperature_C"],
    )
    write_plan(plans, box, out, parameterisation=waveform["parameterisation"],
               initial_temperature_C=waveform["initial_temperature_C"], run=run, iteration=iteration,
               seed=seed)
    log.info("run %s iteration %d: planned %d simulations", run, iteration, len(plans))
