"""The project's file IO: atomic writes and JSON reads.

Every result file (JSON, YAML, text, HDF5) is written through
:func:`atomic_path`: a temporary file beside the target, fsynced, then renamed
over it, with the mode an ordinary ``open()`` would give (0666 less the umask).
A reader never sees a half-written file under the target's name:
either the old file (or none) or the complete new one. :func:`write_text_atomic`
and :func:`write_json_atomic` are the text and JSON forms; HDF5 writers open
the temporary path that :func:`atomic_path` yields. ``tests/fea/core/test_atomic.py``
fails if a module of the packages or the workflow scripts writes a file any
other way.
"""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from fea.core.errors import InputFileError
from fea.core.paths import read_text_input

__all__ = ["atomic_path", "write_text_atomic", "write_json_atomic", "read_json"]


@contextmanager
def atomic_path(target: str | Path, mode: int | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success fsync and rename it over ``target``.

    On any exception the temporary file is removed and ``target`` is left untouched.

    Parameters
    ----------
    target : str or Path
    mode : int, optional
        Permission bits of the finished file, less the umask (default 0o666,
        what ``open()`` gives); set before the rename, so the file never
        appears under its name with other bits.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        # mkstemp makes the file owner-only (0600); give it the mode a plain open() would (0666 less the
        # umask), so results on a shared (cluster) file system are readable by the group as usual
        os.chmod(tmp, (0o666 if mode is None else mode) & ~_umask())
        os.replace(tmp, target)
        dir_fd = os.open(target.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    """The process's umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json_atomic(path: str | Path, doc: Any, *, indent: int | None = 2, sort_keys: bool = True) -> None:
    """Write ``doc`` as JSON (one trailing newline) to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
    doc : JSON-serialisable object
    indent : int or None
        ``json.dumps``'s indent; ``None`` writes one line.
    sort_keys : bool
        Sort mapping keys (the default: files that differ only in key order are equal).
    """
    write_text_atomic(path, json.dumps(doc, indent=indent, sort_keys=sort_keys) + "\n")


def read_json(path: str | Path, what: str = "JSON file") -> Any:
    """The JSON document in ``path``.

    Raises
    ------
    InputFileError
        On one line naming ``what`` and the path: missing, a folder, binary,
        too large (:data:`fea.core.paths.MAX_INPUT_BYTES`), invalid JSON or
        nested too deeply to parse.
    """
    text = read_text_input(path, what, "JSON", InputFileError)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(f"{what} {path} is not valid JSON: {exc}") from None
    except RecursionError:
        raise InputFileError(f"{what} {path} nests its JSON too deeply to read") from None
