"""``python -m analysis simulation-job``: the workflow's schedule, simulate and features steps in one process."""

import json
import logging

import h5py
import numpy as np

from analysis.box import Box
from analysis.cli import main as analysis_main
from analysis.plan import plan_iteration, write_plan
from analysis.waveforms import DEFAULT_FULL_RANGES
from fea.cli import main as fea_main

BOX = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
FEATURES = ["--warmup-cycles", "1", "--cutoff-harmonics", "48", "--filter-order", "4"]


def _datasets(path):
    with h5py.File(path, "r") as f:
        out = {}
        f.visititems(lambda name, obj: out.update({name: obj[()]}) if isinstance(obj, h5py.Dataset) else None)
        return out


def _job(tmp_path, out, *extra):
    return analysis_main(["simulation-job", "--sim-id", "train01", "--plant", "swimmer", "--settings",
                          str(tmp_path / "S.yaml"), "--cache", str(tmp_path / "cache"),
                          "--record", str(out / "R.h5"), "--provenance", str(out / "R.json"),
                          "--features", str(out / "F.h5"), *FEATURES, *extra])


def test_one_process_writes_what_the_three_commands_write(tmp_path):
    plans = plan_iteration(BOX, parameterisation="symmetric", seed=3, iteration=0, n_train=2, n_test=1, cycles=3,
                           warmup_cycles=1, initial_temperature_C=50.0)
    write_plan(plans, BOX, tmp_path / "samples.json", parameterisation="symmetric", initial_temperature_C=50.0)
    (tmp_path / "S.yaml").write_text("drag_ratio: 2.0\n")
    three, one = tmp_path / "three", tmp_path / "one"
    three.mkdir()
    one.mkdir()
    assert analysis_main(["schedule", "--samples", str(tmp_path / "samples.json"), "--sim", "train01",
                          "--out", str(three / "W.json")]) == 0
    assert fea_main(["simulate", "--plant", "swimmer", "--settings", str(tmp_path / "S.yaml"), "--schedule",
                     str(three / "W.json"), "--out", str(three / "R.h5"), "--cache", str(tmp_path / "cache"),
                     "--provenance", str(three / "R.json")]) == 0
    assert analysis_main(["features", "--record", str(three / "R.h5"), "--out", str(three / "F.h5"),
                          "--sim-id", "train01", *FEATURES]) == 0

    assert _job(tmp_path, one, "--samples", str(tmp_path / "samples.json"), "--schedule", str(one / "W.json")) == 0
    assert (one / "W.json").read_text() == (three / "W.json").read_text()
    note_three, note_one = json.loads((three / "R.json").read_text()), json.loads((one / "R.json").read_text())
    assert note_one["key"] == note_three["key"] and note_one["cache_hit"] and not note_three["cache_hit"]
    ours, theirs = _datasets(one / "F.h5"), _datasets(three / "F.h5")
    assert ours.keys() == theirs.keys() and len(ours) > 5
    for name in ours:
        np.testing.assert_array_equal(ours[name], theirs[name], err_msg=name)


def test_a_bad_cache_path_exits_2_and_writes_no_features(tmp_path, nominal_schedule, caplog):
    (tmp_path / "S.yaml").write_text("")
    (tmp_path / "W.json").write_text(json.dumps(nominal_schedule.to_json_dict()))
    (tmp_path / "cache").write_text("a file, not a folder\n")
    with caplog.at_level(logging.ERROR):
        assert _job(tmp_path, tmp_path, "--schedule", str(tmp_path / "W.json")) == 2
    assert "--cache" in caplog.text and "is a file, not a folder" in caplog.text
    assert not (tmp_path / "F.h5").exists() and not (tmp_path / "R.h5").exists()
    # without --samples the schedule must exist, and the check names the option
    with caplog.at_level(logging.ERROR):
        assert _job(tmp_path, tmp_path, "--schedule", str(tmp_path / "none.json")) == 2
    assert "--schedule" in caplog.text and "none.json" in caplog.text
