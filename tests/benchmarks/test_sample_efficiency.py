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
            "--configfile", "config/test.yaml", "--out", str(out), "--method-seeds", "random=1"]
    assert sample_efficiency.main(argv) == 0
    return out / "swimmer"


def test_every_method_runs_its_seeds_within_the_budget(study):
    results = json.loads((study / "results.json").read_text())
    assert set(results["per_method"]) == set(METHODS)
    seeds = {m: 1 if m == "random" else 2 for m in METHODS}  # --method-seeds random=1
    assert results["seeds_per_method"] == {m: list(range(1, seeds[m] + 1)) for m in METHODS}
    for method, row in results["table"].items():
        cell = row[str(BUDGET)]
        assert cell["seeds"] == cell["seeds_with_result"] == seeds[method], method
        assert all(np.isfinite(cell["F_per_seed"]))
        assert all(c <= BUDGET for c in results["per_method"][method]["cycles_charged"])
    assert not (study / "random" / "seed2").exists()
    for method in METHODS:
        for seed in range(1, seeds[method] + 1):
            trace = json.loads((study / method / f"seed{seed}" / "trace.json").read_text())
            assert trace["cycles_charged"] == sum(e["cycles"] for e in trace["events"]) <= BUDGET
    # one cache: bayes_opt's first 5 points are TPE's first 5 start-up trials (the same RandomState)
    assert results["per_method"]["tpe"]["cache_hits"] >= 2 * 5
    table = (study / "table.md").read_text()
    assert all(f"| {BUDGET} | {sample_efficiency.LABELS[m]}" in table for m in METHODS)
    assert (study / "figure.png").stat().st_size > 10_000


def test_a_bad_method_seeds_item_is_named(tmp_path):
    with pytest.raises(SystemExit, match=r"--method-seeds 'tpe=x': expected METHOD=N with METHOD one of"):
        sample_efficiency.main(["--plant", "swimmer", "--grid-points", "0", "--configfile", "config/test.yaml",
                                "--out", str(tmp_path), "--method-seeds", "tpe=x"])
