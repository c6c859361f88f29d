"""Atomic file writes: a file is either its old self (or absent) or complete, never half.

One writer for the whole package (results, figures, replays, scenarios), and the one
conversion of results to plain JSON data (:func:`json_ready`): the content goes
to a temporary file beside the target, then ``os.replace`` renames it over the target. The
file gets the permissions any newly created file would (``0666 & ~umask``, 0644 under the
usual umask 022), not the 0600 of a temporary file.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .interrupts import deferred_signals

__all__ = ["atomic_path", "atomic_write_text", "creation_mode", "json_ready"]


def creation_mode() -> int:
    """Permission bits a new file gets under the current umask (``0o666 & ~umask``)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary file is hidden (``.<name>.<random><suffix>``), lives in the target's
    folder (a rename never crosses file systems) and is removed on any exception,
    KeyboardInterrupt included. An error names ``path``, never the temporary file.

    Raises:
        IsADirectoryError: ``path`` is an existing folder.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "Is a directory (give a file name)", str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = None
    try:
        # Signals wait while the temporary file is created or removed: an interrupt in
        # between would leave it behind (uwrctl_pin.interrupts).
        with deferred_signals():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp",
                                       dir=path.parent)
            os.close(fd)
        try:
            yield Path(tmp)
            os.chmod(tmp, creation_mode())
            os.replace(tmp, path)
        except OSError as exc:  # name the user's path, not the temporary file
            if exc.filename in (tmp, str(tmp)) or exc.filename2 in (str(path),):
                raise type(exc)(exc.errno, exc.strerror, str(path)) from None
            raise
    finally:
        if tmp is not None:
            with deferred_signals(), contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def json_ready(value: Any) -> Any:
    """``value`` as plain JSON data.

    Mappings become dicts (string keys), tuples and arrays lists, numpy scalars Python ones,
    and non-finite floats None (JSON has no inf or NaN; JavaScript's JSON.stringify writes
    null too).
    """
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.floating | np.integer | np.bool_):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
