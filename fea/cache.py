"""Content-addressed cache of simulation records (docs/design.md, section 9; README.md, "The cache").

The key is the SHA-256 of a canonical JSON serialisation of everything that
determines a record: the plant and its revision (:attr:`Plant.revision`),
its validated settings with defaults filled in, the schedule breakpoints and
its cycle metadata, and the record format.
Entries live at ``<root>/<key[:2]>/<key>.h5``, are written atomically
(:func:`fea.core.record.write_record`) and are read-only files (mode 0444).
Every read re-verifies an entry (:func:`fea.core.record.read_record`: its
checksum over every dataset and attribute, and its shapes), so a hit is
served only if the file is what was stored. A missing entry is a miss; an
invalid one (unreadable, incomplete, failing its checksum or shapes, or
holding another key) is moved aside to ``<root>/quarantine/<key>.<n>.h5``
under the key's lock, with one warning line naming the key, the path and
the reason, and recomputed.

One computation per key: :func:`simulate_cached` computes and stores a missing
entry while holding a per-key lock (``<root>/<key[:2]>/<key>.lock``, a
``filelock`` lock: ``flock`` on POSIX). A second process that asks for the same
key meanwhile waits and then loads the stored entry. The operating system
releases the lock when its holder dies, so a killed writer leaves no stale
lock behind; ``lock_timeout_s`` bounds the wait for a live but stuck holder.

A read-only cache (a folder the process may not write, e.g. a shared cache
on a read-only mount, or ``SimulationCache(root, read_only=True)``) serves
its hits without writing anything (no lock is taken for a hit); a miss there
is computed and returned but not stored, with one warning line.
"""

from __future__ import annotations

