"""The simulation record: one HDF5 file per simulation (format ``gelcrawl-record/2``).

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

    attributes: plant, format, key (cache key, SHA-256 hex), body_length_m,
    solver_stats (JSON), settings (JSON, every key with defaults filled in),
    checksum (see below), complete (True, written last)

Every dataset is stored contiguously and uncompressed, as float64.

``checksum`` is the SHA-256 (:func:`record_checksum`) of every dataset's
path, dtype, shape and bytes, taken in sorted path order, and of every
attribute of the file, its groups and its datasets except ``checksum`` and
``complete``, in a canonical JSON form. :func:`read_record` recomputes it
from what it read and checks that the datasets' shapes agree (``n`` rows in
``time_s``, ``temperature_C``, ``shape``, ``pose`` and each contour, ``k``
cycles, ``b`` breakpoints), so a damaged, edited or malformed file is refused
with a :class:`RecordError` that names the dataset, never returned.

Writes are atomic: the file is written under a temporary name in the target
folder, ``complete`` is set last, the file is fsynced and then renamed over
the target. A reader refuses a file without ``complete`` or with another format.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from fea.core.atomic import atomic_path
from fea.core.errors import RecordError
from fea.core.schedule import Schedule

__all__ = ["FORMAT", "Record", "write_record", "read_record", "record_checksum", "atomic_path"]

FORMAT = "gelcrawl-record/2"  # 2: the checksum attribute, checked shapes

_UNHASHED_ATTRS = ("checksum", "complete")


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


def _dataset(group: h5py.Group, name: str, data, units: str, **attrs) -> np.ndarray:
    """Store ``data`` as a contiguous, uncompressed float64 dataset; return the array stored."""
    array = np.ascontiguousarray(data, dtype=float)
    ds = group.create_dataset(name, data=array)
    ds.attrs["units"] = units
    for key, value in attrs.items():
        ds.attrs[key] = value
    return array


def _canonical(value, where: str):
    """An attribute value as plain JSON (str, bool, int, float, lists of them), whatever h5py returned."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "surrogateescape")
    if isinstance(value, (str, bool, np.bool_)):
        return value if isinstance(value, str) else bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray):
        return [_canonical(v, where) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_canonical(v, where) for v in value]
    raise RecordError(f"attribute {where} has a value of unexpected type {type(value).__name__}")


def record_checksum(f: h5py.File, arrays: dict[str, np.ndarray] | None = None) -> str:
    """SHA-256 hex digest of an open record's datasets and attributes (see the module docstring).

    Parameters
    ----------
    f : h5py.File
        The record, open for reading (or being written).
    arrays : dict of str to ndarray, optional
        Dataset values by path without the leading ``/`` (``"schedule/time_s"``),
        as already read or as just written; datasets not in it are read from ``f``.

    Returns
    -------
    str
    """
    arrays = dict(arrays or {})
    attrs, layout = {}, {}

    def visit(name: str, obj) -> None:
        attrs[name] = {k: _canonical(v, f"{name}/{k}") for k, v in sorted(obj.attrs.items())}
        if isinstance(obj, h5py.Dataset):
            if name not in arrays:
                arrays[name] = obj[()]
            layout[name] = [np.asarray(arrays[name]).dtype.str, list(np.shape(arrays[name]))]

    attrs["/"] = {k: _canonical(v, k) for k, v in sorted(f.attrs.items()) if k not in _UNHASHED_ATTRS}
    f.visititems(visit)
    meta = json.dumps({"attrs": attrs, "datasets": layout}, sort_keys=True, separators=(",", ":")).encode()
    digest = hashlib.sha256()
    digest.update(len(meta).to_bytes(8, "little"))
    digest.update(meta)
    for name in sorted(layout):  # the paths, dtypes and shapes are in meta: here the bytes, in the same order
        data = np.ascontiguousarray(arrays[name])
        digest.update(data.nbytes.to_bytes(8, "little"))
        digest.update(memoryview(data).cast("B") if data.size else b"")
    return digest.hexdigest()


_REQUIRED = ("time_s", "temperature_C", "shape", "pose", "cycle_start_s", "cycle_params", "schedule/time_s",
             "schedule/temperature_C")


def _check_shapes(shapes: dict[str, tuple], n_shape_names: int, n_param_names: int, what: str) -> None:
    """Raise a :class:`RecordError` naming the dataset and the shapes if the datasets do not fit together."""
    missing = [name for name in _REQUIRED if name not in shapes]
    if missing:
        raise RecordError(f"{what} lacks dataset(s) {missing}")

    def expect(name: str, ok: bool, expected: str, why: str) -> None:
        if not ok:
            raise RecordError(f"{what}: dataset '{name}' has shape {tuple(shapes[name])}, expected {expected} ({why})")

    t = tuple(shapes["time_s"])
    expect("time_s", len(t) == 1, "(n,)", "the output times")
    n = t[0]
    rows = f"one row per output time, 'time_s' has shape {t}"
    expect("temperature_C", tuple(shapes["temperature_C"]) == (n,), f"({n},)", rows)
    expect("shape", tuple(shapes["shape"]) == (n, n_shape_names), f"({n}, {n_shape_names})",
           f"{rows}, one column per shape name")
    expect("pose", tuple(shapes["pose"]) == (n, 3), f"({n}, 3)", rows)
    for name in sorted(shapes):
        if name.startswith("contours/"):
            c = tuple(shapes[name])
            expect(name, len(c) == 3 and c[0] == n and c[2] == 2, f"({n}, q, 2)", rows)
    k = tuple(shapes["cycle_start_s"])
    expect("cycle_start_s", len(k) == 1, "(k,)", "one start per cycle")
    expect("cycle_params", tuple(shapes["cycle_params"]) == (k[0], n_param_names), f"({k[0]}, {n_param_names})",
           f"one row per cycle, 'cycle_start_s' has shape {k}, one column per parameter name")
    b = tuple(shapes["schedule/time_s"])
    expect("schedule/time_s", len(b) == 1, "(b,)", "the breakpoints")
    expect("schedule/temperature_C", tuple(shapes["schedule/temperature_C"]) == b, f"{b}",
           f"one temperature per breakpoint, 'schedule/time_s' has shape {b}")


