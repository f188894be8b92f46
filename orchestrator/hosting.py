"""Hosting Python FMUs in this process: unpacked folders that stay, modules that go.

Python FMUs (pythonfmu) import their script and the packages they vendor from
the folder the host unpacked them into.  Hosts that delete that folder with
the instance (fmpy.simulate_fmu, fmpy's SSP runner, libcosim) leave the modules in ``sys.modules`` pointing at a folder that is gone, and
the next FMU of the same code that needs a submodule not imported yet fails
(``ModuleNotFoundError`` at instantiate; measured with FMUs that share a
vendored package).  Two remedies, used by :mod:`orchestrator.cosim` and
:mod:`orchestrator.crosscheck`:

* :func:`extracted`: unpack an FMU into a folder that lives as long as the
  process (for hosts that take an unpacked folder);
* :func:`forget_fmu_modules`: after a run, drop the FMU modules it imported
  from folders that are not kept.

The one registry of unpacked folders (:func:`unpacked`, :func:`release_unpacked`) is
also the master's (:mod:`orchestrator.units`): an FMU is unpacked once per process and
version of its file, whoever hosts it; likewise its model description is parsed once
per process and version (:func:`model_description`: a sweep's points share their FMUs).  A model
description is validated (fmpy's XSD schema and checks) unless its FMU carries the mark
of a builder that generated it (:data:`GENERATED_SUFFIX`).
"""
from __future__ import annotations

import atexit
import collections
import logging
import os
import re
import shutil
import sys
import threading
import zipfile
from pathlib import Path

import fmpy

# the messages of a run go to the master's logger, whichever module sends them
LOG = logging.getLogger("orchestrator.master")

#: Names of the modules an FMU imports from its unpacked folder: a name with a
#: 10-hex-digit content hash (the FMU script ``<name>_<hash>``, a vendored
#: package ``<package>_<hash>`` and its submodules), as FMUs built with hashed
#: module names (so that different builds never share a module) have them.
FMU_MODULE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*_[0-9a-f]{10}(\..*)?$")

def extracted(fmu) -> str:
    """The FMU unpacked into a folder that lives as long as the process (the folder the
    master's runs use too: :func:`unpacked`, never released here).

    Work-around for the hazard above: FMUs of one code version share a
    vendored package; the first FMU loaded in a process imports it from *its*
    unpacked folder, and a host that deletes that folder and then loads
    another FMU needing a not yet imported submodule fails at instantiate.
    """
    return unpacked(Path(fmu))


def forget_fmu_modules(before) -> None:
    """Drop the FMU modules a finished run imported into this process.

    ``before``: the names in ``sys.modules`` before the run.  Only modules
    that were not there before, whose names match :data:`FMU_MODULE` and that
    do not live in a folder this process keeps (:func:`unpacked`) are dropped; no
    instance of them is alive any more.
    """
    with _UNPACKED_LOCK:
        kept = tuple(str(Path(entry[0])) for entry in _UNPACKED.values())
    for name in [m for m in sys.modules if m not in before and FMU_MODULE.match(m)]:
        f = getattr(sys.modules[name], "__file__", None) or ""
        if not (kept and f.startswith(kept)):
            del sys.modules[name]


# --------------------------------------------------------------------------
# parsed model descriptions, reused within a process
# --------------------------------------------------------------------------
_DESCRIPTIONS: collections.OrderedDict = collections.OrderedDict()
_DESCRIPTIONS_MAX = 64       # the FMU files of a few sweep points (~0.3 MB each)


#: The mark a builder leaves beside an FMU it generated (``<name>.fmu.generated``: the
#: size and modification time, ns, of the file as written, ``"<size> <mtime_ns>"``): the
#: builder's model descriptions are validated by its tests with fmpy's validator, so the
#: schema check (about 3/4 of the parse; a sweep point parses two new native FMUs) is
#: skipped for a file that is still the one it wrote.  Every other FMU (foreign, copied,
#: changed since) is validated.
GENERATED_SUFFIX = ".fmu.generated"


def _version(path: Path):
    st = path.stat()
    return (str(path.resolve()), st.st_size, st.st_mtime_ns)


def generated_here(path, version=None) -> bool:
    """Whether the FMU at ``path`` carries its builder's mark (:data:`GENERATED_SUFFIX`)
    for its present size and modification time."""
    path = Path(path)
    size, mtime = (version or _version(path))[1:]
    try:
        return path.with_suffix(GENERATED_SUFFIX).read_text().split() == [str(size),
                                                                          str(mtime)]
    except OSError:
        return False


