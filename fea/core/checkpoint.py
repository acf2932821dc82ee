"""Checkpoints of a running simulation: its integrator state once per cycle, so a killed job resumes.

A checkpoint is one file beside the cache entry it will become
(``<key>.ckpt``), written atomically (:func:`fea.core.atomic.atomic_path`).
It is an uncompressed NumPy ``.npz`` (a zip archive of ``.npy`` members;
``np.load(path, allow_pickle=False)`` opens it for inspection) with three
``uint8`` members:

``header``
    UTF-8 JSON: ``format``, ``fingerprint`` (:func:`simulation_fingerprint`)
    and ``checksum``.
``tree``
    UTF-8 JSON of the state with every array replaced by a reference
    (dtype, shape and offset into ``blob``); see :func:`save_checkpoint` for
    the node types.
``blob``
    Every array's bytes (C order), one after the other.

``checksum`` is the SHA-256 of the format, the fingerprint, the tree JSON
and the blob; the tree holds every array's dtype and shape, so the checksum
covers each array's dtype, shape and bytes.

Nothing in the file is ever unpickled: the state is rebuilt from JSON and raw
bytes of plain numeric dtypes only. :func:`load_checkpoint` checks the
container (exactly these three members, stored uncompressed, their sizes
within the file's), the format, the fingerprint and the checksum before it
decodes the state. A file that fails any check or cannot be read (a truncated
file, another simulation's checkpoint, a pickle put in its place) is treated
as absent: one warning line, and the run starts from the beginning, so a
stale or damaged checkpoint costs a restart, never a wrong record.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from fea.core.atomic import atomic_path
from fea.core.schedule import Schedule

__all__ = ["simulation_fingerprint", "save_checkpoint", "load_checkpoint", "CheckpointError", "FORMAT"]

log = logging.getLogger(__name__)

# 2: the crawler no longer saves its cured axis (derived); 3: npz of JSON and raw array bytes instead of a pickle
FORMAT = "gelcrawl-checkpoint/3"

_MEMBERS = ("header", "tree", "blob")
# plain numeric dtypes only: an object, void or structured dtype could not be rebuilt from raw bytes safely
_KINDS = frozenset("biufc")
_ALIGN = 16  # each array starts at a multiple of this many bytes of the blob


class CheckpointError(ValueError):
    """A checkpoint cannot be written (a value of an unsupported type) or is damaged; the message says where."""


def simulation_fingerprint(plant: str, settings: dict, schedule: Schedule) -> str:
    """SHA-256 of the plant name and revision, its full settings and the schedule (what the state depends on)."""
    from fea.plants.registry import get_plant  # deferred: the registry imports the crawler, which imports this module

    doc = json.dumps({"plant": plant, "revision": get_plant(plant).revision, "settings": settings,
                      "schedule": schedule.to_json_dict(), "format": FORMAT}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(doc.encode()).hexdigest()


def _checksum(fingerprint: str, tree: bytes, blob: bytes | memoryview) -> str:
    digest = hashlib.sha256()
    for part in (FORMAT.encode(), fingerprint.encode(), tree, blob):
        digest.update(len(part).to_bytes(8, "little"))  # length-prefixed: no two splits hash alike
        digest.update(part)
    return digest.hexdigest()


class _Encoder:
    """Turns a state into a JSON tree and one byte blob (see :func:`save_checkpoint`)."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0

    def _put(self, array: np.ndarray, where: str) -> list:
        if array.dtype.kind not in _KINDS:
            raise CheckpointError(f"checkpoint state {where}: arrays of dtype {array.dtype} cannot be saved "
                                  f"(numeric dtypes only)")
        data = np.ascontiguousarray(array).tobytes()
        pad = -self.size % _ALIGN
        if pad:
            self.parts.append(b"\0" * pad)
        offset = self.size + pad
        self.parts.append(data)
        self.size = offset + len(data)
        return [array.dtype.str, list(array.shape), offset]

    def encode(self, value: Any, where: str = "state") -> Any:
        if value is None or isinstance(value, (bool, str)):
            return value
        if isinstance(value, np.ndarray):
            return {"a": self._put(value, where)}
        if isinstance(value, np.generic):  # a NumPy scalar comes back as one, of its own dtype
            dtype, _, offset = self._put(np.asarray(value), where)
            return {"s": [dtype, offset]}
        if isinstance(value, (int, float)):
            return value
        if isinstance(value, tuple):
            return {"t": [self.encode(v, f"{where}[{i}]") for i, v in enumerate(value)]}
        if isinstance(value, list):
            return [self.encode(v, f"{where}[{i}]") for i, v in enumerate(value)]
        if isinstance(value, dict):
            bad = [k for k in value if not isinstance(k, str)]
            if bad:
                raise CheckpointError(f"checkpoint state {where}: dict keys must be str, got {bad[0]!r}")
            return {"d": {k: self.encode(v, f"{where}[{k!r}]") for k, v in value.items()}}
        raise CheckpointError(f"checkpoint state {where}: a value of type {type(value).__name__} cannot be saved")


