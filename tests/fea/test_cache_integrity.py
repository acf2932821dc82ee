"""Trustworthy cache entries (fea/cache.py): verified hits, quarantine, copies, read-only caches, no unpickling."""

import json
import logging
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.cycle.waveforms import build_schedule
from fea.cache import SimulationCache, cache_key, publish, simulate_cached
from fea.cli import main as fea_main
from fea.core.errors import RecordError
from fea.core.record import read_record
from fea.plants.registry import get_plant

REPO = Path(__file__).resolve().parents[2]
ARRAYS = ("time_s", "temperature_C", "shape", "pose", "cycle_start_s", "cycle_params")


@pytest.fixture
def short_schedule():
    """Two nominal swimmer cycles (a record of 201 rows)."""
    return build_schedule([[30.0, 55.0, 5.0, 0.5]] * 2, "symmetric", 50.0)


def _assert_same_record(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.schedule.time_s, b.schedule.time_s)
    assert (a.key, a.settings, a.shape_names, a.plant) == (b.key, b.settings, b.shape_names, b.plant)


def _payload_ranges(path):
    """``(dataset, file offset, size in bytes)`` of every dataset's raw data (contiguous storage)."""
    ranges = []
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.id.get_storage_size() > 0:
                ranges.append((name, obj.id.get_offset(), obj.id.get_storage_size()))
        f.visititems(visit)
    assert ranges and all(offset is not None for _, offset, _ in ranges)
    return ranges


def _flip(path, offset, mask):
    os.chmod(path, 0o644)  # the entry is read-only: make the damage possible (root could write it anyway)
    with open(path, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)[0]
        fh.seek(offset)
        fh.write(bytes([byte ^ mask]))


def _listing(root):
    """Every file and folder under ``root`` with its size and modification time."""
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in sorted(root.rglob("*"))}


def _warnings(caplog, logger="fea.cache"):
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING and r.name == logger]


def test_nothing_in_the_packages_can_unpickle():
    hits = []
    for path in sorted((REPO / "fea").rglob("*.py")):  # every reader of records and checkpoints
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if re.search(r"^\s*(import|from)\s+(c?pickle|dill|cloudpickle|joblib)\b|allow_pickle\s*=\s*True"
                         r"|\bpickle\.loads?\(|\bnp\.load\((?![^)]*allow_pickle\s*=\s*False)", line):
                hits.append(f"{path.relative_to(REPO)}:{number}: {line.strip()}")
    assert hits == [], "\n".join(hits)


