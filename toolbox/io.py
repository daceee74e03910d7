"""Atomic output: every file the toolbox writes goes through :func:`atomic_write`.

The writer fills a temporary file in the target's own directory, which is then
renamed over the target (``os.replace``, atomic on POSIX and Windows).  A run
that is interrupted, killed or fails while writing leaves the previous file, if
any, untouched, and never a half-written one.  :func:`check_out_path` checks an
output path before any computation starts.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable

from .errors import ToolboxInputError

__all__ = ["atomic_write", "check_out_path", "check_out_dir"]


def atomic_write(path, writer: Callable[[Path], None]) -> Path:
    """Write ``path`` atomically: ``writer(tmp)`` writes a temporary sibling, renamed into place.

    Parameters
    ----------
    path : str or Path
        The final file.  Its directory must exist.
    writer : callable
        ``writer(tmp_path)`` writes the whole file at ``tmp_path`` (a path in the same
        directory, with the same suffix, so writers that pick a format by suffix still work).

    Returns
    -------
    Path
        ``path``.  On any exception (also KeyboardInterrupt) the temporary file is removed
        and ``path`` is as it was.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".part{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        writer(tmp)
        # mkstemp creates 0600; give the file the mode a plain open() would (0666 less the umask)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _writable_dir(d: Path, field: str) -> None:
    probe = d
    while not probe.exists():  # the nearest existing ancestor decides
        probe = probe.parent
    if not probe.is_dir():
        raise ToolboxInputError(field, f"{str(d)!r} is under {str(probe)!r}, a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ToolboxInputError(field, f"directory {str(probe)!r} is not writable")


def check_out_path(path, field: str = "--out", suffix: str | None = None) -> Path:
    """The file a command will write at ``path``, checked before any computation.

    The parent directory may be missing (it is created) but must not be under a regular
    file and its nearest existing ancestor must be writable; ``path`` must not be a
    directory.  With ``suffix`` (e.g. ``".npz"``) a path lacking it raises naming
    ``field``, so the file written is exactly the one named.
    """
    p = Path(path)
    if str(path) == "" or p.name == "":
        raise ToolboxInputError(field, "must name a file")
    if p.is_dir():
        raise ToolboxInputError(field, f"{str(p)!r} is a directory; name a file")
    if suffix is not None and p.suffix != suffix:
        raise ToolboxInputError(field, f"must end in {suffix} (the file written is NPZ), got {str(p)!r}")
    _writable_dir(p.parent if str(p.parent) else Path("."), field)
    if p.exists() and not os.access(p, os.W_OK):
        raise ToolboxInputError(field, f"{str(p)!r} is not writable")
    return p


def check_out_dir(path, field: str = "--out") -> Path:
    """An output directory, checked before any computation: not a file, not under a file, writable."""
    p = Path(path)
    if str(path) == "":
        raise ToolboxInputError(field, "must name a directory")
    if p.exists() and not p.is_dir():
        raise ToolboxInputError(field, f"{str(p)!r} is a file, not a directory")
    _writable_dir(p, field)
    return p
