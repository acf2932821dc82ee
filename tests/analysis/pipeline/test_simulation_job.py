"""``python -m analysis simulation-job``: the workflow's schedule, simulate and features steps in one process."""

import json
import logging

import h5py
import numpy as np

from analysis.cycle.box import Box
from analysis.pipeline.cli import main as analysis_main
from analysis.cycle.plan import plan_iteration, write_plan
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES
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


def test_a_rerun_on_a_fully_populated_read_only_cache_succeeds(tmp_path, monkeypatch, caplog):
    """The main job's simulations of the tiny config (config/test.yaml: 2 train, 1 test, 3 cycles, 1 warm-up),
    rerun into a fresh results folder from a cache nobody may write: every job a hit, nothing written there."""
    import os

    plans = plan_iteration(BOX, parameterisation="symmetric", seed=3, iteration=0, n_train=2, n_test=1, cycles=3,
                           warmup_cycles=1, initial_temperature_C=50.0)
    write_plan(plans, BOX, tmp_path / "samples.json", parameterisation="symmetric", initial_temperature_C=50.0)
    (tmp_path / "S.yaml").write_text("drag_ratio: 2.0\n")
    sims = ("train00", "train01", "test00")

    def run_all(out):
        out.mkdir()
        for sim in sims:
            code = analysis_main([
                "simulation-job", "--sim-id", sim, "--plant", "swimmer", "--settings", str(tmp_path / "S.yaml"),
                "--cache", str(tmp_path / "cache"), "--samples", str(tmp_path / "samples.json"),
                "--schedule", str(out / f"{sim}.json"), "--record", str(out / f"{sim}.h5"),
                "--provenance", str(out / f"{sim}.note.json"), "--features", str(out / f"{sim}.F.h5"), *FEATURES])
            assert code == 0, sim
        return [json.loads((out / f"{sim}.note.json").read_text())["cache_hit"] for sim in sims]

    assert run_all(tmp_path / "first") == [False, False, False]
    cache = tmp_path / "cache"
    for lock in cache.rglob("*.lock"):
        lock.unlink()
    for path in [cache, *cache.rglob("*")]:
        os.chmod(path, 0o555 if path.is_dir() else 0o444)
    # root passes every permission check: refuse writes under the cache to it as a read-only mount would
    # (os.open is what tempfile.mkstemp and filelock create files with)
    import errno

    real_access, real_open = os.access, os.open
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if mode & os.W_OK and str(p).startswith(str(cache))
                        else real_access(p, mode, **kw))

    def read_only_open(p, flags, *args, **kw):
        if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT) and str(p).startswith(str(cache)):
            raise OSError(errno.EROFS, "Read-only file system", str(p))
        return real_open(p, flags, *args, **kw)

    monkeypatch.setattr(os, "open", read_only_open)
    before = sorted((str(p), p.stat().st_mtime_ns) for p in cache.rglob("*"))
    try:
        with caplog.at_level(logging.WARNING):
            assert run_all(tmp_path / "rerun") == [True, True, True]
        assert sorted((str(p), p.stat().st_mtime_ns) for p in cache.rglob("*")) == before
        assert [r for r in caplog.records if r.levelno >= logging.WARNING] == []
        for sim in sims:
            ours, theirs = _datasets(tmp_path / "rerun" / f"{sim}.F.h5"), _datasets(tmp_path / "first" / f"{sim}.F.h5")
            assert ours.keys() == theirs.keys()
            for name in ours:
                np.testing.assert_array_equal(ours[name], theirs[name], err_msg=f"{sim}: {name}")
    finally:
        for path in [cache, *cache.rglob("*")]:
            os.chmod(path, 0o755 if path.is_dir() else 0o644)
