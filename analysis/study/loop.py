"""The model-based loop in a study: the workflow itself (Snakemake) on a budget, charged from its results.

The loop runs as a user runs it: a copy of this checkout's workflow in the task's folder, the study's
config on top of ``config/config.yaml``, ``snakemake --workflow-profile workflow/profiles/default``, with
as many iterations as the budget pays for in full. Its cost is then read from the results layout
(:mod:`analysis.pipeline.layout`): per iteration the training simulations it simulated (an adaptive
run's gate may stop early), the test simulations and the verification runs.
"""

from __future__ import annotations

import copy
import logging
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from analysis.cycle.box import Box
from analysis.pipeline.layout import (RunLayout, acquisition_sims, checked_sims, is_adaptive, sampled_sims,
                                      simulation_cycles, test_sims, trained_sims)
from analysis.pipeline.workdir import copy_workflow
from analysis.study.bench import Bench, BudgetExhausted
from analysis.study.evaluator import progress
from analysis.report.results import Verification
from fea.core.atomic import write_text_atomic

__all__ = ["LoopFailed", "loop_cost", "loop_events", "run_loop"]

log = logging.getLogger(__name__)

#: the workflow's own progress lines (one per iteration and one per acquisition), and Snakemake's
#: ("12 of 57 steps (21%) done") under a profile that shows them
STEPS_DONE = re.compile(r"^run \S+ iteration \d+|\d+ of \d+ steps \(\d+%\) done")


class LoopFailed(RuntimeError):
    """The workflow's run of the loop failed; the message ends with the last lines of its log."""


def loop_cost(run: dict) -> list[int]:
    """Cycles the loop simulates in each iteration with its whole sampling plan (an adaptive run's gate
    may simulate fewer training simulations).

    Parameters
    ----------
    run : dict
        A resolved run config.

    Returns
    -------
    list of int
        One entry per configured iteration: the sampled simulations, then the verification runs and the
        acquisitions.
    """
    sampled = sum(simulation_cycles(run, sim) for sim in sampled_sims(run["sampling"]))
    return [sampled + sum(simulation_cycles(run, sim) for sim in checked_sims(run, k))
            for k in range(run["optimisation"]["iterations"])]


def loop_events(run: dict, layout: RunLayout, iterations: int, relative_to: Path) -> list[dict]:
    """The simulations of a finished loop, iteration by iteration: training, test, verification.

    Parameters
    ----------
    run : dict
        The resolved run config.
    layout : RunLayout
        The run's results layout.
    iterations : int
        How many iterations ran.
    relative_to : Path
        The folder that ``record`` paths are relative to.

    Returns
    -------
    list of dict
        One event per simulation: ``sim`` (``iter<k>/<id>``), ``kind`` (train, test or verify), ``record``,
        ``cycles`` (warm-ups included), ``cumulative_cycles``, ``F`` (the verified F of a verification run,
        else None) and, for verification runs, ``params`` (in the box's order).
    """
    events, spent = [], 0
    for k in range(iterations):
        doc = Verification.read(layout.verify(k))
        box = Box.from_json(layout.box(k))
        sims = ([(s, "train") for s in trained_sims(run, layout, k)] + [(s, "test") for s in test_sims(run["sampling"])]
                + [(s, "verify") for s in checked_sims(run, k)])
        for sim, kind in sims:
            cycles = simulation_cycles(run, sim)
            spent += cycles
            event = {"sim": f"iter{k}/{sim}", "kind": kind,
                     "record": Path(layout.record(k, sim)).relative_to(relative_to).as_posix(),
                     "cycles": cycles, "cumulative_cycles": spent, "F": None}
            if kind == "verify" and sim.startswith("acq"):
                acquired = doc.acquisitions[acquisition_sims(run).index(sim)]
                event["F"] = acquired.F_verified
                event["params"] = [acquired.params[n] for n in box.names]
            elif kind == "verify":
                event["F"] = getattr(doc, sim).F_verified
                event["params"] = ([doc.optimum.params[n] for n in box.names] if sim == "optimum"
                                   else box.centre.tolist())
            events.append(event)
    return events


def run_loop(bench: Bench, seed: int, budget: int, folder: Path, label: str = "loop") -> list[dict]:
    """Run the loop with ``seed`` in ``folder`` through the workflow, as many iterations as ``budget`` pays for.

    Parameters
    ----------
    bench : Bench
    seed : int
        The run seed (the sampling plan's and the optimiser's).
    budget : int
        Cycles the loop may simulate.
    folder : Path
        The workflow's working folder (its ``results/main/`` holds the loop's layout). A folder left
        by a killed run resumes: Snakemake reruns only the unfinished jobs.
    label : str
        The task's name in progress lines (one per finished workflow job).

    Returns
    -------
    list of dict
        :func:`loop_events`, with ``record`` relative to ``folder``.

    Raises
    ------
    BudgetExhausted
        If the budget does not pay for iteration 0.
    LoopFailed
        If Snakemake fails.
    """
    folder = Path(folder).resolve()
    run = copy.deepcopy(bench.run)
    run["seed"] = int(seed)
    costs = np.cumsum(loop_cost(run))
    iterations = int(np.sum(costs <= budget))
    if iterations == 0:
        raise BudgetExhausted(f"the loop's iteration 0 costs {costs[0]} cycles; the budget is {budget}")
    if iterations < run["optimisation"]["iterations"]:
        log.info("loop seed %d: the budget %d pays for %d of %d iterations", seed, budget, iterations,
                 run["optimisation"]["iterations"])
    if is_adaptive(run) and run["sampling"]["stop_at_gamma"] is not None:
        log.info("loop seed %d: adaptive and gated; the budget is reckoned from the whole plan", seed)
    config = copy.deepcopy(bench.config)
    config["seed"] = int(seed)
    config.setdefault("optimisation", {})["iterations"] = iterations
    folder.mkdir(parents=True, exist_ok=True)
    copy_workflow(folder)
    write_text_atomic(folder / "study.yaml", yaml.safe_dump(config, sort_keys=True))
    layout = RunLayout.of("main", results=folder / "results", logs=folder / "logs")
    target = RunLayout.of("main").verify(iterations - 1)
    cmd = [sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default", "--configfile",
           "study.yaml", "--cores", "1", "--rerun-incomplete", target]
    lines = []
    with subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          errors="replace") as proc:
        for line in proc.stdout:
            lines.append(line)
            if STEPS_DONE.search(line):
                progress.info("%s: %s", label, line.strip())
    write_text_atomic(folder / "snakemake.log", "".join(lines))
    code = proc.returncode
    if code != 0:
        tail = "".join(lines[-15:])
        raise LoopFailed(f"snakemake exited with {code} in {folder}; the last lines of snakemake.log:\n{tail}")
    return loop_events(run, layout, iterations, folder)
