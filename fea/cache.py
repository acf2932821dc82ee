"""Content-addressed cache of simulation records (DESIGN section 9).

The key is the SHA-256 of a canonical JSON serialisation of everything that
determines a record: the plant, its validated settings with defaults filled
in, the schedule breakpoints and its cycle metadata, and the record format.
Entries live at ``<root>/<key[:2]>/<key>.h5`` and are written atomically
(:func:`fea.core.record.write_record`). A missing, unreadable or incomplete entry,
or one whose stored key disagrees with its name, is a miss: it is logged and
recomputed, never served.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

from fea.core.errors import RecordError
from fea.plants.registry import get_plant
from fea.core.atomic import atomic_path
from fea.core.record import FORMAT, Record, read_record, write_record
from fea.core.schedule import Schedule

__all__ = ["cache_key", "SimulationCache", "simulate_cached", "publish"]

log = logging.getLogger(__name__)


def cache_key(plant: str, settings: dict, schedule: Schedule) -> str:
    """SHA-256 hex digest identifying one simulation.

    ``settings`` must already be canonical (every key present), so that a
    settings file that omits a default and one that states it share a key.
    """
    payload = {
        "format": FORMAT,
        "plant": plant,
        "settings": settings,
        "schedule": schedule.to_json_dict(),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


class SimulationCache:
    """A folder of records keyed by :func:`cache_key`."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, key: str) -> Path:
        """Where the entry for ``key`` lives (it may not exist)."""
        return self.root / key[:2] / f"{key}.h5"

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
                    cache: SimulationCache | None) -> tuple[Record, bool]:
    """Return the record for this simulation, from the cache when possible.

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
    if cache is not None:
        cached = cache.load(key)
        if cached is not None:
            return cached, True
    record = plant.run(canonical, schedule).with_key(key)
    if cache is not None:
        cache.store(record)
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
