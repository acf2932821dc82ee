"""One computation per cache key: the per-key lock of :func:`fea.cache.simulate_cached`."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from fea.cache import CacheLockTimeout, SimulationCache, cache_key, simulate_cached
from fea.plants.registry import get_plant

# A swimmer run slow enough (about 1-3 s) that four processes started together all ask for the key
# while the first one is still computing it.
SLOW_SETTINGS = "substeps: 16\n"
SLOW_CYCLES = 100


@pytest.fixture
def slow_inputs(tmp_path):
    schedule = tmp_path / "W.json"
    subprocess.run([sys.executable, "-m", "analysis", "schedule", "--cycle", "30.5", "55", "5", "0.515625",
                    "--cycles", str(SLOW_CYCLES), "--out", str(schedule)], check=True, capture_output=True)
    settings = tmp_path / "S.yaml"
    settings.write_text(SLOW_SETTINGS)
    return settings, schedule


def test_four_concurrent_processes_on_one_key_compute_it_once(tmp_path, slow_inputs):
    settings, schedule = slow_inputs
    cache = tmp_path / "cache"
    procs = [
        subprocess.Popen([sys.executable, "-m", "fea", "simulate", "--plant", "swimmer", "--settings", str(settings),
                          "--schedule", str(schedule), "--out", str(tmp_path / f"R{i}.h5"), "--cache", str(cache),
                          "--provenance", str(tmp_path / f"P{i}.json")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for i in range(4)
    ]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0, 0], [err for _, err in outputs]
    notes = [json.loads((tmp_path / f"P{i}.json").read_text()) for i in range(4)]
    assert sorted(n["cache_hit"] for n in notes) == [False, True, True, True], notes
    assert len({n["key"] for n in notes}) == 1
    logs = "".join(err for _, err in outputs)
    assert logs.count("computing ") == 1, logs
    # the race was real: at least one process found the key locked and waited for it
    assert "being computed by another process" in logs, logs
    assert SimulationCache(cache).verify() == {"valid": 1, "invalid": [], "stale": []}


HOLDER = """
import sys, time
from fea.cache import SimulationCache
lock = SimulationCache(sys.argv[1]).lock(sys.argv[2])
print("locked", flush=True)
time.sleep(600)
"""


def _hold_lock_in_subprocess(cache_root, key):
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(cache_root), key], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_a_live_holder_times_out_with_a_named_error(tmp_path, nominal_schedule):
    cache = SimulationCache(tmp_path / "cache")
    key = cache_key("swimmer", get_plant("swimmer").canonical_settings({}), nominal_schedule)
    holder = _hold_lock_in_subprocess(cache.root, key)
    try:
        start = time.monotonic()
        with pytest.raises(CacheLockTimeout, match=rf"{key}\.lock still held by another process after 0\.5 s"):
            simulate_cached("swimmer", {}, nominal_schedule, cache, lock_timeout_s=0.5)
        assert time.monotonic() - start < 5
        assert not cache.path(key).exists()
    finally:
        holder.kill()
        holder.wait()


def test_a_lock_of_a_killed_process_does_not_block(tmp_path, nominal_schedule):
    cache = SimulationCache(tmp_path / "cache")
    key = cache_key("swimmer", get_plant("swimmer").canonical_settings({}), nominal_schedule)
    holder = _hold_lock_in_subprocess(cache.root, key)
    os.kill(holder.pid, signal.SIGKILL)
    holder.wait()
    assert cache.lock_path(key).exists()  # the lock file stays behind, but the OS released the lock
    start = time.monotonic()
    record, hit = simulate_cached("swimmer", {}, nominal_schedule, cache, lock_timeout_s=5)
    assert not hit and record.key == key and time.monotonic() - start < 5
    assert cache.verify() == {"valid": 1, "invalid": [], "stale": []}


def test_waiter_loads_the_entry_stored_while_it_waited(tmp_path, nominal_schedule, monkeypatch):
    cache = SimulationCache(tmp_path / "cache")
    first, _ = simulate_cached("swimmer", {}, nominal_schedule, cache)
    real_load, calls = cache.load, []

    def miss_first(key, **options):  # the first look-up misses, as if the entry was being written meanwhile
        calls.append(key)
        return None if len(calls) == 1 else real_load(key, **options)

    monkeypatch.setattr(cache, "load", miss_first)
    plant = get_plant("swimmer")

    class NoRun:
        canonical_settings = staticmethod(plant.canonical_settings)
        revision = plant.revision

        @staticmethod
        def run(*args):
            raise AssertionError("the waiter simulated instead of loading the stored entry")

    monkeypatch.setattr("fea.cache.get_plant", lambda name: NoRun)
    record, hit = simulate_cached("swimmer", {}, nominal_schedule, cache)
    assert hit and len(calls) == 2 and record.key == first.key
