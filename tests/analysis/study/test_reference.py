"""The reference optimum of a plant without a known one (analysis.study.reference), on the tiny swimmer."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from analysis.study.bench import load_bench
from analysis.study.evaluator import periodic_F
from analysis.study.reference import Candidate, best_verified, refine

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("reference")
    return load_bench("swimmer", root / "out", root / "cache", (str(REPO / "config" / "test.yaml"),))


def _events(*pairs):
    return {"events": [{"sim": f"s{i}", "F": F, "params": p} for i, (F, p) in enumerate(pairs)]}


def test_the_best_verified_cycle_of_every_study_file(tmp_path):
    (tmp_path / "bo" / "seed1").mkdir(parents=True)
    (tmp_path / "bo" / "seed1" / "journal.json").write_text(json.dumps(_events((0.3, [1, 2]), (0.5, [3, 4]))))
    (tmp_path / "loop").mkdir()
    # a sampled simulation has no F; a cycle of another parameterisation does not count
    (tmp_path / "loop" / "trace.json").write_text(json.dumps(_events((None, [0, 0]), (0.9, [1, 2, 3]), (0.4, [5, 6]))))
    (tmp_path / "loop" / "seed2_interim.json").write_text(json.dumps(_events((0.45, [7, 8]))))
    (tmp_path / "loop" / "notes.json").write_text(json.dumps(_events((9.0, [0, 0]))))  # not a study file
    best, read = best_verified([tmp_path], ["a", "b"])
    assert (best.F, best.params.tolist(), read) == (0.5, [3.0, 4.0], 4)
    assert best.source.endswith("journal.json:s1")
    with pytest.raises(ValueError, match=r"no verified cycle with 3 parameters in \['"):
        best_verified([tmp_path / "bo"], ["a", "b", "c"])


def test_the_refinement_starts_from_the_candidate_improves_on_it_and_resumes(bench):
    box = bench.box
    start = Candidate(box.low + 0.3 * box.width, 0.0, "test")
    budget = 12 * bench.eval_cycles
    doc = refine(bench, start, budget, bench.out / "reference")
    F = [e["F"] for e in doc["events"]]
    # the start is measured again first; the reference is the best evaluation, never below the start
    assert doc["events"][0]["params"] == pytest.approx(start.params.tolist())
    assert doc["start"]["F_measured"] == F[0] == pytest.approx(periodic_F(bench, start.params))
    assert doc["F_star"] == max(F) and doc["moved_F"] == pytest.approx(max(F) - F[0]) and doc["moved_F"] > 0
    assert doc["cycles"] <= budget and doc["evaluations"] == len(F) <= 12
    assert doc["F_star"] == pytest.approx(periodic_F(bench, np.array(doc["x_star"])))
    # a rerun replays the journal: same answer, nothing simulated
    again = refine(bench, start, budget, bench.out / "reference")
    assert again["replayed"] == again["evaluations"] == doc["evaluations"] and again["F_star"] == doc["F_star"]


def test_a_budget_too_small_for_a_simplex_is_named(bench):
    with pytest.raises(ValueError, match=r"a budget of 6 cycles affords 2 evaluations; Nelder-Mead needs at least 6"):
        refine(bench, Candidate(bench.box.centre, 0.0, "test"), 2 * bench.eval_cycles, bench.out / "small")
