"""Checkpoints of a running simulation: its integrator state once per cycle, so a killed job resumes.

A checkpoint is one pickle file beside the cache entry it will become
(``<key>.ckpt``), written atomically (:func:`fea.core.atomic.atomic_path`),
holding a fingerprint of the simulation (plant, settings, schedule) and the
state. :func:`load_checkpoint` returns ``None`` for a missing file, an
unreadable one or one whose fingerprint differs (and says why in the log),
so a stale or damaged checkpoint costs a restart, never a wrong record.
The files are written and read only by this package, in the cache folder.
"""

from __future__ import annotations

import hashlib
import json
import logging
import pickle
from pathlib import Path

from fea.core.atomic import atomic_path
from fea.core.schedule import Schedule

__all__ = ["simulation_fingerprint", "save_checkpoint", "load_checkpoint", "FORMAT"]

log = logging.getLogger(__name__)

FORMAT = "gelcrawl-checkpoint/2"  # 2: the crawler no longer saves its cured axis (derived)


def simulation_fingerprint(plant: str, settings: dict, schedule: Schedule) -> str:
    """SHA-256 of the plant name and revision, its full settings and the schedule (what the state depends on)."""
    from fea.plants.registry import get_plant  # the registry imports fea.core: import it when needed

    doc = json.dumps({"plant": plant, "revision": get_plant(plant).revision, "settings": settings,
                      "schedule": schedule.to_json_dict(), "format": FORMAT}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(doc.encode()).hexdigest()


def save_checkpoint(path: str | Path, fingerprint: str, state: dict) -> None:
    """Write ``state`` (arrays, numbers, lists) with its ``fingerprint`` to ``path`` atomically."""
    doc = pickle.dumps({"format": FORMAT, "fingerprint": fingerprint, "state": state}, protocol=pickle.HIGHEST_PROTOCOL)
    with atomic_path(path) as tmp:
        tmp.write_bytes(doc)


def load_checkpoint(path: str | Path, fingerprint: str) -> dict | None:
    """The state saved at ``path`` for this ``fingerprint``, or ``None`` (missing, unreadable or another run's)."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        with open(path, "rb") as fh:
            doc = pickle.load(fh)
    except Exception as exc:  # a damaged file of any kind is a restart, not a crash
        log.warning("checkpoint %s is unreadable (%s); starting from the beginning", path, exc)
        return None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("fingerprint") != fingerprint:
        log.warning("checkpoint %s belongs to another simulation or format; starting from the beginning", path)
        return None
    return doc["state"]
