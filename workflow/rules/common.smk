# Shared wildcards and input functions.
from analysis.objective import Objective
from analysis.plan import simulation_ids


wildcard_constraints:
    run="[A-Za-z0-9][A-Za-z0-9_-]*",
    iter="[0-9]+",
    sim="(train|test)[0-9]+|optimum|centre",
    sample="(train|test)[0-9]+",
    which="optimum|centre",


def run_cfg(wildcards):
    return RUNS[wildcards.run]


def objective(wildcards):
    """The run's objective F = dx - lambda t_cycle as a params mapping (analysis.objective.Objective)."""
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


# Shell commands of the simulate rules (simulate.smk).


def _features_cmd(wildcards):
    f = run_cfg(wildcards)["features"]
    return (f"--warmup-cycles {run_cfg(wildcards)['sampling']['warmup_cycles']}"
            f" --cutoff-harmonics {f['cutoff_harmonics']} --filter-order {f['filter_order']}"
            f" --phase {f['phase']} --phaser-order {f['phaser_order']}")


def _simulate_cmd(schedule):
    """Shell command: simulate ``schedule`` (a placeholder such as ``{input.schedule:q}``), then extract features."""
    return (
        "{params.python:q} -m fea simulate --plant {params.plant} --settings {input.settings:q}"
        f" --schedule {schedule} --out {{output.record:q}} --cache {{params.cache:q}}"
        " --provenance {output.note:q} 2> {log.simulate:q}"
        " && {params.python:q} -m analysis features --record {output.record:q} --out {output.features:q}"
        " --sim-id {wildcards.sim} {params.features} 2> {log.features:q}"
    )
