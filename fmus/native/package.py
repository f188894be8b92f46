"""Native FMUs: a Python FMU of this toolkit turned into compiled C with baked operators.

:func:`build_native_fmu` reads a Python (pythonfmu) FMU built by :mod:`fmus.build`,
initialises its slave in this process with the given parameters (the same code the Python
FMU runs when its initialisation ends), lowers the slave's operators for the step size h
(:mod:`.lower`) into ``resources/native.bin`` and writes an FMI 2.0 co-simulation FMU
whose binaries are the generic runtime (:mod:`.toolchain`).  Its modelDescription is the
Python FMU's (the same variables, units, min/max, DefaultExperiment), with

- the parameters' start values set to the values the operators are built for; a host
  may set a parameter to that value (a master that sets every parameter), any other
  value is refused with a one-line message naming the parameter and its built value;
- ``needsExecutionTool = false``, ``canHandleVariableCommunicationStepSize = false``
  (the operators are for one h: another step size is refused, naming h), state get/set
  and serialisation;
- the DefaultExperiment's step size h.
"""
from __future__ import annotations

import hashlib
import importlib
import json
import logging
import os
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..build import MODELS, _write_beside, archive_hash
from .lower import NativeError, bind_variables, lower_hydro, lower_structure
from .toolchain import TARGETS, available_platforms, compile_runtime, host_platform, \
    runtime_hash

LOG = logging.getLogger(__name__)
GENERATION_TOOL = "hydroelastic native runtime"


#: the FMUs of :data:`fmus.build.MODELS` that have a native lowering (:mod:`.lower`)
NATIVE_MODELS = ("StructureModal", "StructureFEM", "Hydro")


def _slave_class(model_name: str):
    for cls_name, module, base in MODELS.values():
        if cls_name == model_name and cls_name in NATIVE_MODELS:
            mod = importlib.import_module(f"fmus.{module}")
            return type(cls_name, (getattr(mod, base),), {})
    raise NativeError(f"FMU {model_name!r} has no native FMU (native: "
                      f"{', '.join(NATIVE_MODELS)}): use the Python FMUs (--fmus python)")


def initialised_slave(files: dict, model_name: str, parameters: dict, res_dir: Path):
    """The Python FMU's slave, instantiated on its resources and initialised with
    ``parameters`` ({variable name: value}) as the FMU is by a host."""
    for name, data in files.items():
        if name.startswith("resources/") and not name.endswith("/"):
            p = res_dir / name[len("resources/"):]
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
    slave = _slave_class(model_name)(instance_name="native-build", resources=str(res_dir))
    by_name = {v.name: v for v in slave.vars.values()}
    for key, value in (parameters or {}).items():
        var = by_name.get(key)
        if var is None or var.causality.name != "parameter":
            raise NativeError(f"{key!r} is not a parameter of {model_name}")
        kind = type(var).__name__
        var.setter({"Real": float, "Integer": int, "Boolean": bool}[kind](value))
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    try:
        slave.exit_initialization_mode()
    except Exception as err:      # noqa: BLE001 - the slave's one-line ModelError
        raise NativeError(str(err).splitlines()[0]) from None
    return slave


def _start_text(var) -> str:
    value = var.getter()
    kind = type(var).__name__
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return repr(float(value))


def _identity(path: Path) -> str:
    """A file's SHA-256 as recorded beside it by its build (``.fmu.sha256``, written with
    the file: fmus.build) with its size and time, else computed."""
    st = path.stat()
    side = path.with_suffix(".fmu.sha256")
    if side.is_file() and side.stat().st_mtime_ns >= st.st_mtime_ns:
        return f"{side.read_text().strip()} {st.st_size} {st.st_mtime_ns}"
    return archive_hash(path)


def _current(dest: Path, key: str) -> bool:
    """Whether ``dest`` was built with ``key`` and is the file that build wrote (its size
    and time as recorded then: a truncated or replaced file is rebuilt)."""
    key_file = dest.with_suffix(".fmu.key")
    try:
        st = dest.stat()
        return key_file.read_text() == f"{key}\n{st.st_size} {st.st_mtime_ns}"
    except OSError:
        return False


