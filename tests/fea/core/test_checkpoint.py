"""Checkpoints (fea/core/checkpoint.py): a safe container, exact round trips, damaged and foreign files refused."""

import io
import json
import logging
import os
import pickle
import shlex
import zipfile

import numpy as np
import pytest

from fea.core import checkpoint
from fea.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

FINGERPRINT = "f" * 64


def _state(rng):
    """A state shaped like the integrator's (fea/fem/stepping.py) with the crawler's additions."""
    observations = [(rng.normal(size=2), rng.normal(size=3),
                     {"A": rng.normal(size=(7, 2)), "B": rng.normal(size=(5, 2))}, np.float64(1.0 + 0.01 * i))
                    for i in range(6)]
    return {"U": rng.normal(size=40), "U_before": None, "t_s": 7200.0, "dt_s": 0.1 + 0.2, "dt_last_s": None,
            "out_index": 6, "observations": observations,
            "stats": {"steps": 41, "newton_iterations": 97, "smallest_step_s": float("inf"), "rejected_error": 0},
            "anchor": rng.normal(size=(3, 2)), "step_log": [(0.0, 1e-3, 0.5, -2.0), (60.0, 2e-3, 0.25, -1.5)],
            "odd": {"flag": True, "name": "x", "nan": float("nan"), "big": 2 ** 70, "i32": np.arange(4, dtype=np.int32),
                    "c": np.array([1 + 2j]), "mask": np.array([True, False]), "empty": np.zeros((3, 0)),
                    "scalar": np.int64(-3), "zero_d": np.array(2.5), "fortran": np.asfortranarray(np.eye(3)[:, :2])}}


def _same(a, b, where="state"):
    """Equal values of equal types, arrays to the bit."""
    assert type(a) is type(b), (where, type(a), type(b))
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), where
        assert b.flags.writeable and b.flags.owndata, where  # the integrator may modify what it resumes from
    elif isinstance(a, np.generic):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), where
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, where


def test_round_trip_gives_the_same_types_and_bits(tmp_path, rng):
    state = _state(rng)
    save_checkpoint(tmp_path / "k.ckpt", FINGERPRINT, state)
    back = load_checkpoint(tmp_path / "k.ckpt", FINGERPRINT)
    _same(state, back)
    assert back["dt_s"] == 0.30000000000000004  # the float's every bit
    with np.load(tmp_path / "k.ckpt", allow_pickle=False) as npz:  # an ordinary npz, openable without pickle
        assert sorted(npz.files) == ["blob", "header", "tree"]
        assert json.loads(npz["header"].tobytes())["format"] == checkpoint.FORMAT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.ckpt"]  # no temporary file left


def test_an_unsupported_value_is_refused_by_name_and_nothing_is_written(tmp_path):
    with pytest.raises(CheckpointError, match=r"state\['stats'\]\['when'\]: a value of type object"):
        save_checkpoint(tmp_path / "k.ckpt", FINGERPRINT, {"stats": {"when": object()}})
    with pytest.raises(CheckpointError, match=r"state\['obs'\]\[1\]: arrays of dtype object"):
        save_checkpoint(tmp_path / "k.ckpt", FINGERPRINT, {"obs": [1, np.array([None])]})
    with pytest.raises(CheckpointError, match="dict keys must be str, got 3"):
        save_checkpoint(tmp_path / "k.ckpt", FINGERPRINT, {"stats": {3: 1.0}})
    assert list(tmp_path.iterdir()) == []


