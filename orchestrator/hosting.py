"""Hosting Python FMUs in this process: unpacked folders that stay, modules that go.

Python FMUs (pythonfmu) import their script and the packages they vendor from
the folder the host unpacked them into.  Hosts that delete that folder with
the instance (fmpy.simulate_fmu, fmpy's SSP runner, libcosim, the master)
leave the modules in ``sys.modules`` pointing at a folder that is gone, and
the next FMU of the same code that needs a submodule not imported yet fails
(``ModuleNotFoundError`` at instantiate; measured with FMUs that share a
vendored package).  Two remedies, used by :mod:`orchestrator.cosim` and
:mod:`orchestrator.crosscheck`:

* :func:`extracted`: unpack an FMU into a folder that lives as long as the
  process (for hosts that take an unpacked folder);
* :func:`forget_fmu_modules`: after a run, drop the FMU modules it imported
  from folders that are not kept.
"""
from __future__ import annotations

import atexit
import re
import shutil
import sys
from pathlib import Path

#: Names of the modules an FMU imports from its unpacked folder: a name with a
#: 10-hex-digit content hash (the FMU script ``<name>_<hash>``, a vendored
#: package ``<package>_<hash>`` and its submodules), as FMUs built with hashed
#: module names (so that different builds never share a module) have them.
FMU_MODULE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*_[0-9a-f]{10}(\..*)?$")

_EXTRACTED = {}


def extracted(fmu) -> str:
    """The FMU unpacked into a folder that lives as long as the process.

    Work-around for the hazard above: FMUs of one code version share a
    vendored package; the first FMU loaded in a process imports it from *its*
    unpacked folder, and a host that deletes that folder and then loads
    another FMU needing a not yet imported submodule fails at instantiate.
    """
    from fmpy import extract
    key = str(Path(fmu).resolve())
    if key not in _EXTRACTED:
        if not _EXTRACTED:
            atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True)
                                     for d in _EXTRACTED.values()])
        _EXTRACTED[key] = extract(key)
    return _EXTRACTED[key]


def forget_fmu_modules(before) -> None:
    """Drop the FMU modules a finished run imported into this process.

    ``before``: the names in ``sys.modules`` before the run.  Only modules
    that were not there before, whose names match :data:`FMU_MODULE` and that
    do not live in a folder kept by :func:`extracted` are dropped; no instance
    of them is alive any more.
    """
    kept = tuple(str(Path(d)) for d in _EXTRACTED.values())
    for name in [m for m in sys.modules if m not in before and FMU_MODULE.match(m)]:
        f = getattr(sys.modules[name], "__file__", None) or ""
        if not (kept and f.startswith(kept)):
            del sys.modules[name]
