import logging

import numpy as np
import pytest

import fea.core.record
from fea.plants.registry import get_plant
from fea.cache import SimulationCache, cache_key, publish, simulate_cached
from fea.core.record import read_record
from fea.core.schedule import Schedule


def test_key_is_canonical(nominal_schedule):
    base = get_plant("swimmer")
    assert cache_key("swimmer", base.canonical_settings({}), nominal_schedule) == cache_key(
        "swimmer", base.canonical_settings({"drag_ratio": 2.0}), nominal_schedule)
    other = Schedule(nominal_schedule.time_s, nominal_schedule.temperature_C + 1e-9)
    assert cache_key("swimmer", base.canonical_settings({}), other) != cache_key(
        "swimmer", base.canonical_settings({}), nominal_schedule)
    assert cache_key("swimmer", base.canonical_settings({"drag_ratio": 3.0}), nominal_schedule) != cache_key(
        "swimmer", base.canonical_settings({}), nominal_schedule)


def test_a_new_plant_revision_is_a_new_key(nominal_schedule, monkeypatch):
    import dataclasses

    import fea.plants.registry as registry
    from fea.core.checkpoint import simulation_fingerprint

    settings = get_plant("swimmer").canonical_settings({})
    before = cache_key("swimmer", settings, nominal_schedule), simulation_fingerprint("swimmer", settings,
                                                                                      nominal_schedule)
    revised = dataclasses.replace(registry.PLANTS["swimmer"], revision=registry.PLANTS["swimmer"].revision + 1)
    monkeypatch.setitem(registry.PLANTS, "swimmer", revised)
    after = cache_key("swimmer", settings, nominal_schedule), simulation_fingerprint("swimmer", settings,
                                                                                     nominal_schedule)
    assert before[0] != after[0] and before[1] != after[1]


def test_miss_then_hit(tmp_path, nominal_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    with caplog.at_level(logging.INFO, logger="fea.cache"):
        first, hit1 = simulate_cached("swimmer", {}, nominal_schedule, cache)
        second, hit2 = simulate_cached("swimmer", {}, nominal_schedule, cache)
    assert (hit1, hit2) == (False, True)
    assert "cache miss" in caplog.text and "cache hit" in caplog.text
    np.testing.assert_array_equal(first.pose, second.pose)
    assert cache.verify() == {"valid": 1, "invalid": [], "stale": []}


def test_crash_mid_write_leaves_no_entry(tmp_path, nominal_schedule, monkeypatch):
    cache = SimulationCache(tmp_path / "cache")
    real = fea.core.record._dataset

    def crash(group, name, *args, **kwargs):
        if name == "pose":
            raise KeyboardInterrupt("killed while writing")
        return real(group, name, *args, **kwargs)

    monkeypatch.setattr(fea.core.record, "_dataset", crash)
    with pytest.raises(KeyboardInterrupt):
        simulate_cached("swimmer", {}, nominal_schedule, cache)
    monkeypatch.setattr(fea.core.record, "_dataset", real)
    assert not list((tmp_path / "cache").rglob("*.h5"))
    assert not list((tmp_path / "cache").rglob(".*.tmp"))
    _, hit = simulate_cached("swimmer", {}, nominal_schedule, cache)
    assert not hit


def test_corrupt_entry_is_recomputed(tmp_path, nominal_schedule, caplog):
    cache = SimulationCache(tmp_path / "cache")
    record, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    path = cache.path(record.key)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    report = cache.verify()
    assert report["valid"] == 0 and len(report["invalid"]) == 1
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="fea.cache"):
        again, hit = simulate_cached("swimmer", {}, nominal_schedule, cache)
    assert not hit
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and record.key in warnings[0] and str(path) in warnings[0], warnings
    assert "truncated file" in warnings[0] and "moved to" in warnings[0]
    np.testing.assert_array_equal(again.pose, record.pose)
    assert read_record(path).key == record.key
    moved = cache.root / "quarantine" / f"{record.key}.0.h5"
    assert moved.read_bytes() == data[: len(data) // 2]  # kept, out of the way, for inspection


def test_stale_temp_files_are_reported_and_removed(tmp_path, nominal_schedule):
    cache = SimulationCache(tmp_path / "cache")
    record, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    stale = cache.path(record.key).parent / ".x.h5.abc.tmp"
    stale.write_bytes(b"partial")
    assert cache.verify()["stale"] == [str(stale)]
    cache.verify(remove_stale=True)
    assert not stale.exists()


def test_publish_copies_and_refreshes_mtime(tmp_path, nominal_schedule):
    import os
    import time

    cache = SimulationCache(tmp_path / "cache")
    record, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    entry = cache.path(record.key)
    old = time.time() - 3600
    os.utime(entry, (old, old))
    out = tmp_path / "results" / "R.h5"
    publish(record, out, cache)
    assert out.stat().st_mtime > old + 1800
    np.testing.assert_array_equal(read_record(out).pose, record.pose)
    publish(record, tmp_path / "copy.h5", None)
    np.testing.assert_array_equal(read_record(tmp_path / "copy.h5").pose, record.pose)


def test_a_checkpointing_plant_gets_a_checkpoint_beside_its_entry_and_it_goes_with_the_record(
        tmp_path, nominal_schedule, monkeypatch):
    import fea.plants.registry as registry

    cache = SimulationCache(tmp_path / "cache")
    simulate_swimmer = get_plant("swimmer").simulate
    seen = []

    def simulate_with_checkpoint(schedule, settings, checkpoint=None):  # the swimmer, keeping a checkpoint
        seen.append(checkpoint)
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        checkpoint.write_bytes(b"state")
        return simulate_swimmer(schedule, settings)

    plant = registry.Plant("swimmer", "fea.plants.swimmer", "SwimmerSettings", "simulate_swimmer")
    monkeypatch.setattr(registry.Plant, "simulate", property(lambda self: simulate_with_checkpoint))
    monkeypatch.setattr("fea.cache.get_plant", lambda name: plant)
    record, hit = simulate_cached("swimmer", {}, nominal_schedule, cache)
    assert not hit and seen == [cache.checkpoint_path(record.key)]
    assert seen[0].parent == cache.path(record.key).parent
    assert not seen[0].exists() and cache.path(record.key).exists()  # removed once the record is stored
