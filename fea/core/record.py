"""The simulation record: one HDF5 file per simulation (format ``gelcrawl-record/1``).

Layout (every dataset carries a ``units`` attribute)::

    /time_s                 (n,)        s       uniform output grid
    /temperature_C          (n,)        degC    input at the output times (the swimmer
                                                reads it as its input in the same unit)
    /shape                  (n, d)              attrs: names (d,), units
    /pose                   (n, 3)      m, m, rad   body frame (x, y, theta) in the world
    /cycle_start_s          (k,)        s       pass-through cycle metadata
    /cycle_params           (k, p)              attrs: names (p,); pass-through metadata
    /schedule/time_s        (b,)        s       the input breakpoints
    /schedule/temperature_C (b,)        degC
    /contours/<segment>     (n, q, 2)   m       optional boundary contours

    attributes: plant, format, key (cache key, SHA-256 hex), complete (True,
    written last), body_length_m, solver_stats (JSON), settings (JSON, every
    key with defaults filled in)

Writes are atomic: the file is written under a temporary name in the target
folder, ``complete`` is set last, the file is fsynced and then renamed over
the target. A reader refuses a file without ``complete`` or with another format.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from fea.core.atomic import atomic_path
from fea.core.errors import RecordError
from fea.core.schedule import Schedule

__all__ = ["FORMAT", "Record", "write_record", "read_record", "atomic_path"]

FORMAT = "gelcrawl-record/1"


@dataclass(frozen=True)
class Record:
    """One simulation's output on the uniform grid (see the module docstring for units)."""

    plant: str
    time_s: np.ndarray
    temperature_C: np.ndarray
    shape: np.ndarray
    shape_names: tuple[str, ...]
    shape_units: str
    pose: np.ndarray
    pose_units: str
    body_length_m: float
    schedule: Schedule
    settings: dict
    solver_stats: dict
    key: str = ""
    contours: dict = field(default_factory=dict)

    def with_key(self, key: str) -> "Record":
        """The same record carrying cache key ``key``."""
        return replace(self, key=key)

    @property
    def cycle_start_s(self) -> np.ndarray:
        return self.schedule.cycle_start_s

    @property
    def cycle_params(self) -> np.ndarray:
        return self.schedule.cycle_params

    @property
    def param_names(self) -> tuple[str, ...]:
        return self.schedule.param_names


def _dataset(group: h5py.Group, name: str, data, units: str, **attrs) -> None:
    ds = group.create_dataset(name, data=np.asarray(data, dtype=float))
    ds.attrs["units"] = units
    for key, value in attrs.items():
        ds.attrs[key] = value


def write_record(path: str | Path, record: Record) -> None:
    """Write ``record`` to ``path`` atomically (see module docstring)."""
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _dataset(f, "time_s", record.time_s, "s")
            _dataset(f, "temperature_C", record.temperature_C, "degC")
            _dataset(f, "shape", record.shape, record.shape_units, names=list(record.shape_names))
            _dataset(f, "pose", record.pose, record.pose_units, names=["x", "y", "theta"])
            _dataset(f, "cycle_start_s", record.schedule.cycle_start_s, "s")
            _dataset(f, "cycle_params", record.schedule.cycle_params,
                     "per column, as named in the schedule", names=list(record.schedule.param_names))
            sched = f.create_group("schedule")
            _dataset(sched, "time_s", record.schedule.time_s, "s")
            _dataset(sched, "temperature_C", record.schedule.temperature_C, "degC")
            if record.contours:
                group = f.create_group("contours")
                for segment, contour in record.contours.items():
                    _dataset(group, segment, contour, "m")
            f.attrs["plant"] = record.plant
            f.attrs["format"] = FORMAT
            f.attrs["key"] = record.key
            f.attrs["body_length_m"] = float(record.body_length_m)
            f.attrs["solver_stats"] = json.dumps(record.solver_stats, sort_keys=True)
            f.attrs["settings"] = json.dumps(record.settings, sort_keys=True)
            f.flush()
            f.attrs["complete"] = True


def _names(ds: h5py.Dataset) -> tuple[str, ...]:
    return tuple(n.decode() if isinstance(n, bytes) else str(n) for n in ds.attrs.get("names", []))


def read_record(path: str | Path) -> Record:
    """Read a complete record.

    Raises
    ------
    RecordError
        If the file is missing, unreadable, of another format or incomplete.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordError(f"record not found: {path}")
    try:
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
            if fmt != FORMAT:
                raise RecordError(f"record {path} has format {fmt!r}, expected {FORMAT!r}")
            if not bool(f.attrs.get("complete", False)):
                raise RecordError(f"record {path} is incomplete (no 'complete' attribute)")
            names = _names(f["cycle_params"])
            starts = f["cycle_start_s"][()]
            schedule = Schedule(
                time_s=f["schedule/time_s"][()],
                temperature_C=f["schedule/temperature_C"][()],
                cycle_start_s=starts,
                cycle_params=f["cycle_params"][()].reshape(len(starts), len(names)),
                param_names=names,
            )
            contours = {k: v[()] for k, v in f["contours"].items()} if "contours" in f else {}
            return Record(
                plant=str(f.attrs["plant"]),
                time_s=f["time_s"][()],
                temperature_C=f["temperature_C"][()],
                shape=f["shape"][()],
                shape_names=_names(f["shape"]),
                shape_units=str(f["shape"].attrs["units"]),
                pose=f["pose"][()],
                pose_units=str(f["pose"].attrs["units"]),
                body_length_m=float(f.attrs["body_length_m"]),
                schedule=schedule,
                settings=json.loads(f.attrs["settings"]),
                solver_stats=json.loads(f.attrs["solver_stats"]),
                key=str(f.attrs["key"]),
                contours=contours,
            )
    except RecordError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise RecordError(f"record {path} is unreadable or corrupt: {exc}") from exc