def native_key(src: Path, parameters: dict, h, platforms) -> str:
    """The build key of a native FMU: the runtime, the lowering code, the source FMU (its
    archive: its runtime and data), the parameters, the step and the platforms."""
    code = hashlib.sha256()
    for f in sorted(Path(__file__).parent.glob("*.py")):
        code.update(f.read_bytes())
    blob = json.dumps([runtime_hash(), code.hexdigest(), _identity(src),
                       sorted((parameters or {}).items()), h, sorted(platforms)], default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def build_native_fmu(src, dest, parameters: dict | None = None, step_size: float | None = None,
                     platforms=None, force: bool = False) -> Path:
    """Build the native FMU of the Python FMU ``src`` into ``dest``.

    Parameters
    ----------
    src, dest : path
        The Python FMU (of :mod:`fmus.build`) and the native FMU to write.
    parameters : dict, optional
        Parameter values ({variable name: value}) the operators are built for (default:
        the FMU's start values).
    step_size : float, optional
        The communication step h (s); default: the FMU's DefaultExperiment step.
    platforms : list of str, optional
        FMI platform folders (:data:`~fmus.native.toolchain.TARGETS`); default: every one
        this machine can build (:func:`~fmus.native.toolchain.available_platforms`).
    """
    src, dest = Path(src), Path(dest)
    plats = list(platforms) if platforms else available_platforms()
    if not plats:
        raise NativeError("no platform to build for: no system cc and no ziglang")
    for p in plats:
        if p not in TARGETS:
            raise NativeError(f"platform {p!r}; allowed: {', '.join(TARGETS)}")
    if step_size is None:
        with zipfile.ZipFile(src) as zf:
            de = ET.fromstring(zf.read("modelDescription.xml")).find("DefaultExperiment")
        step_size = float(de.get("stepSize"))
    h = float(step_size)
    if not (h > 0 and h < float("inf")):
        raise NativeError(f"step_size = {step_size!r} s must be a finite number > 0")
    key = native_key(src, parameters, h, plats)
    if not force and _current(dest, key):
        return dest
    with zipfile.ZipFile(src) as zf:
        files = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    root = ET.fromstring(files["modelDescription.xml"])
    model_name = root.get("modelName")
    de = root.find("DefaultExperiment")
    with tempfile.TemporaryDirectory(prefix="hydroelastic_native_") as tmp:
        slave = initialised_slave(files, model_name, parameters or {}, Path(tmp))
        if model_name.startswith("Structure"):
            prog, arrays = lower_structure(slave, h)
        else:
            prog, arrays = lower_hydro(slave, h)
        bind_variables(prog, slave, arrays)
        blob = prog.to_bytes(h)
        by_name = {v.name: v for v in slave.vars.values()}
    for sv in root.iter("ScalarVariable"):
        if sv.get("causality") == "parameter":
            next(iter(sv)).set("start", _start_text(by_name[sv.get("name")]))
    cs = root.find("CoSimulation")
    ident = cs.get("modelIdentifier")
    cs.attrib.update(needsExecutionTool="false", canHandleVariableCommunicationStepSize="false",
                     canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                     canBeInstantiatedOnlyOncePerProcess="false")
    root.set("generationTool", f"{GENERATION_TOOL} {runtime_hash()} (operators of "
                               f"{root.get('generationTool')})")
    root.set("guid", "{" + str(uuid.uuid4()) + "}")
    de.set("stepSize", repr(h))
    binaries = {p: compile_runtime(p) for p in plats}
    dest.parent.mkdir(parents=True, exist_ok=True)
    partial = dest.with_name(f".{dest.stem}.{os.getpid()}.partial.fmu")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zo:
        # the operators stored, not deflated: doubles barely compress, and a host unpacks
        # the FMU at every instantiation
        zo.writestr("modelDescription.xml",
                    ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for p, lib in binaries.items():
            zo.write(lib, f"binaries/{p}/{ident}{TARGETS[p][1]}")
        zo.writestr("resources/native.bin", blob, compress_type=zipfile.ZIP_STORED)
        if "resources/config.json" in files:     # the metadata (dof names, units) tools read
            zo.writestr("resources/config.json", files["resources/config.json"])
        zo.writestr("resources/platforms.txt", "built: " + " ".join(plats) + "\nhost: "
                    + str(host_platform()) + "\n")
    os.replace(partial, dest)
    st = dest.stat()
    _write_beside(dest.with_suffix(".fmu.key"), f"{key}\n{st.st_size} {st.st_mtime_ns}")
    # the mark of a generated FMU (orchestrator.hosting.GENERATED_SUFFIX: its model
    # description is validated by tests/test_native.py, not at every host's parse)
    _write_beside(dest.with_suffix(".fmu.generated"), f"{st.st_size} {st.st_mtime_ns}")
    LOG.info("built native %s (%s; operators %.3g MB)", dest, ", ".join(plats),
             len(blob) / 1e6)
    return dest
