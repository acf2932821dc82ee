"""The sample-efficiency benchmark's smallest case, end to end: 2 seeds of every method on the tiny swimmer, 60 cycles.

The script's own command line (``python -m benchmarks.studies.sample_efficiency``) runs the loop through the
workflow and the four peers through the workflow's simulation job, all through one cache; the table,
figure and ``results.json`` must account for every cycle within the budget.
"""

import json

import numpy as np
import pytest

from benchmarks.studies import sample_efficiency
from analysis.study.traces import METHODS

pytestmark = pytest.mark.workflow

BUDGET = 60


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("se")
    argv = ["--plant", "swimmer", "--seeds", "2", "--budget", str(BUDGET), "--jobs", "2", "--grid-points", "0",
            "--configfile", "config/test.yaml", "--out", str(out)]
    assert sample_efficiency.main(argv) == 0
    return out / "swimmer"


def test_every_method_runs_both_seeds_within_the_budget(study):
    results = json.loads((study / "results.json").read_text())
    assert set(results["per_method"]) == set(METHODS)
    for method, row in results["table"].items():
        cell = row[str(BUDGET)]
        assert cell["seeds"] == cell["seeds_with_result"] == 2, method
        assert all(np.isfinite(cell["F_per_seed"]))
        assert all(c <= BUDGET for c in results["per_method"][method]["cycles_charged"])
    for method in METHODS:
        for seed in (1, 2):
            trace = json.loads((study / method / f"seed{seed}" / "trace.json").read_text())
            assert trace["cycles_charged"] == sum(e["cycles"] for e in trace["events"]) <= BUDGET
    # one cache: bayes_opt's first 5 points are TPE's first 5 start-up trials (the same RandomState)
    assert results["per_method"]["tpe"]["cache_hits"] >= 2 * 5
    table = (study / "table.md").read_text()
    assert all(f"| {BUDGET} | {sample_efficiency.LABELS[m]}" in table for m in METHODS)
    assert (study / "figure.png").stat().st_size > 10_000
