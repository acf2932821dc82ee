"""The box rule's step: iteration k's search box (the initial box, or the previous one shrunk)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import shrink_box
from analysis.pipeline.config import full_box, initial_box
from analysis.pipeline.steps.acquire import verified_points
from fea.core.atomic import read_json

__all__ = ["write_iteration_box"]

log = logging.getLogger(__name__)


def write_iteration_box(waveform: dict, iteration: int, out: str | Path, previous_box: str | None = None,
                        previous_optimum: str | None = None, shrink_factor: float | None = None,
                        previous_verified: list[str] = (), objective: dict | None = None) -> None:
    """Write ``box.json``: at iteration 0 the configured initial box, later the previous box shrunk around its
    optimum or, given ``previous_verified`` (the features of every earlier verification run) and the run's
    ``objective`` mapping, around the best verified cycle (the incumbent)."""
    if iteration == 0:
        box = initial_box(waveform)
    else:
        if previous_box is None or previous_optimum is None or shrink_factor is None:
            raise ValueError(f"iteration {iteration} needs the previous box, optimum and the shrink factor")

        old = Box.from_json(previous_box)
        x = np.array(read_json(previous_optimum)["x"])
        if previous_verified:
            params, F = verified_points(list(previous_verified), Objective.from_mapping(objective))
            x = params[int(np.argmax(F))]
            log.info("iteration %d box: centred on the incumbent %s (verified F %.4f, the best of %d)", iteration,
                     np.round(x, 4).tolist(), F.max(), len(F))
        box = shrink_box(old, x, shrink_factor, full_box(waveform))
    box.to_json(out)
    log.info("iteration %d box %s", iteration, box.to_mapping())
