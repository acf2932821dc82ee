# Shared wildcards and input functions.
from analysis.plan import simulation_ids


wildcard_constraints:
    run="[A-Za-z0-9][A-Za-z0-9_-]*",
    iter="[0-9]+",
    sim="(train|test)[0-9]+",


def run_cfg(wildcards):
    return RUNS[wildcards.run]


def iterations(run):
    """Iterations of a run; the optimisation loop extends this list."""
    return [0]


def sims(run):
    s = RUNS[run]["sampling"]
    return simulation_ids(s["train_simulations"], s["test_simulations"])


def iteration_files(pattern):
    """Input function: ``pattern`` filled for every iteration and simulation of the run."""

    def files(wildcards):
        return [
            pattern.format(run=wildcards.run, iter=k, sim=sim)
            for k in iterations(wildcards.run)
            for sim in sims(wildcards.run)
        ]

    return files


def sim_files(wildcards, role, pattern):
    """``pattern`` for the simulations of one role (train or test) of an iteration."""
    return [
        pattern.format(run=wildcards.run, iter=wildcards.iter, sim=sim)
        for sim in sims(wildcards.run)
        if sim.startswith(role)
    ]