def model_description(path):
    """``fmpy.read_model_description`` of the FMU at ``path``, parsed once per process and
    version of the file (size, mtime) and shared: read it, never change it.  Validated
    unless the file carries its builder's mark (:func:`generated_here`)."""
    key = _version(Path(path))
    with _UNPACKED_LOCK:
        md = _DESCRIPTIONS.get(key)
        if md is not None:
            _DESCRIPTIONS.move_to_end(key)
            return md
    md = fmpy.read_model_description(str(path), validate=not generated_here(path, key))
    with _UNPACKED_LOCK:
        _DESCRIPTIONS[key] = md
        while len(_DESCRIPTIONS) > _DESCRIPTIONS_MAX:
            _DESCRIPTIONS.popitem(last=False)
    return md


# --------------------------------------------------------------------------
# unpacked FMUs, reused within a process
# --------------------------------------------------------------------------
_UNPACKED: dict = {}      # (path, size, mtime) -> [folder, instances using it, owner pid]
_UNPACKED_LOCK = threading.Lock()
#: folders of FMUs without Python that no instance uses are kept for the next run, at most
#: this many per process (the least recently used removed first): a native sweep's points
#: each bring new FMUs, whose folders (8 MB of operators for the stations basis) otherwise
#: stayed until the worker's exit and were removed then, a serial 0.1-0.4 s at the end of
#: the sweep.  A Python FMU's folder stays (its modules may be imported from it: above)
_UNPACKED_KEEP = 8
_NO_PYTHON: set = set()   # the keys of _UNPACKED whose FMU has no Python module


def unpacked(path: Path) -> str:
    """The unpacked folder of the FMU at ``path``, extracted once per process and
    version of the file (size, mtime) and shared by the instances that use it; see
    :func:`release_unpacked`.  A sweep's worker unpacks each FMU once for all its
    points (a forked worker uses its parent's folders).  Of the folders no instance uses,
    the :data:`_UNPACKED_KEEP` most recently used are kept, the older removed; a process
    removes the rest of what it unpacked when it exits (also a multiprocessing worker)."""
    key = _version(path)
    with _UNPACKED_LOCK:
        entry = _UNPACKED.get(key)
        if entry is not None and not Path(entry[0]).is_dir():
            entry = None
        if entry is None:
            for old in [k for k in _UNPACKED if k[0] == key[0] and k != key]:
                _drop(old)           # an older version of the same file
            entry = [_extract(path), 0, os.getpid()]
            _finalize_here()
            if not _has_python(path):
                _NO_PYTHON.add(key)
        _UNPACKED.pop(key, None)
        _UNPACKED[key] = entry       # the most recently used last
        entry[1] += 1
        idle = [k for k, e in _UNPACKED.items() if e[1] == 0 and k in _NO_PYTHON]
        for old in idle[:max(0, len(idle) - _UNPACKED_KEEP)]:
            _drop(old)
        return entry[0]


#: the binaries folders this process can load (FMI 2 and FMI 3 names)
_HOST_BINARIES = tuple(f"binaries/{p}/" for p in (fmpy.platform, fmpy.platform_tuple))


def _host_member(name: str) -> bool:
    """Whether ``name`` (an FMU member) is unpacked: all but the binaries of other
    platforms (a native FMU carries five; inflating them was ~10 % of its unpacking)."""
    return not name.startswith("binaries/") or name.startswith(_HOST_BINARIES)


def _extract(path: Path) -> str:
    try:
        return fmpy.extract(str(path), include=_host_member)
    except TypeError:                     # an fmpy without the filter: every member
        return fmpy.extract(str(path))


def _has_python(path: Path) -> bool:
    """Whether the FMU at ``path`` carries Python modules (a pythonfmu FMU)."""
    try:
        with zipfile.ZipFile(path) as zf:
            return any(n.endswith(".py") for n in zf.namelist())
    except (OSError, zipfile.BadZipFile):
        return True


def release_unpacked(folder: str) -> None:
    """One instance less uses ``folder`` (it stays for the next run of the process)."""
    with _UNPACKED_LOCK:
        for entry in _UNPACKED.values():
            if entry[0] == folder:
                entry[1] = max(0, entry[1] - 1)


def _drop(key):
    folder, users, owner = _UNPACKED[key]
    if users == 0:
        if owner == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)
        del _UNPACKED[key]
        _NO_PYTHON.discard(key)


def _remove_unpacked():
    """Remove the folders this process unpacked (not those a forked parent owns)."""
    for key, (folder, _, owner) in list(_UNPACKED.items()):
        if owner == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)
            del _UNPACKED[key]


atexit.register(_remove_unpacked)
_FINALIZED_IN = set()          # pids with the multiprocessing finalizer registered


def _finalize_here():
    """Register the removal as a multiprocessing finalizer in this process: a pool worker
    leaves by os._exit after its finalizers, without atexit (and a forked child starts
    with the registry cleared)."""
    if os.getpid() in _FINALIZED_IN:
        return
    _FINALIZED_IN.add(os.getpid())
    try:
        from multiprocessing import util
        util.Finalize(None, _remove_unpacked, exitpriority=0)
    except Exception as exc:        # pragma: no cover - no multiprocessing
        LOG.debug("no multiprocessing finalizer for the unpacked FMUs: %s", exc)