import errno
import hashlib
import json
import logging
import os
import shutil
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
    """A folder of records keyed by :func:`cache_key`.

    Parameters
    ----------
    root : str or Path
        The cache folder (created when the first entry is stored).
    read_only : bool or None
        ``True``: never write (hits are served, misses are computed and not
        stored); ``False``: store misses; ``None`` (default): decide per key
        by whether the process may write the entry's folder (``os.access``;
        a process running as root passes that test on any folder of a
        writable file system, so a root process needs ``read_only=True`` to
        leave a writable cache alone).
    """

    QUARANTINE = "quarantine"

    def __init__(self, root: str | Path, read_only: bool | None = None):
        self.root = Path(root)
        self.read_only = read_only

    def writable(self, key: str) -> bool:
        """Whether a miss of ``key`` can be stored (its lock taken, its entry written)."""
        if self.read_only is not None:
            return not self.read_only
        folder = self.path(key).parent
        while not folder.exists() and folder.parent != folder:
            folder = folder.parent  # the folders to create: the nearest existing one decides
        return os.access(folder, os.W_OK | os.X_OK)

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

    def quarantine_path(self, key: str) -> Path:
        """A free name ``<root>/quarantine/<key>.<n>.h5`` for an invalid entry of ``key``."""
        n = 0
        while (self.root / self.QUARANTINE / f"{key}.{n}.h5").exists():
            n += 1
        return self.root / self.QUARANTINE / f"{key}.{n}.h5"

    def load(self, key: str, *, quarantine: bool = False) -> Record | None:
        """The cached record for ``key`` after verifying it, or ``None`` (logged with the reason) on a miss.

        Parameters
        ----------
        key : str
        quarantine : bool
            Move an invalid entry aside (:meth:`quarantine_path`) with one
            warning line. Only with the key's lock held (:meth:`lock`): another
            process may be replacing the entry otherwise. Without it an
            invalid entry is logged at INFO level (the caller takes the lock
            and looks again), or as a warning in a read-only cache.
        """
        path = self.path(key)
        if not path.exists():
            log.info("cache miss %s: no entry", key[:12])
            return None
        try:
            record = read_record(path)
            if record.key != key:
                raise RecordError(f"record {path} holds key {record.key}, not the key of its file name")
        except RecordError as exc:
            reason = str(exc)
        else:
            log.info("cache hit %s: %s", key[:12], path)
            return record
        if quarantine and self.writable(key):
            moved = self.quarantine_path(key)
            try:
                moved.parent.mkdir(parents=True, exist_ok=True)
                os.replace(path, moved)
            except OSError as exc:  # the recomputed entry will replace it all the same
                log.warning("cache entry %s at %s is invalid (%s); moving it to %s failed (%s), recomputing", key,
                            path, reason, moved, exc.strerror or exc)
            else:
                log.warning("cache entry %s at %s is invalid (%s); moved to %s, recomputing", key, path, reason,
                            moved)
        elif not self.writable(key):
            log.warning("cache entry %s at %s is invalid (%s); the cache is read-only, so it stays", key, path,
                        reason)
        else:
            log.info("cache miss %s: invalid entry %s (%s)", key[:12], path, reason)
        return None

    def verify(self, remove_stale: bool = False) -> dict:
        """Check every entry: readable, complete, its checksum and shapes, stored under its own key.

        Nothing is moved (see :meth:`load` for the quarantine); each invalid
        entry is logged as a warning with its path and the reason.

        Returns
        -------
        dict
            ``valid`` (count), ``invalid`` (paths with the reason) and ``stale``
            (temporary files left by killed writers; removed if ``remove_stale``).
        """
        valid, invalid, stale = 0, [], []
        for path in sorted(self.root.glob("*/*")):
            if path.parent.name == self.QUARANTINE:
                continue  # entries found invalid before, kept for inspection
            if path.name.startswith(".") and path.name.endswith(".tmp"):
                stale.append(str(path))
                if remove_stale:
                    path.unlink(missing_ok=True)
                continue
            if path.suffix != ".h5":
                continue
            try:
                record = read_record(path)
                if record.key != path.stem:
                    raise RecordError(f"stored key {record.key} differs from file name")
            except RecordError as exc:
                log.warning("invalid cache entry %s: %s", path, exc)
                invalid.append({"path": str(path), "reason": str(exc)})
                continue
            valid += 1
        return {"valid": valid, "invalid": invalid, "stale": stale}

    def store(self, record: Record) -> Path:
        """Write ``record`` (which must carry its key) atomically as a read-only file; return its path."""
        if not record.key:
            raise ValueError("a record needs its cache key before it can be stored")
        path = self.path(record.key)
        write_record(path, record, read_only=True)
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
    if cached is not None:  # a hit needs no lock: entries are replaced only by an atomic rename
        return cached, True
    if cache.writable(key):
        try:
            lock = cache.lock(key, lock_timeout_s)
        except PermissionError as exc:  # os.access said yes, the file system said no (e.g. root squash)
            log.debug("cache lock of %s refused: %s", key[:12], exc)
        else:
            try:
                cached = cache.load(key, quarantine=True)
                if cached is not None:
                    return cached, True
                log.info("computing %s", key[:12])
                checkpoint = cache.checkpoint_path(key)
                record = plant.run(canonical, schedule, checkpoint=checkpoint).with_key(key)
                try:
                    cache.store(record)
                except OSError as exc:
                    if exc.errno not in (errno.EACCES, errno.EPERM, errno.EROFS):
                        raise
                    log.warning("cache %s is read-only (%s): record %s computed but not stored", cache.root,
                                exc.strerror or exc, key[:12])
                    return record, False
                checkpoint.unlink(missing_ok=True)  # the record is complete: nothing to resume any more
                return record, False
            finally:
                lock.release()
    log.warning("cache %s is read-only: record %s computed but not stored", cache.root, key[:12])
    return plant.run(canonical, schedule).with_key(key), False


def publish(record: Record, out: str | Path, cache: SimulationCache | None) -> None:
    """Place ``record`` at ``out``: a verified copy of its cache entry, or a fresh write without a valid one.

    Never a link: editing or replacing ``out`` cannot touch the cache. The copy
    is made under a temporary name and renamed (:func:`fea.core.atomic.atomic_path`),
    so ``out`` is never half-written; it gets the mode of an ordinary file
    (not the entry's 0444) and the current modification time, so that
    workflow tools see it as newer than its inputs.
    """
    out = Path(out)
    source = cache.path(record.key) if cache is not None else None
    if source is not None and source.exists():
        try:
            with atomic_path(out) as tmp:
                shutil.copyfile(source, tmp)  # on Linux a kernel-side copy (sendfile): no pass through Python
                # the entry may not be this record's (a read-only cache keeps an invalid entry in place): check
                # the copy, which also makes sure what is published is what was verified
                if read_record(tmp).key != record.key:
                    raise RecordError(f"cache entry {source} holds another key")
            return
        except (OSError, RecordError) as exc:
            log.info("not copying %s (%s); writing the record afresh", source, exc)
    write_record(out, record)