def test_twenty_flipped_payload_bytes_are_each_a_miss_quarantined_and_recomputed(tmp_path, short_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    original, hit = simulate_cached("swimmer", {}, short_schedule, cache)
    assert not hit
    path = cache.path(original.key)
    assert stat.S_IMODE(path.stat().st_mode) & 0o222 == 0  # stored read-only
    ranges = _payload_ranges(path)
    assert {name for name, _, _ in ranges} >= {"time_s", "pose", "shape", "schedule/time_s"}
    total = sum(size for _, _, size in ranges)
    rng = np.random.default_rng(20)
    flipped = set()
    for trial, position in enumerate(rng.choice(total, size=20, replace=False)):
        for name, offset, size in ranges:  # the position-th payload byte of all datasets taken together
            if position < size:
                break
            position -= size
        flipped.add(name)
        _flip(path, offset + int(position), int(rng.integers(1, 256)))
        caplog.clear()
        with caplog.at_level(logging.INFO, logger="fea.cache"):
            again, hit = simulate_cached("swimmer", {}, short_schedule, cache)
        assert not hit, (trial, name)
        _assert_same_record(again, original)
        warnings = _warnings(caplog)
        assert len(warnings) == 1 and original.key in warnings[0] and str(path) in warnings[0], warnings
        assert "fails its checksum" in warnings[0]
        assert (tmp_path / "cache" / "quarantine" / f"{original.key}.{trial}.h5").exists()
        _assert_same_record(read_record(path), original)  # the recomputed entry is in place and valid
    assert len(list((tmp_path / "cache" / "quarantine").iterdir())) == 20
    assert len(flipped) >= 3  # the bytes were spread over several datasets
    assert cache.verify() == {"valid": 1, "invalid": [], "stale": []}  # the quarantine is not an entry
    _, hit = simulate_cached("swimmer", {}, short_schedule, cache)
    assert hit


def test_an_in_place_h5py_edit_is_detected_and_recomputed(tmp_path, short_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    original, _ = simulate_cached("swimmer", {}, short_schedule, cache)
    path = cache.path(original.key)
    if os.geteuid() != 0:  # read-only for its owner too; root is not stopped by permission bits
        with pytest.raises(OSError):
            h5py.File(path, "r+")
    os.chmod(path, 0o644)
    with h5py.File(path, "r+") as f:
        f["pose"][10, 0] += 1e-6  # a user "fixing" one value
    with caplog.at_level(logging.INFO, logger="fea.cache"):
        again, hit = simulate_cached("swimmer", {}, short_schedule, cache)
    assert not hit
    _assert_same_record(again, original)
    assert len(_warnings(caplog)) == 1 and "fails its checksum" in _warnings(caplog)[0]
    assert (tmp_path / "cache" / "quarantine" / f"{original.key}.0.h5").exists()


def test_an_entry_under_another_key_is_quarantined(tmp_path, short_schedule, nominal_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    wanted = cache_key("swimmer", get_plant("swimmer").canonical_settings({}), short_schedule)
    other, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    cache.path(wanted).parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(cache.path(other.key), cache.path(wanted))  # a valid record under the wrong name
    with caplog.at_level(logging.INFO, logger="fea.cache"):
        record, hit = simulate_cached("swimmer", {}, short_schedule, cache)
    assert not hit and record.key == wanted and len(record.time_s) != len(other.time_s)
    assert len(_warnings(caplog)) == 1 and f"holds key {other.key}" in _warnings(caplog)[0]


def test_check_cache_exits_1_and_names_the_corrupt_entry(tmp_path, short_schedule, nominal_schedule, capsys,
                                                         caplog):
    cache = SimulationCache(tmp_path / "cache")
    good, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    bad, _ = simulate_cached("swimmer", {}, short_schedule, cache)
    assert fea_main(["check-cache", "--cache", str(tmp_path / "cache")]) == 0
    capsys.readouterr()
    name, offset, size = _payload_ranges(cache.path(bad.key))[0]
    _flip(cache.path(bad.key), offset + size // 2, 0x10)
    with caplog.at_level(logging.WARNING, logger="fea.cache"):
        assert fea_main(["check-cache", "--cache", str(tmp_path / "cache")]) == 1
    out = capsys.readouterr().out
    report = json.loads(out)
    assert report["valid"] == 1 and [e["path"] for e in report["invalid"]] == [str(cache.path(bad.key))]
    assert "fails its checksum" in report["invalid"][0]["reason"]
    assert _warnings(caplog) == [f"invalid cache entry {cache.path(bad.key)}: {report['invalid'][0]['reason']}"]
    assert cache.path(bad.key).exists()  # check-cache reports; the next look-up quarantines


def test_a_published_record_is_a_copy_that_can_be_edited_without_touching_the_cache(tmp_path, short_schedule):
    cache = SimulationCache(tmp_path / "cache")
    record, _ = simulate_cached("swimmer", {}, short_schedule, cache)
    entry, out = cache.path(record.key), tmp_path / "results" / "R.h5"
    publish(record, out, cache)
    assert out.stat().st_ino != entry.stat().st_ino and entry.stat().st_nlink == 1
    assert out.read_bytes() == entry.read_bytes()
    assert out.stat().st_mode & 0o200  # an ordinary, writable file, unlike the entry
    with h5py.File(out, "r+") as f:
        f["pose"][0, 0] = 123.0
    with pytest.raises(RecordError, match="fails its checksum"):
        read_record(out)
    _assert_same_record(cache.load(record.key), record)
    publish(record, out, cache)  # publishing again replaces the edited copy
    _assert_same_record(read_record(out), record)


def test_publish_from_a_read_only_cache_with_an_invalid_entry_writes_the_record_not_the_entry(
        tmp_path, short_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    record, _ = simulate_cached("swimmer", {}, short_schedule, cache)
    name, offset, _ = _payload_ranges(cache.path(record.key))[0]
    _flip(cache.path(record.key), offset, 0x01)
    frozen = SimulationCache(tmp_path / "cache", read_only=True)
    with caplog.at_level(logging.INFO, logger="fea.cache"):
        again, hit = simulate_cached("swimmer", {}, short_schedule, frozen)
        publish(again, tmp_path / "R.h5", frozen)
    assert not hit
    warnings = _warnings(caplog)
    assert len(warnings) == 2 and "the cache is read-only, so it stays" in warnings[0]
    assert "is read-only: record" in warnings[1] and "not stored" in warnings[1]
    _assert_same_record(read_record(tmp_path / "R.h5"), record)
    assert not (tmp_path / "cache" / "quarantine").exists()


def test_a_read_only_cache_serves_hits_without_writing_and_computes_misses_without_storing(
        tmp_path, short_schedule, nominal_schedule, monkeypatch, caplog):
    root = tmp_path / "cache"
    stored, _ = simulate_cached("swimmer", {}, short_schedule, SimulationCache(root))
    for lock in root.rglob("*.lock"):
        lock.unlink()
    before = _listing(root)

    def no_lock(self, key, timeout_s=None):
        raise AssertionError("a read-only cache took a lock")

    monkeypatch.setattr(SimulationCache, "lock", no_lock)
    # read_only=True as given, and read_only=None when the folder is not writable (os.access answers for the
    # process; a root process would pass it on any folder, so it is made to answer no for this cache here)
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if mode & os.W_OK and str(p).startswith(str(root))
                        else real_access(p, mode, **kw))
    for cache in (SimulationCache(root, read_only=True), SimulationCache(root)):
        assert not cache.writable(stored.key)
        caplog.clear()
        with caplog.at_level(logging.INFO, logger="fea.cache"):
            record, hit = simulate_cached("swimmer", {}, short_schedule, cache)
            publish(record, tmp_path / "out" / "R.h5", cache)
        assert hit and _warnings(caplog) == []
        _assert_same_record(record, stored)
        _assert_same_record(read_record(tmp_path / "out" / "R.h5"), stored)
        with caplog.at_level(logging.INFO, logger="fea.cache"):
            missed, hit = simulate_cached("swimmer", {}, nominal_schedule, cache)
            publish(missed, tmp_path / "out" / "M.h5", cache)
        assert not hit
        assert _warnings(caplog) == [f"cache {root} is read-only: record {missed.key[:12]} computed but not stored"]
        _assert_same_record(read_record(tmp_path / "out" / "M.h5"), missed)
        assert _listing(root) == before  # no entry, lock, checkpoint or temporary file appeared
    assert SimulationCache(root, read_only=False).writable(stored.key) is True


def _unprivileged():
    """A command prefix that runs as the user ``nobody`` (for a root process), or ``None`` if there is none."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        return None
    try:
        import pwd

        nobody = pwd.getpwnam("nobody")
    except KeyError:
        return None
    return ["setpriv", f"--reuid={nobody.pw_uid}", f"--regid={nobody.pw_gid}", "--clear-groups", "--"]


def test_a_cache_the_process_may_not_write_serves_hits_through_the_cli(short_schedule, nominal_schedule):
    """Real permissions: the cache belongs to someone else (root runs the CLI as ``nobody``) or is chmod a-w."""
    prefix = _unprivileged()
    if prefix is None:
        pytest.skip("running as root without setpriv or a 'nobody' user: no unprivileged process to test with")
    probe = subprocess.run(prefix + [sys.executable, "-c", "import fea.cli"], capture_output=True, text=True,
                           cwd=tempfile.gettempdir())
    if probe.returncode != 0:  # e.g. a checkout or interpreter in an owner-only folder such as mktemp -d's
        pytest.skip(f"the unprivileged user cannot run this checkout's python: {probe.stderr.strip()[-200:]}")
    work = Path(tempfile.mkdtemp(prefix="gelcrawl-ro-"))  # outside pytest's owner-only folders, for 'nobody'
    try:
        os.chmod(work, 0o755)
        (work / "S.yaml").write_text("{}\n")
        for name, schedule in (("hit", short_schedule), ("miss", nominal_schedule)):
            (work / f"{name}.json").write_text(json.dumps(schedule.to_json_dict()))
        cache = work / "cache"
        simulate_cached("swimmer", {}, short_schedule, SimulationCache(cache))
        for lock in cache.rglob("*.lock"):
            lock.unlink()
        out = work / "out"
        out.mkdir()
        os.chmod(out, 0o777)
        for path in [cache, *cache.rglob("*")]:  # read-only for everyone but root
            os.chmod(path, 0o555 if path.is_dir() else 0o444)
        before = _listing(cache)
        env = {**os.environ, "HOME": str(out)}
        runs = {}
        for name in ("hit", "miss"):
            runs[name] = subprocess.run(
                prefix + [sys.executable, "-m", "fea", "simulate", "--plant", "swimmer", "--settings",
                          str(work / "S.yaml"), "--schedule", str(work / f"{name}.json"), "--out",
                          str(out / f"{name}.h5"), "--cache", str(cache), "--provenance", str(out / f"{name}.json")],
                capture_output=True, text=True, env=env, cwd=out)
            assert runs[name].returncode == 0, runs[name].stderr
        assert json.loads((out / "hit.json").read_text())["cache_hit"] is True
        assert "WARNING" not in runs["hit"].stderr
        assert json.loads((out / "miss.json").read_text())["cache_hit"] is False
        assert [line for line in runs["miss"].stderr.splitlines() if "WARNING" in line] == [
            line for line in runs["miss"].stderr.splitlines() if f"cache {cache} is read-only" in line
            and "not stored" in line] != []
        assert _listing(cache) == before
        read_record(out / "hit.h5")
        read_record(out / "miss.h5")
    finally:
        for path in [work, *work.rglob("*")]:
            if path.is_dir():
                os.chmod(path, 0o755)
        shutil.rmtree(work)
