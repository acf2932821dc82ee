# Shared wildcards and input functions, and the console's lines for a failed job.
import logging
import re
from pathlib import Path

from analysis.optimise.objective import Objective
from analysis.pipeline.layout import (RunLayout, acquisition_sims, batch_start, checked_sims, feature_options,
                                      is_adaptive,
                                      limit_options, report_front, sampled_sims, sweep_summary, test_sims,
                                      trained_sims, training_sims, verification_sims)
from snakemake_interface_logger_plugins.common import LogEvent
from snakemake.settings.enums import Quietness


class JobErrorLines(logging.Handler):
    """Print a failed job's rule name, output and logs (the profile's quiet setting hides Snakemake's block).

    The default profile's ``quiet: rules`` filters Snakemake's job-error records
    out together with the per-job blocks. This handler, on Snakemake's logger,
    prints for each failed job the rule, its job id, its first output, its log
    files and the last ``tail`` lines of each non-empty log.
    """

    def __init__(self, tail=3):
        super().__init__(level=logging.ERROR)
        self.tail = tail

    def emit(self, record):
        if getattr(record, "event", None) != LogEvent.JOB_ERROR:
            return
        try:
            head = f"Error in rule {record.rule_name}"  # apart, or snakemake --lint takes the line for a rule
            lines = [f"{head} (jobid {record.jobid}): {(record.output or ['no output'])[0]}"]
            if record.log:
                lines.append(f"    log: {', '.join(record.log)}")
            for path in record.log:
                text = Path(path).read_text(errors="replace").splitlines() if Path(path).is_file() else []
                if text:
                    lines.append(f"    {path}, last lines:")
                    lines.extend(f"        {line}" for line in text[-self.tail:])
            sys.stderr.write("\n".join(lines) + "\n")
        except Exception:  # a console helper must never end the run
            self.handleError(record)


def report_failed_jobs(workflow):
    """Add :class:`JobErrorLines` to Snakemake's logger if the run hides its job-error blocks (``quiet: rules``)."""
    quiet = getattr(getattr(workflow, "output_settings", None), "quiet", None) or set()  # absent: add nothing
    if Quietness.RULES in quiet or Quietness.ALL in quiet:
        logging.getLogger("snakemake.logging").addHandler(JobErrorLines())


report_failed_jobs(workflow)


# Every path comes from the run layout (analysis/pipeline/layout.py); L gives the patterns.
L = RunLayout()

# Runs with model.estimator: rls carry one adaptive model across iterations, and their training
# simulations are streamed (and, with sampling.stop_at_gamma, gated) by the checkpoint fit_adaptive.
ADAPTIVE = sorted(name for name, cfg in RUNS.items() if is_adaptive(cfg))
BATCH = sorted(name for name in RUNS if name not in ADAPTIVE)


wildcard_constraints:
    run="[A-Za-z0-9][A-Za-z0-9_-]*",
    iter="[0-9]+",
    sim="(train|test)[0-9]+|optimum|centre|acq[0-9]+",
    sample="(train|test)[0-9]+",
    which="optimum|centre",


def run_cfg(wildcards):
    return RUNS[wildcards.run]


def objective(wildcards):
    """The run's objective F = dx - lambda t_cycle as a params mapping (analysis.optimise.objective.Objective)."""
    return Objective.from_config(run_cfg(wildcards)).to_mapping()


def iterations(run):
    """Iterations of a run: 0, 1, ..., optimisation.iterations - 1."""
    return list(range(RUNS[run]["optimisation"]["iterations"]))


def one_of(names):
    """A wildcard constraint matching exactly the given run names (none: a pattern that matches nothing)."""
    return "|".join(re.escape(n) for n in names) or "(?!)"


def layout(run):
    return RunLayout.of(run)


def previous_iteration(wildcards):
    """Inputs of iteration k's box: iteration k - 1's box and optimum (none for k = 0), and with
    ``optimisation.box_centre: incumbent`` the features of every verification run of iterations 0..k-1."""
    k = int(wildcards.iter)
    if k == 0:
        return {}
    lay = layout(wildcards.run)
    out = {"box": lay.box(k - 1), "optimum": lay.optimum(k - 1)}
    if run_cfg(wildcards)["optimisation"]["box_centre"] == "incumbent":
        out["verified"] = [lay.features(j, sim) for j in range(k) for sim in checked_sims(run_cfg(wildcards), j)]
    return out


def verified_before(wildcards):
    """Features of every verification run before the batch of acquisition ``acqJ`` of iteration k: those of
    iterations 0..k-1, iteration k's optimum (and centre) and its acquisitions before the batch."""
    k, j, lay, cfg = int(wildcards.iter), int(wildcards.sim[3:]), layout(wildcards.run), run_cfg(wildcards)
    sims = [(i, sim) for i in range(k) for sim in checked_sims(cfg, i)]
    sims += [(k, sim) for sim in verification_sims(k) + acquisition_sims(cfg)[:batch_start(cfg, j)]]
    return [lay.features(i, sim) for i, sim in sims]


