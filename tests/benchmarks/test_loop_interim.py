"""benchmarks.tools.loop_interim: an unfinished loop's curve is the finished trace's, run for run."""

from pathlib import Path

import pytest

from analysis.study.bench import load_bench
from analysis.study.traces import run_method
from benchmarks.tools.loop_interim import interim_events

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.workflow


def test_the_interim_curve_of_a_finished_loop_is_its_trace(tmp_path):
    config = (str(REPO / "config" / "test.yaml"),)
    bench = load_bench("swimmer", tmp_path / "out", tmp_path / "cache", config)
    trace = run_method(bench, "loop", seed=2, budget=32)  # one iteration: optimum and centre verified
    verified = [e for e in trace["events"] if e["kind"] == "verify"]
    interim = interim_events(bench.out / "loop" / "seed2", "swimmer", config)
    assert [(e["cumulative_cycles"], e["F"]) for e in interim] == [(e["cumulative_cycles"], e["F"]) for e in verified]
    assert interim[-1]["best_F"] == max(e["F"] for e in verified)