def write_record(path: str | Path, record: Record, *, read_only: bool = False) -> None:
    """Write ``record`` to ``path`` atomically, with its checksum (see the module docstring).

    Parameters
    ----------
    path : str or Path
    record : Record
    read_only : bool
        Give the file mode 0444 (less the umask) before it takes its name, so
        that an in-place edit (``h5py.File(path, "r+")``) by its owner fails;
        the cache's entries are written so.

    Raises
    ------
    RecordError
        If the record's arrays do not fit together (the message names the dataset and the shapes);
        nothing is written then.
    """
    shapes = {"time_s": np.shape(record.time_s), "temperature_C": np.shape(record.temperature_C),
              "shape": np.shape(record.shape), "pose": np.shape(record.pose),
              "cycle_start_s": np.shape(record.schedule.cycle_start_s),
              "cycle_params": np.shape(record.schedule.cycle_params),
              "schedule/time_s": np.shape(record.schedule.time_s),
              "schedule/temperature_C": np.shape(record.schedule.temperature_C),
              **{f"contours/{k}": np.shape(v) for k, v in record.contours.items()}}
    _check_shapes(shapes, len(record.shape_names), len(record.schedule.param_names), f"record to write at {path}")
    with atomic_path(path, mode=0o444 if read_only else None) as tmp:
        with h5py.File(tmp, "w") as f:
            arrays = {}
            for name, data, units, attrs in (
                    ("time_s", record.time_s, "s", {}),
                    ("temperature_C", record.temperature_C, "degC", {}),
                    ("shape", record.shape, record.shape_units, {"names": list(record.shape_names)}),
                    ("pose", record.pose, record.pose_units, {"names": ["x", "y", "theta"]}),
                    ("cycle_start_s", record.schedule.cycle_start_s, "s", {}),
                    ("cycle_params", record.schedule.cycle_params, "per column, as named in the schedule",
                     {"names": list(record.schedule.param_names)})):
                arrays[name] = _dataset(f, name, data, units, **attrs)
            sched = f.create_group("schedule")
            arrays["schedule/time_s"] = _dataset(sched, "time_s", record.schedule.time_s, "s")
            arrays["schedule/temperature_C"] = _dataset(sched, "temperature_C", record.schedule.temperature_C, "degC")
            if record.contours:
                group = f.create_group("contours")
                for segment, contour in record.contours.items():
                    arrays[f"contours/{segment}"] = _dataset(group, segment, contour, "m")
            f.attrs["plant"] = record.plant
            f.attrs["format"] = FORMAT
            f.attrs["key"] = record.key
            f.attrs["body_length_m"] = float(record.body_length_m)
            f.attrs["solver_stats"] = json.dumps(record.solver_stats, sort_keys=True)
            f.attrs["settings"] = json.dumps(record.settings, sort_keys=True)
            f.attrs["checksum"] = record_checksum(f, arrays)
            f.flush()
            f.attrs["complete"] = True


def _names(ds: h5py.Dataset) -> tuple[str, ...]:
    return tuple(n.decode() if isinstance(n, bytes) else str(n) for n in ds.attrs.get("names", []))


def read_record(path: str | Path) -> Record:
    """Read a complete record, after checking its checksum and its datasets' shapes.

    Raises
    ------
    RecordError
        If the file is missing, unreadable, of another format or incomplete, if
        its checksum differs from the one recomputed from its contents, or if
        its datasets' shapes do not fit together (the message names the
        dataset and the shapes).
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
            arrays = {}
            f.visititems(lambda name, obj: arrays.__setitem__(name, obj[()])
                         if isinstance(obj, h5py.Dataset) else None)
            stored = f.attrs.get("checksum")
            if stored is None:
                raise RecordError(f"record {path} has no checksum")
            actual = record_checksum(f, arrays)
            if _canonical(stored, "checksum") != actual:
                raise RecordError(f"record {path} fails its checksum (stored {_canonical(stored, 'checksum')}, "
                                  f"computed {actual}): a dataset or attribute was changed or damaged")
            shape_names, param_names = _names(f["shape"]), _names(f["cycle_params"])
            _check_shapes({name: np.shape(a) for name, a in arrays.items()}, len(shape_names), len(param_names),
                          f"record {path}")
            schedule = Schedule(
                time_s=arrays["schedule/time_s"],
                temperature_C=arrays["schedule/temperature_C"],
                cycle_start_s=arrays["cycle_start_s"],
                cycle_params=arrays["cycle_params"],
                param_names=param_names,
            )
            contours = {name.split("/", 1)[1]: a for name, a in arrays.items() if name.startswith("contours/")}
            return Record(
                plant=str(f.attrs["plant"]),
                time_s=arrays["time_s"],
                temperature_C=arrays["temperature_C"],
                shape=arrays["shape"],
                shape_names=shape_names,
                shape_units=str(f["shape"].attrs["units"]),
                pose=arrays["pose"],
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
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise RecordError(f"record {path} is unreadable or corrupt: {exc}") from exc