def _decode(node: Any, blob: memoryview, where: str = "state") -> Any:
    """Rebuild the state from its tree; raise :class:`CheckpointError` on anything :class:`_Encoder` cannot write."""
    if node is None or isinstance(node, (bool, int, float, str)):
        return node
    if isinstance(node, list):
        return [_decode(v, blob, f"{where}[{i}]") for i, v in enumerate(node)]
    if not (isinstance(node, dict) and len(node) == 1):
        raise CheckpointError(f"checkpoint tree {where}: unexpected node {str(node)[:80]}")
    (tag, body), = node.items()
    if tag == "t" and isinstance(body, list):
        return tuple(_decode(v, blob, f"{where}[{i}]") for i, v in enumerate(body))
    if tag == "d" and isinstance(body, dict):
        return {k: _decode(v, blob, f"{where}[{k!r}]") for k, v in body.items()}
    if tag == "a" and isinstance(body, list) and len(body) == 3:
        return _array(body[0], body[1], body[2], blob, where)
    if tag == "s" and isinstance(body, list) and len(body) == 2:
        return _array(body[0], [], body[1], blob, where)[()]
    raise CheckpointError(f"checkpoint tree {where}: unexpected node {str(node)[:80]}")


def _array(dtype: Any, shape: Any, offset: Any, blob: memoryview, where: str) -> np.ndarray:
    try:
        dtype = np.dtype(str(dtype))
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint tree {where}: bad dtype {dtype!r}") from exc
    if dtype.kind not in _KINDS:
        raise CheckpointError(f"checkpoint tree {where}: dtype {dtype} is not a plain numeric dtype")
    if not (isinstance(shape, list) and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                            for s in shape)):
        raise CheckpointError(f"checkpoint tree {where}: bad shape {shape!r}")
    if not (isinstance(offset, int) and not isinstance(offset, bool) and offset >= 0):
        raise CheckpointError(f"checkpoint tree {where}: bad offset {offset!r}")
    nbytes = math.prod(shape) * dtype.itemsize  # Python integers: a crafted shape cannot overflow
    if offset + nbytes > len(blob):
        raise CheckpointError(f"checkpoint tree {where}: {nbytes} bytes at offset {offset} run past the "
                              f"{len(blob)}-byte blob")
    return np.frombuffer(blob, dtype=dtype, count=math.prod(shape), offset=offset).reshape(shape).copy()