def sampled_before(wildcards):
    """With ``optimisation.acquisition_sampled_cycles``: features of every sampled (training and test) simulation
    of iterations 0..k, whose cycles join acquisition ``acqJ``'s process as a noisy second source; else none."""
    if not run_cfg(wildcards)["optimisation"]["acquisition_sampled_cycles"]:
        return []
    lay = layout(wildcards.run)
    return [lay.features(i, sim) for i in range(int(wildcards.iter) + 1) for sim in simulated(wildcards.run, i)]


def pending_before(wildcards):
    """Proposals of acquisition ``acqJ``'s batch before it (not simulated yet: their believed F stands in)."""
    k, j, lay, cfg = int(wildcards.iter), int(wildcards.sim[3:]), layout(wildcards.run), run_cfg(wildcards)
    return [lay.acquisition(k, sim) for sim in acquisition_sims(cfg)[batch_start(cfg, j):j]]


def trained(run, k):
    """The training simulations iteration k simulated: the plan, or (adaptive runs) those in its gate.json,
    known once its checkpoint fit_adaptive has run."""
    if run in ADAPTIVE:
        checkpoints.fit_adaptive.get(run=run, iter=str(k))
    return trained_sims(RUNS[run], layout(run), k)


def simulated(run, k, verification=False):
    """Simulations of iteration k: the training ones it simulated, the test ones (and its verification runs and
    acquisitions)."""
    return (trained(run, k) + test_sims(RUNS[run]["sampling"])
            + (checked_sims(RUNS[run], k) if verification else []))


def iteration_files(method, verification=False):
    """Input function: ``L.<method>(k, sim)`` for every iteration and simulation of the run."""

    def files(wildcards):
        lay = layout(wildcards.run)
        return [getattr(lay, method)(k, sim) for k in iterations(wildcards.run)
                for sim in simulated(wildcards.run, k, verification)]

    return files


def per_iteration(method):
    """Input function: ``L.<method>(k)`` for every iteration of the run."""

    def files(wildcards):
        return [getattr(layout(wildcards.run), method)(k) for k in iterations(wildcards.run)]

    return files


def test_features(wildcards):
    """The iteration's test features."""
    lay = layout(wildcards.run)
    return [lay.features(wildcards.iter, sim) for sim in test_sims(run_cfg(wildcards)["sampling"])]


def trained_features(wildcards):
    """The features of the training simulations iteration k simulated."""
    lay, k = layout(wildcards.run), int(wildcards.iter)
    return [lay.features(k, sim) for sim in trained(wildcards.run, k)]


def training_files(wildcards):
    """Training features the batch fit of iteration k takes: its own, or with ``model.pool_iterations`` those
    of iterations 0, 1, ..., k in that order."""
    k, lay = int(wildcards.iter), layout(wildcards.run)
    pooled = run_cfg(wildcards)["model"]["pool_iterations"]
    return [lay.features(j, sim) for j in (range(k + 1) if pooled else [k])
            for sim in training_sims(run_cfg(wildcards)["sampling"])]


# Shell commands of the simulate rules (simulate.smk).


def _features_cmd(wildcards):
    o = feature_options(run_cfg(wildcards))
    return (f"--warmup-cycles {o['warmup_cycles']} --cutoff-harmonics {o['cutoff_harmonics']}"
            f" --filter-order {o['filter_order']} --phase {o['phase']} --phaser-order {o['phaser_order']}")


def _limits_cmd(wildcards):
    """The run's resource limits (its ``limits:`` section) as ``python -m fea simulate`` options."""
    limits = limit_options(run_cfg(wildcards))
    return f"--max-dofs {limits['max_dofs']} --max-memory-gib {limits['max_memory_gib']!r}"


def _simulate_cmd(schedule, samples=""):
    """Shell command of one simulation job, in one process (``python -m analysis simulation-job``): write
    ``schedule`` from ``samples`` if given (placeholders such as ``{output.schedule:q}``), run ``python -m fea
    simulate`` on it through the cache (with the run's resource limits, ``params.limits``), extract the features."""
    return (
        "{params.python:q} -m analysis simulation-job"
        + (f" --samples {samples}" if samples else "")
        + f" --schedule {schedule} --sim-id {{wildcards.sim}} --plant {{params.plant}} --settings {{input.settings:q}}"
        " --cache {params.cache:q} --record {output.record:q} --provenance {output.note:q}"
        " --features {output.features:q} {params.features} {params.limits} 2> {log:q}"
    )


# The fine check (fine_check.smk).
def fine_levels(run):
    """The fine check's levels, 1-based: [1, 2] for two levels ([] when the run has no check)."""
    return list(range(1, len(RUNS[run]["fine_check"]["levels"]) + 1))


def fine_check_input(wildcards):
    """The summary's input: the fine check's result when the run has one."""
    return [layout(wildcards.run).fine_check] if fine_levels(wildcards.run) else []


def fine_features(which):
    """Input function: the fine simulations' features of ``which`` (final or centre), level by level."""
    return lambda w: [layout(w.run).fine_file("features", f"{which}_L{n}") for n in fine_levels(w.run)]
