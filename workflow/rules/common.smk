# Shared wildcards and input functions, and the console's lines for a failed job.
import logging
from pathlib import Path

from analysis.optimise.objective import Objective
from analysis.cycle.plan import simulation_ids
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


# Gamma-gated sampling decides the number of training simulations while the iteration runs, which
# these rules (a fixed set of simulations per iteration) cannot express; such runs go through
# `python -m analysis gated-loop` (README, "Gamma-gated sampling"). Stop here, before any job.
_GATED = sorted(name for name, cfg in RUNS.items() if cfg["sampling"]["stop_at_gamma"] is not None)
if _GATED:
    sys.exit(f"config error: sampling.stop_at_gamma is set in run(s) {_GATED}; the Snakemake rules sample a fixed "
             f"plan. Run a gated run with: python -m analysis gated-loop config/config.yaml <your configfiles> "
             f"--run <name> --out results/<name> (or set sampling.stop_at_gamma: null)")


wildcard_constraints:
    run="[A-Za-z0-9][A-Za-z0-9_-]*",
    iter="[0-9]+",
    sim="(train|test)[0-9]+|optimum|centre",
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


def previous_iteration(wildcards):
    """Inputs of iteration k's box: iteration k - 1's box and optimum (none for k = 0)."""
    k = int(wildcards.iter)
    if k == 0:
        return {}
    prev = f"results/{wildcards.run}/iter{k - 1}"
    return {"box": f"{prev}/box.json", "optimum": f"{prev}/optimum.json"}


def verification_sims(run, k):
    """Verification simulations of iteration k: its optimum, and at k = 0 also the box centre."""
    return ["optimum", "centre"] if k == 0 else ["optimum"]


def sims(run):
    s = RUNS[run]["sampling"]
    return simulation_ids(s["train_simulations"], s["test_simulations"])


def iteration_files(pattern, verification=False):
    """Input function: ``pattern`` filled for every iteration and simulation of the run."""

    def files(wildcards):
        return [
            pattern.format(run=wildcards.run, iter=k, sim=sim)
            for k in iterations(wildcards.run)
            for sim in sims(wildcards.run) + (verification_sims(wildcards.run, k) if verification else [])
        ]

    return files


def per_iteration(pattern):
    """Input function: ``pattern`` (with {run} and {iter}) for every iteration of the run."""

    def files(wildcards):
        return [pattern.format(run=wildcards.run, iter=k) for k in iterations(wildcards.run)]

    return files


def sim_files(wildcards, role, pattern):
    """``pattern`` for the simulations of one role (train or test) of an iteration."""
    return [
        pattern.format(run=wildcards.run, iter=wildcards.iter, sim=sim)
        for sim in sims(wildcards.run)
        if sim.startswith(role)
    ]


def training_files(pattern):
    """Input function: ``pattern`` for the simulations the iteration's model is fitted on: its own training
    simulations, or with ``model.pool_iterations`` those of iterations 0, 1, ..., k in that order."""

    def files(wildcards):
        k = int(wildcards.iter)
        pooled = run_cfg(wildcards)["model"]["pool_iterations"]
        return [
            pattern.format(run=wildcards.run, iter=j, sim=sim)
            for j in (range(k + 1) if pooled else [k])
            for sim in sims(wildcards.run)
            if sim.startswith("train")
        ]

    return files


# Shell commands of the simulate rules (simulate.smk).


def _features_cmd(wildcards):
    f = run_cfg(wildcards)["features"]
    return (f"--warmup-cycles {run_cfg(wildcards)['sampling']['warmup_cycles']}"
            f" --cutoff-harmonics {f['cutoff_harmonics']} --filter-order {f['filter_order']}"
            f" --phase {f['phase']} --phaser-order {f['phaser_order']}")


def _limits_cmd(wildcards):
    """The run's resource limits (its ``limits:`` section) as ``python -m fea simulate`` options."""
    limits = run_cfg(wildcards)["limits"]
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
