"""Files that are never half-written: write to a temporary file beside, then move in place.

A kill during a write leaves the previous file (or none) and at most a
``.<name>.<pid>.partial`` file beside it, never a truncated file that opens
without error: :func:`os.replace` is atomic within one file system.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success move it to ``path``.

    The caller writes the temporary path completely (any writer: numpy,
    xarray, matplotlib, zipfile).  On an exception the temporary file is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding=encoding)
    return Path(path)