def save_checkpoint(path: str | Path, fingerprint: str, state: dict) -> None:
    """Write ``state`` with its ``fingerprint`` to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        The checkpoint file (conventionally ``<key>.ckpt``).
    fingerprint : str
        :func:`simulation_fingerprint` of the simulation the state belongs to.
    state : dict
        Nested ``dict`` (str keys), ``list`` and ``tuple`` of ``None``, ``bool``,
        ``int``, ``float``, ``str``, NumPy arrays and scalars of numeric dtypes.
        :func:`load_checkpoint` gives back the same types (tuples as tuples,
        NumPy scalars as NumPy scalars) and bit-identical values.

    Raises
    ------
    CheckpointError
        If ``state`` holds anything else; the message names where (nothing is written).
    """
    encoder = _Encoder()
    tree = json.dumps(encoder.encode(state), separators=(",", ":"), allow_nan=True).encode()
    blob = b"".join(encoder.parts)
    header = json.dumps({"format": FORMAT, "fingerprint": fingerprint,
                         "checksum": _checksum(fingerprint, tree, blob)}, sort_keys=True).encode()
    members = {}
    for name, data in zip(_MEMBERS, (header, tree, blob)):
        npy = io.BytesIO()
        np.lib.format.write_array(npy, np.frombuffer(data, dtype=np.uint8), allow_pickle=False)
        members[f"{name}.npy"] = npy.getbuffer()
    with atomic_path(path) as tmp:
        # what np.savez writes, minus its pickle fallback: every member a 1-D uint8 .npy, stored uncompressed
        with zipfile.ZipFile(tmp, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as archive:
            for name, npy in members.items():
                archive.writestr(name, npy)


def _read_members(path: Path) -> dict[str, bytes]:
    """The three members' bytes, after checking the container; raise on anything unexpected."""
    size = path.stat().st_size
    with zipfile.ZipFile(path) as archive:
        infos = archive.infolist()
        names = sorted(i.filename for i in infos)
        if names != sorted(f"{m}.npy" for m in _MEMBERS):
            raise CheckpointError(f"members {names[:8]}, expected {[f'{m}.npy' for m in _MEMBERS]}")
        if any(i.compress_type != zipfile.ZIP_STORED for i in infos):
            raise CheckpointError("compressed members (a checkpoint is stored uncompressed)")
        if sum(i.file_size for i in infos) > size:
            raise CheckpointError(f"members of {sum(i.file_size for i in infos)} bytes in a file of {size}")
        out = {}
        for info in infos:
            with archive.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                               else np.lib.format.read_array_header_2_0)
                shape, _, dtype = read_header(fh)
                data = fh.read(info.file_size + 1)  # the CRC is checked on reaching the member's end
            if dtype != np.uint8 or len(shape) != 1 or shape[0] != len(data):
                raise CheckpointError(f"member {info.filename}: {dtype} {shape} holding {len(data)} bytes, "
                                      f"expected uint8 bytes")
            out[info.filename[:-4]] = data
    return out


def load_checkpoint(path: str | Path, fingerprint: str) -> dict | None:
    """The state saved at ``path`` for this ``fingerprint``, or ``None``.

    ``None`` for a missing file (silently) and, with one warning line naming
    the path and the reason, for a file that is unreadable, not a checkpoint
    container, of another format, of another simulation (fingerprint) or
    whose checksum fails. The checks come before the state is decoded.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        members = _read_members(path)
        header = json.loads(members["header"])
        if not isinstance(header, dict):
            raise CheckpointError("its header is not a JSON object")
    except Exception as exc:  # a damaged or foreign file of any kind is a restart, not a crash
        log.warning("checkpoint %s is unreadable (%s); starting from the beginning", path, exc)
        return None
    if header.get("format") != FORMAT or header.get("fingerprint") != fingerprint:
        log.warning("checkpoint %s belongs to another simulation or format (format %r); starting from the "
                    "beginning", path, header.get("format"))
        return None
    if header.get("checksum") != _checksum(fingerprint, members["tree"], members["blob"]):
        log.warning("checkpoint %s fails its checksum (damaged); starting from the beginning", path)
        return None
    try:
        state = _decode(json.loads(members["tree"]), memoryview(members["blob"]))
        if not isinstance(state, dict):
            raise CheckpointError(f"the state is a {type(state).__name__}, not a dict")
    except Exception as exc:  # only a bug of the writer gets here: the checksum held
        log.warning("checkpoint %s cannot be decoded (%s); starting from the beginning", path, exc)
        return None
    return state
