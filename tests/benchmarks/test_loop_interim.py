"""benchmarks.tools.loop_interim and export_study: an unfinished loop's curve is the finished trace's, run for run."""

import json
from pathlib import Path

import pytest

from analysis.study.bench import load_bench
from analysis.study.traces import run_method
from benchmarks.tools.export_study import export_study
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
    # a finished task's trace and journal are copied under flat names
    (bench.out / "bo" / "seed1").mkdir(parents=True)
    (bench.out / "bo" / "seed1" / "journal.json").write_text('{"events": []}')
    written = export_study(tmp_path / "out", tmp_path / "docs", "variant", config)
    target = tmp_path / "docs" / "swimmer" / "variant"
    assert sorted(p.name for p in written) == ["bo_seed1_journal.json", "loop_seed2_trace.json"]
    assert (target / "bo_seed1_journal.json").read_text() == '{"events": []}'
    assert json.loads((target / "loop_seed2_trace.json").read_text())["events"] == trace["events"]
    # a loop task without a finished trace is exported as its interim curve
    (bench.out / "loop" / "seed2" / "trace.json").unlink()
    written = export_study(tmp_path / "out", tmp_path / "docs", "variant", config)
    assert "loop_seed2_interim.json" in [p.name for p in written]
    exported = json.loads((target / "loop_seed2_interim.json").read_text())["events"]
    assert [e["F"] for e in exported] == [e["F"] for e in interim]


def test_exporting_a_folder_without_plants_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match=f"no swimmer/ or crawler/ folder under {tmp_path}"):
        export_study(tmp_path, tmp_path / "docs", "variant", ())