class _Payload:
    """Unpickling this runs a shell command that creates ``marker``."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {shlex.quote(str(self.marker))}",)


def test_a_pickle_in_place_of_the_checkpoint_is_never_executed(tmp_path, caplog):
    control = tmp_path / "control"
    pickle.loads(pickle.dumps(_Payload(control)))
    assert control.exists()  # the payload is live: unpickling it does run the command

    marker = tmp_path / "marker"
    path = tmp_path / "k.ckpt"
    # the old format: a pickle of the header and state, here with the payload as the state
    path.write_bytes(pickle.dumps({"format": checkpoint.FORMAT, "fingerprint": FINGERPRINT,
                                   "state": _Payload(marker)}))
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    # an npz whose members are object arrays holding the payload (np.savez pickles them)
    with open(path, "wb") as fh:
        np.savez(fh, header=np.array([_Payload(marker)], dtype=object), tree=np.array([_Payload(marker)], dtype=object),
                 blob=np.array([_Payload(marker)], dtype=object))
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert not marker.exists()
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 2 and all(str(path) in w and "starting from the beginning" in w for w in warnings)
    assert "expected uint8 bytes" in warnings[1]


def _members(path):
    with zipfile.ZipFile(path) as archive:
        return {i.filename: archive.read(i) for i in archive.infolist()}


def _rezip(path, members, compression=zipfile.ZIP_STORED):
    with open(path, "wb") as fh, zipfile.ZipFile(fh, "w", compression=compression) as archive:
        for name, data in members.items():
            archive.writestr(name, data)


def _npy(data: bytes) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.frombuffer(data, dtype=np.uint8))
    return buf.getvalue()


def _payload(member: bytes) -> bytes:
    return np.lib.format.read_array(io.BytesIO(member)).tobytes()


@pytest.mark.parametrize("where", ["blob", "tree", "header"])
def test_a_flipped_byte_makes_the_load_return_none(tmp_path, rng, caplog, where):
    path = tmp_path / "k.ckpt"
    save_checkpoint(path, FINGERPRINT, _state(rng))
    raw = bytearray(path.read_bytes())
    member = _members(path)[f"{where}.npy"]
    fh = io.BytesIO(member)
    np.lib.format.read_magic(fh)
    np.lib.format.read_array_header_1_0(fh)
    raw[raw.index(member) + fh.tell() + 5] ^= 0x01  # one bit of the member's payload, after its .npy header
    path.write_bytes(bytes(raw))
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert len(caplog.records) == 1 and str(path) in caplog.records[0].getMessage()


def test_a_consistent_archive_with_changed_contents_fails_the_checksum(tmp_path, rng, caplog):
    path = tmp_path / "k.ckpt"
    save_checkpoint(path, FINGERPRINT, _state(rng))
    members = _members(path)
    blob = bytearray(_payload(members["blob.npy"]))
    blob[0] ^= 0x80  # the sign of U[0]: the zip's own CRCs are recomputed, only the checksum can tell
    _rezip(path, {**members, "blob.npy": _npy(bytes(blob))})
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert "fails its checksum" in caplog.text
    # a changed tree (an array reference pointing elsewhere) too
    save_checkpoint(path, FINGERPRINT, {"a": np.arange(3.0), "b": np.arange(3.0) + 10})
    members = _members(path)
    tree = _payload(members["tree.npy"]).replace(b',0]', b',32]', 1)
    _rezip(path, {**members, "tree.npy": _npy(tree)})
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert "fails its checksum" in caplog.text


def test_compressed_members_and_oversized_arrays_are_refused_before_allocation(tmp_path, caplog):
    path = tmp_path / "k.ckpt"
    save_checkpoint(path, FINGERPRINT, {"U": np.zeros(1000)})
    _rezip(path, _members(path), compression=zipfile.ZIP_DEFLATED)
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert "compressed members" in caplog.text
    # a tree that claims an array of 8e15 bytes, with a checksum made to match: refused by its size, not allocated
    tree = json.dumps({"d": {"U": {"a": ["<f8", [10 ** 15], 0]}}}, separators=(",", ":")).encode()
    header = json.dumps({"format": checkpoint.FORMAT, "fingerprint": FINGERPRINT,
                         "checksum": checkpoint._checksum(FINGERPRINT, tree, b"")}).encode()
    _rezip(path, {"header.npy": _npy(header), "tree.npy": _npy(tree), "blob.npy": _npy(b"")})
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert "8000000000000000 bytes at offset 0 run past the 0-byte blob" in caplog.text


def test_missing_foreign_and_truncated_files(tmp_path, rng, caplog):
    path = tmp_path / "k.ckpt"
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert caplog.records == []  # no checkpoint is the normal case: nothing to say
    save_checkpoint(path, FINGERPRINT, _state(rng))
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, "e" * 64) is None
    assert "belongs to another simulation" in caplog.text
    path.write_bytes(path.read_bytes()[:-100])
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        assert load_checkpoint(path, FINGERPRINT) is None
    assert "is unreadable" in caplog.text
