"""Content-addressed cache of simulation records (DESIGN section 9).

The key is the SHA-256 of a canonical JSON serialisation of everything that
determines a record: the plant and its revision (:attr:`Plant.revision`),
its validated settings with defaults filled in, the schedule breakpoints and
its cycle metadata, and the record format.
Entries live at ``<root>/<key[:2]>/<key>.h5`` and are written atomically
(:func:`fea.core.record.write_record`). A missing, unreadable or incomplete entry,
or one whose stored key disagrees with its name, is a miss: it is logged and
recomputed, never served.

One computation per key: :func:`simulate_cached` computes and stores a missing
entry while holding a per-key lock (``<root>/<key[:2]>/<key>.lock``, a
``filelock`` lock: ``flock`` on POSIX). A second process that asks for the same
key meanwhile waits and then loads the stored entry. The operating system
releases the lock when its holder dies, so a killed writer leaves no stale
lock behind; ``lock_timeout_s`` bounds the wait for a live but stuck holder.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

from filelock import FileLock, Timeout

from fea.core.errors import RecordError
from fea.plants.registry import get_plant
from fea.core.atomic import atomic_path
from fea.core.record import FORMAT, Record, read_record, write_record
from fea.core.schedule import Schedule

__all__ = ["cache_key", "CacheLockTimeout", "SimulationCache", "simulate_cached", "publish"]

log = logging.getLogger(__name__)


def cache_key(plant: str, settings: dict, schedule: Schedule) -> str:
    """SHA-256 hex digest identifying one simulation.

    ``settings`` must already be canonical (every key present), so that a
    settings file that omits a default and one that states it share a key.
    """
    payload = {
        "format": FORMAT,
        "plant": plant,
        "revision": get_plant(plant).revision,
        "settings": settings,
        "schedule": schedule.to_json_dict(),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


class CacheLockTimeout(TimeoutError):
    """Another process held a cache key's lock for longer than the allowed wait."""


class SimulationCache:
    """A folder of records keyed by :func:`cache_key`."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, key: str) -> Path:
        """Where the entry for ``key`` lives (it may not exist)."""
        return self.root / key[:2] / f"{key}.h5"

    def checkpoint_path(self, key: str) -> Path:
        """Where a simulation of ``key`` keeps its mid-run checkpoint (:mod:`fea.core.checkpoint`)."""
        return self.root / key[:2] / f"{key}.ckpt"

    def lock_path(self, key: str) -> Path:
        """The lock file guarding the computation of ``key`` (it stays in place after use)."""
        return self.root / key[:2] / f"{key}.lock"

    def lock(self, key: str, timeout_s: float | None = None) -> FileLock:
        """Acquire the per-key lock and return it (release it with ``.release()`` or a ``with`` block).

        Parameters
        ----------
        key : str
            The cache key.
        timeout_s : float or None
            Longest wait for another holder, in seconds; ``None`` waits as long
            as the holder lives (the lock is released when it exits or dies).

        Raises
        ------
        CacheLockTimeout
            If the lock is still held after ``timeout_s``.
        """
        path = self.lock_path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = FileLock(path)
        try:
            lock.acquire(timeout=0)
            return lock
        except Timeout:
            log.info("cache key %s is being computed by another process; waiting for %s", key[:12], path)
        try:
            lock.acquire(timeout=-1 if timeout_s is None else timeout_s)
        except Timeout:
            raise CacheLockTimeout(f"cache lock {path} still held by another process after {timeout_s} s; "
                                   f"if no simulation of key {key[:12]} is running, delete the lock file") from None
        return lock

    def load(self, key: str) -> Record | None:
        """The cached record for ``key``, or ``None`` (logged with the reason) on a miss."""
        path = self.path(key)
        if not path.exists():
            log.info("cache miss %s: no entry", key[:12])
            return None
        try:
            record = read_record(path)
        except RecordError as exc:
            log.warning("cache miss %s: invalid entry will be recomputed (%s)", key[:12], exc)
            return None
        if record.key != key:
            log.warning("cache miss %s: entry holds key %s, will be recomputed", key[:12], record.key[:12])
            return None
        log.info("cache hit %s: %s", key[:12], path)
        return record

    def verify(self, remove_stale: bool = False) -> dict:
        """Check every entry: readable, complete and stored under its own key.

        Returns
        -------
        dict
            ``valid`` (count), ``invalid`` (paths with the reason) and ``stale``
            (temporary files left by killed writers; removed if ``remove_stale``).
        """
        valid, invalid, stale = 0, [], []
        for path in sorted(self.root.glob("*/*")):
            if path.name.startswith(".") and path.name.endswith(".tmp"):
                stale.append(str(path))
                if remove_stale:
                    path.unlink(missing_ok=True)
                continue
            if path.suffix != ".h5":
                continue
            try:
                record = read_record(path)
            except RecordError as exc:
                invalid.append({"path": str(path), "reason": str(exc)})
                continue
            if record.key != path.stem:
                invalid.append({"path": str(path), "reason": f"stored key {record.key} differs from file name"})
            else:
                valid += 1
        return {"valid": valid, "invalid": invalid, "stale": stale}

    def store(self, record: Record) -> Path:
        """Write ``record`` (which must carry its key) atomically; return its path."""
        if not record.key:
            raise ValueError("a record needs its cache key before it can be stored")
        path = self.path(record.key)
        write_record(path, record)
        return path


def simulate_cached(plant_name: str, settings: dict | None, schedule: Schedule,
                    cache: SimulationCache | None, lock_timeout_s: float | None = None) -> tuple[Record, bool]:
    """Return the record for this simulation, from the cache when possible.

    On a miss the key's lock is taken, the cache is looked up again (another
    process may have stored the entry meanwhile), and only then is the
    simulation run and stored, so concurrent callers compute a key once.

    Parameters
    ----------
    plant_name, settings, schedule
        What to simulate.
    cache : SimulationCache or None
        ``None`` always simulates and stores nothing.
    lock_timeout_s : float or None
        Longest wait for another process computing the same key (see
        :meth:`SimulationCache.lock`); ``None`` waits while it lives.

    Returns
    -------
    record : Record
        Carries its cache key.
    hit : bool
        Whether it came from the cache.
    """
    plant = get_plant(plant_name)
    canonical = plant.canonical_settings(settings)
    key = cache_key(plant_name, canonical, schedule)
    if cache is None:
        return plant.run(canonical, schedule).with_key(key), False
    cached = cache.load(key)
    if cached is not None:
        return cached, True
    with cache.lock(key, lock_timeout_s):
        cached = cache.load(key)
        if cached is not None:
            return cached, True
        log.info("computing %s", key[:12])
        checkpoint = cache.checkpoint_path(key)
        record = plant.run(canonical, schedule, checkpoint=checkpoint).with_key(key)
        cache.store(record)
        checkpoint.unlink(missing_ok=True)  # the record is complete: nothing to resume any more
    return record, False


def publish(record: Record, out: str | Path, cache: SimulationCache | None) -> None:
    """Place ``record`` at ``out``: a hard link to the cache entry when possible, else a fresh write.

    The link is made under a temporary name and renamed, so ``out`` is never
    half-written; its modification time is set to now so that workflow tools
    see it as newer than its inputs.
    """
    out = Path(out)
    source = cache.path(record.key) if cache is not None else None
    if source is not None and source.exists():
        try:
            with atomic_path(out) as tmp:
                tmp.unlink()
                os.link(source, tmp)
            os.utime(out)
            return
        except OSError as exc:
            log.debug("hard link from %s failed (%s); writing a copy", source, exc)
    write_record(out, record)
