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
    removed and ``path`` is left as it was.  A writer that fails with an error of
    its own (netCDF's "HDF error" on a full disk) is asked of the file system: when a
    small write in the same folder fails too (:func:`probe_folder`), that
    :class:`OSError` is raised instead, naming ``path`` (the cause a user can fix); an
    OSError of a write that names no file (a full disk, a file-size limit) is raised
    naming ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as err:
        fs = None
        if isinstance(err, Exception) and not isinstance(err, OSError):
            try:                 # asked while the partial file still takes its space
                probe_folder(path.parent)
            except OSError as probe_err:
                fs = probe_err
        with contextlib.suppress(OSError):
            tmp.unlink()
        if fs is not None:
            raise OSError(fs.errno, fs.strerror, str(path)) from err
        if isinstance(err, OSError) and err.filename is None:    # a write(): name the file
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding=encoding)
    return Path(path)


def probe_folder(folder) -> Path:
    """Create ``folder`` (and its parents) and write, flush and remove a small file in it.

    Whatever would stop a later write (a read-only file system, no permission, a full
    disk, a path longer than the file system allows, a file or a dangling link where a
    folder is expected) raises its :class:`OSError` here, before any work, the path
    named in it.  Returns the folder.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    probe = folder / f".probe.{os.getpid()}"
    try:
        with open(probe, "wb") as fh:
            fh.write(b"\0" * 4096)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as err:          # the folder is what the caller names
        raise OSError(err.errno, err.strerror, str(folder)) from None
    finally:
        with contextlib.suppress(OSError):
            probe.unlink()
    return folder
