"""Files that must never be torn: write to a temporary file beside the target, fsync, rename.

A kill at any moment leaves either the old file or the new one, never half of either.
The file gets `mode` (0644 by default; 0600 for keys: the temporary file is private from the start).
"""

from __future__ import annotations

import os
import tempfile


def atomic_write(path: str, data: bytes | str, mode: int = 0o644, durable: bool = True) -> None:
    atomic_write_with(path, lambda f: f.write(data.encode("utf-8") if isinstance(data, str) else data), mode,
                      durable)


def atomic_write_with(path: str, write, mode: int = 0o644, durable: bool = True) -> None:
    """The same, for a writer: `write(f)` fills the binary file object `f` (e.g. numpy's savez).
    `durable=False` skips the fsync (still never a torn file): for a file read at once and dropped."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=directory)  # 0600
    try:
        if mode != 0o600:
            os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            write(f)
            if durable:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
