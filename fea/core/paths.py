"""Checks of command-line file and folder arguments, before any work is done.

Each check raises a :class:`PathError` (a ``ValueError``) on one line that
names the option and the path, so the CLIs exit with status 2 (bad input)
instead of a traceback after the computation.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["PathError", "MAX_INPUT_BYTES", "check_input_file", "check_output_file", "check_output_folder",
           "describe_os_error", "read_text_input"]

MAX_INPUT_BYTES = 64 << 20
"""Largest text input (config, settings, schedule, samples) read, bytes: parsed JSON or YAML takes several
times its text in memory, and the largest file a main job writes for itself is well under 1 MiB."""


class PathError(ValueError):
    """A file or folder given on the command line cannot be used; the message names the path."""


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` (or ``path`` itself) that exists, as seen by ``lstat``."""
    current = path
    while not os.path.lexists(current):
        if current.parent == current:
            break
        current = current.parent
    return current


def _check_writable_folder(option: str, path: Path, folder: Path) -> None:
    """Try to create (and remove) a file in ``folder``, the nearest existing ancestor of ``path``."""
    if not folder.is_dir():
        raise PathError(f"{option} {path}: {folder} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".gelcrawl-probe.", dir=folder)
    except OSError as exc:
        raise PathError(f"{option} {path}: cannot write in folder {folder} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_file(path: str | Path, option: str) -> Path:
    """Check that ``path`` can be written as a file (created with its folders, or replaced).

    Parameters
    ----------
    path : str or Path
    option : str
        The command-line option, e.g. ``"--out"``, for the message.

    Returns
    -------
    Path

    Raises
    ------
    PathError
        If ``path`` is a folder or another non-file, if an ancestor is a file,
        or if its folder cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise PathError(f"{option} {path} is a folder; expected a file path")
    if os.path.lexists(path) and not path.is_file():
        raise PathError(f"{option} {path} exists and is not a regular file")
    parent = path.parent if str(path.parent) else Path(".")
    _check_writable_folder(option, path, _existing_ancestor(parent))
    return path


def check_output_folder(path: str | Path, option: str) -> Path:
    """Check that ``path`` is a folder, or can be created as one, and can be written.

    Raises
    ------
    PathError
        If ``path`` or an ancestor is a file, or the folder cannot be written.
    """
    path = Path(path)
    _check_writable_folder(option, path, _existing_ancestor(path))
    return path


def check_cache_folder(path: str | Path, option: str) -> Path:
    """Check that ``path`` is a folder that can be read, or can be created as one.

    An existing folder need not be writable: a read-only cache serves its
    hits, and only a miss would be stored (:class:`fea.cache.SimulationCache`
    then computes it without storing it).

    Returns
    -------
    Path

    Raises
    ------
    PathError
        If ``path`` is a file, if an existing folder cannot be read and entered,
        or if a missing one cannot be created.
    """
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise PathError(f"{option} {path}: {path} is a file, not a folder")
    if path.is_dir():
        if not os.access(path, os.R_OK | os.X_OK):
            raise PathError(f"{option} {path}: the folder cannot be read")
        return path
    return check_output_folder(path, option)


def check_input_file(path: str | Path, option: str) -> Path:
    """Check that ``path`` is an existing, readable regular file.

    Raises
    ------
    PathError
        If it is missing, a folder or cannot be opened.
    """
    path = Path(path)
    if not path.exists():
        raise PathError(f"{option} {path}: file not found")
    if path.is_dir():
        raise PathError(f"{option} {path} is a folder; expected a file")
    try:
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise PathError(f"{option} {path}: cannot be read ({exc.strerror or exc})") from None
    return path


def describe_os_error(exc: OSError) -> str:
    """One line naming the path(s) of an ``OSError``: ``"<path>: <reason>"``."""
    reason = exc.strerror or str(exc)
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    return f"{' -> '.join(names)}: {reason}" if names else reason


def read_text_input(path: str | Path, what: str, kind: str, error: type) -> str:
    """The text of an input file; every file problem becomes one ``error`` line naming the path.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for the message ("schedule file", "config file").
    kind : str
        Its format, for the message ("YAML", "JSON").
    error : type
        The ValueError subclass to raise.
    """
    path = Path(path)
    try:
        size = path.stat().st_size if path.is_file() else 0
        if size > MAX_INPUT_BYTES:
            raise error(f"{what} {path} holds {size} bytes; input files of at most {MAX_INPUT_BYTES} bytes "
                        f"({MAX_INPUT_BYTES >> 20} MiB) are read")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise error(f"{what} {path} is a folder, not a {kind} file") from None
    except OSError as exc:
        raise error(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    try:
        if b"\0" in raw:
            raise UnicodeDecodeError("utf-8", raw, raw.index(b"\0"), raw.index(b"\0") + 1, "NUL byte")
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is binary, not a {kind} text file (byte {exc.start})") from None
