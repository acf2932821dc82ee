"""The sampled cycles against a process of the verified cycles (benchmarks/tools/sampled_cycles.py)."""

import json

import numpy as np
import pytest

from analysis.pipeline.config import full_box, load_config_files, resolve_runs
from analysis.pipeline.workdir import REPO
from benchmarks.tools.sampled_cycles import FORMAT, compare, main


def _F(z):
    return 2.0 - np.sum((z - 0.6) ** 2, axis=1)


@pytest.fixture()
def study(tmp_path):
    box = full_box(resolve_runs(load_config_files([REPO / "config" / "config.yaml"]))["main"]["waveform"])
    rng = np.random.default_rng(0)
    z = rng.uniform(size=(60, len(box.names)))
    events = [{"F": float(F), "params": (box.low + zz * box.width).tolist()} for zz, F in zip(z, _F(z))]
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "bo_seed1_journal.json").write_text(json.dumps({"events": events}))
    zs = rng.uniform(0.2, 0.8, size=(30, len(box.names)))
    sampled = {"format": FORMAT, "names": list(box.names), "params": (box.low + zs * box.width).tolist(),
               "F": (_F(zs) + 0.25).tolist()}  # a constant offset: the transient of a perturbed cycle
    (tmp_path / "sampled.json").write_text(json.dumps(sampled))
    return tmp_path


def test_a_constant_offset_is_measured_as_one(study):
    r = compare([study / "study"], study / "sampled.json")
    assert r["verified"] == 60 and r["sampled"] == 30
    assert r["mean_offset"] == pytest.approx(0.25, abs=0.02)
    assert r["correlation"] > 0.99 and r["rank_correlation"] > 0.98
    assert r["rms_difference"] == pytest.approx(0.25, abs=0.02)
    assert r["reference_cv_rms"] < 0.02


def test_bad_files_are_named(study, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="expected a gelcrawl-sampled-cycles/1 file, got format 'other'"):
        compare([study / "study"], bad)
    with pytest.raises(FileNotFoundError, match="is not a loop task folder"):
        main(["export", str(tmp_path), "--out", str(tmp_path / "x.json")])


def test_too_few_verified_cycles_to_use_is_named(study, capsys):
    with pytest.raises(SystemExit):
        main(["compare", str(study / "study"), "--sampled", str(study / "sampled.json"), "--max-verified", "5"])
    assert "--max-verified 5: expected at least 20 verified cycles" in capsys.readouterr().err
