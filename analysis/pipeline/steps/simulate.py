"""The simulate rules' steps: plant settings, a simulation's schedule, the simulation job and its features."""

from __future__ import annotations

import logging
from pathlib import Path

import yaml

from analysis.cycle.plan import schedule_from_samples
from analysis.features.extract import extract_features, write_features
from analysis.pipeline.layout import RunLayout, feature_options, is_periodic, limit_options
from fea.core.atomic import read_json, write_json_atomic, write_text_atomic
from fea.core.record import read_record

__all__ = ["write_plant_settings", "write_sim_schedule", "write_record_features", "simulation_job", "simulate_in_layout"]

log = logging.getLogger(__name__)


def write_plant_settings(settings: dict, out: str | Path) -> None:
    """Write a run's plant settings as the YAML file the simulator CLI reads."""
    write_text_atomic(out, yaml.safe_dump(dict(settings), sort_keys=True))


def write_sim_schedule(samples_path: str | Path, sim_id: str, out: str | Path) -> None:
    """Write the ``W.json`` schedule of one planned simulation."""
    schedule = schedule_from_samples(read_json(samples_path, "samples file"), sim_id, source=str(samples_path))
    write_json_atomic(out, schedule.to_json_dict(), indent=None, sort_keys=False)


def write_record_features(record_path: str | Path, out: str | Path, sim_id: str, warmup_cycles: int,
                          **options):
    """Extract the features of one record (``options``: see :func:`extract_features`), write and return them."""
    features = extract_features(read_record(record_path), sim_id=sim_id, warmup_cycles=warmup_cycles, **options)
    write_features(out, features)
    return features


def simulation_job(schedule: str | Path, *, plant: str, settings: str | Path, cache: str | Path, record: str | Path,
                   note: str | Path, features: str | Path, sim_id: str, warmup_cycles: int,
                   samples: str | Path | None = None, max_dofs: int | None = None,
                   max_memory_gib: float | None = None, **options) -> int:
    """One simulation job in one process: (the schedule,) the simulation, the features.

    The three steps of the simulate rules, which would otherwise start three
    Python processes (most of a cached rerun's time): with ``samples``, write
    ``schedule`` for ``sim_id`` from ``samples.json``; then run ``python -m fea
    simulate`` in this process (:func:`fea.cli.main`: the same checks, cache,
    provenance note and exit codes); then extract and write the features.
    ``max_dofs`` and ``max_memory_gib`` are passed as ``--max-dofs`` and
    ``--max-memory-gib`` (the run's ``limits:``; None: the simulator's defaults).

    Returns
    -------
    int
        0, or the simulator's exit code (1: solver failure, 2: bad input), in which case no features are written.
    """
    from fea.cli import main as fea_main  # deferred: fea.cli and the plant registry, ~0.05 s (design.md, sec. 10)

    if samples is not None:
        write_sim_schedule(samples, sim_id, schedule)
    limits = [] if max_dofs is None else ["--max-dofs", str(max_dofs)]
    limits += [] if max_memory_gib is None else ["--max-memory-gib", repr(float(max_memory_gib))]
    code = fea_main(["simulate", "--plant", plant, "--settings", str(settings), "--schedule", str(schedule),
                     "--out", str(record), "--cache", str(cache), "--provenance", str(note), *limits])
    if code != 0:
        return code
    result = write_record_features(record, features, sim_id, warmup_cycles, **options)
    log.info("%s: displacement per cycle (%% body length): %s", record, " ".join(f"{v:.4f}" for v in result.dx_percent))
    return 0


def simulate_in_layout(run: dict, layout: RunLayout, k: int, sim: str) -> int:
    """Run :func:`simulation_job` for simulation ``sim`` of iteration ``k`` with the run's options and paths.

    A sampled simulation (``train*``, ``test*``) writes its schedule from the iteration's ``samples.json``;
    a verification run (``optimum``, ``centre``) reads the schedule already written.

    Returns
    -------
    int
        0, or the simulator's exit code.
    """
    sampled = not is_periodic(sim)
    for path in (layout.schedule(k, sim), layout.record(k, sim), layout.features(k, sim)):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    return simulation_job(layout.schedule(k, sim), plant=run["plant"], settings=layout.plant_settings,
                          cache=run["cache_dir"], record=layout.record(k, sim), note=layout.note(k, sim),
                          features=layout.features(k, sim), sim_id=sim,
                          samples=layout.samples(k) if sampled else None, **limit_options(run), **feature_options(run))
