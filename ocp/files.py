"""Writing a user's file whole: the new content goes to a temporary file beside it, which is then renamed
over it, so that a reader (or an interrupted run) never sees half a file and an old file survives a failed
write.  The renamed file has the permissions the user's file had, or those of a new file (0o666 less the
umask), not the owner-only ones of a temporary file."""

from __future__ import annotations

import contextlib
import functools
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO


@functools.lru_cache(maxsize=1)
def _new_file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def staged(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write to; renamed over ``path`` when the block ends
    without an exception, removed otherwise.

    Parameters
    ----------
    path : str or Path
        The file to write; its folder must exist.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=path.parent)
    except OSError as exc:   # named by the user's file, not by the temporary one it could not create
        raise OSError(exc.errno, f"cannot write a file in {path.parent} ({exc.strerror or exc})", str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        mode = stat.S_IMODE(os.stat(path).st_mode) if path.exists() else _new_file_mode()
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


@contextlib.contextmanager
def replaced(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """:func:`staged`, with the temporary file open in ``mode``.

    Parameters
    ----------
    path : str or Path
        The file to write.
    mode : {"w", "wb"}, optional
        Text or binary.
    """
    with staged(path) as tmp, open(tmp, mode) as fh:
        yield fh
