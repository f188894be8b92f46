"""Drop-in FMUs: export the coupled system for other masters, run it there, cross-check.

The same FMUs and the same :class:`~orchestrator.system.System` the
orchestrator runs (built by :func:`hydroelastic.studies.runs.wave_system`, i.e.
:func:`hydroelastic.studies.runs.prepare` + :func:`hydroelastic.coupling.coupled_system`,
exactly as :func:`hydroelastic.studies.runs.wave_run` does) are written as

* a self-contained **SSP 1.0 package** (``<name>.ssp``: ``SystemStructure.ssd``
  with components, connections, parameter values, units and the
  DefaultExperiment, the FMUs under ``resources/``), validated against the
  SSP 1.0 schemas that fmpy ships, for fmpy's SSP runner, libcosim's SSP
  loader or any SSP tool;
* an **OSP-IS** folder (``OspSystemStructure.xml``, DNV's Open Simulation
  Platform / libcosim format, with the FMUs beside it and the same
  ``SystemStructure.ssd``, so that both libcosim loaders and the
  orchestrator read the folder).

Foreign fixed-step masters are Jacobi masters that hold the inputs over the
step and do not extrapolate.  The orchestrator's default coupling (the
structure's ``force_interpolation = 1``: the force set is the value at the
step *end* and the load ramps to it, fed with the master's extrapolated force)
is wrong for such a master (the structure would get the force at t_n as its
value at t_n+1: a one-step lag).  The exported systems therefore set the
structure parameter ``force_interpolation = 0`` (hold, FMI's zero-order
hold) and carry the scheme Jacobi/hold in their master annotation; the
comparisons are against the orchestrator's own Jacobi/hold run of the same
exported system.

The step is rounded to a multiple of 2**-9 s, so that libcosim's nanosecond
clock and the other masters' doubles give the FMUs bit-identical times and
steps: see :func:`libcosim_step`.

Also here: :func:`run_libcosim`, :func:`run_fmpy_ssp`, :func:`run_jacobi` and
:func:`compare`; FMI Cross-Check artefacts (:func:`cross_check`); the
variables/units table of the FMUs (:func:`fmu_table`) and the metadata checks
(:func:`variable_problems`); the CLI commands ``export-system``, ``cosim``,
``cross-check`` and ``fmu-table`` (:func:`register`).
"""
from __future__ import annotations

import copy
import csv
import logging
import math
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

from orchestrator.system import (NS, SSD_NAME, Scheme, System, SystemDescriptionError, _fmt_real,
                     match_variables, read_ssd, split_signal, ssd_tree)

LOG = logging.getLogger(__name__)

#: scheme of every exported system: what a foreign fixed-step master does
EXPORT_SCHEME = dict(kind="jacobi", order=["hydro", "structure"], extrapolation="hold")
#: structure parameters of every exported system (see the module docstring)
EXPORT_STRUCTURE_PARAMETERS = {"force_interpolation": 0}
#: signals compared between masters
COMPARED_SIGNALS = ("structure.M[*]", "hydro.F[*]")
OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
OSP_SSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_FILE = "OspSystemStructure.xml"
ET.register_namespace("osp", OSP_SSP_NS)


# --------------------------------------------------------------------------
# the exported system
# --------------------------------------------------------------------------
#: the exported step is a multiple of this (s): 2**-9 s = 1 953 125 ns exactly
STEP_QUANTUM = 2.0 ** -9


def libcosim_step(dt: float) -> float:
    """The step nearest ``dt`` that is a multiple of 2**-9 s (1 953 125 ns).

    libcosim keeps time as int64 nanoseconds and gives the FMUs
    ``t_n = double(n k) / 1e9`` and ``communicationStepSize = t_n+1 - t_n``
    (the difference of the two double time points, not ``k / 1e9``); fmpy and
    the orchestrator pass the constant double ``h`` and ``t_n = t_0 + n h``.
    With a step of ``m / 512`` s every ``t_n`` and every difference is exact in
    binary and in nanoseconds, so the three masters give the FMUs bit-identical
    ``(t_n, h)``; with ``k = round(dt * 1e9)`` ns (0.271097144 s, say) libcosim's
    step wobbles by an ulp from step to step and the results differ by ~1e-13
    (measured).  ``BaseStepSize``/``baseStepSize`` are parsed as doubles and
    truncated to ns, which is exact here as well.  The rounding changes the
    step by at most 2**-10 s (0.36 % of T/50 at T = 13.5 s).
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"step dt = {dt!r} s must be > 0")
    h = max(1, round(dt / STEP_QUANTUM)) * STEP_QUANTUM
    assert int(h * 1e9) == round(h * 1e9)       # libcosim's truncation gives back h
    return h


def exported_system(case, structure: str, lambda_over_L: float = 1.0, *, dt=None,
                    t_end=None, n_steps=None, build_dir=None, prepared=None,
                    hydro_parameters=None) -> tuple[System, dict]:
    """The System that is exported (and that the comparisons run).

    It is :func:`hydroelastic.studies.runs.wave_system` with the Jacobi/hold scheme,
    ``force_interpolation = 0`` on the structure, the step rounded by
    :func:`libcosim_step` and ``hydro.F[*]`` added to the recorded signals.

    Parameters
    ----------
    case : str, path or Case
    structure : {"modal", "fem"}
    lambda_over_L : float
    dt : float, optional
        Step (s); default T / ``STEPS_PER_PERIOD``.
    t_end : float, optional
        Run length (s), rounded to whole steps; default ``PERIODS`` wave periods.
    n_steps : int, optional
        Number of steps (overrides ``t_end``).
    build_dir : path, optional
        Where the FMUs are built (default ``build/<case>``).

    Returns
    -------
    (System, dict)
        The system and the :func:`hydroelastic.studies.runs.prepare` dict.
    """
    from hydroelastic.case import resolve
    from hydroelastic.studies.runs import STEPS_PER_PERIOD, prepare, wave_system
    if structure not in ("modal", "fem"):
        raise ValueError(f"structure = {structure!r}; allowed 'modal' or 'fem'")
    case = resolve(case)
    p = prepared or prepare(case, structure, build_dir=build_dir)
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    h = libcosim_step(T / STEPS_PER_PERIOD if dt is None else float(dt))
    if n_steps is None and t_end is not None:
        if not t_end > 0:
            raise ValueError(f"t_end = {t_end!r} s must be > 0")
        n_steps = max(1, round(float(t_end) / h))
    system, p, _ = wave_system(case, structure, lambda_over_L, dt=h, n_steps=n_steps,
                               scheme=Scheme(**copy.deepcopy(EXPORT_SCHEME)), prepared=p,
                               hydro_parameters=hydro_parameters,
                               structure_parameters=dict(EXPORT_STRUCTURE_PARAMETERS))
    for sig in COMPARED_SIGNALS:
        if sig not in system.record:
            system.record.append(sig)
    system.name = f"{case.name}_{structure}_lol{lambda_over_L:g}".replace(".", "p")
    system.validate()
    return system, p


def _model_descriptions(system: System) -> dict:
    from fmpy import read_model_description
    return {c.name: read_model_description(str(c.fmu_path)) for c in system.components}


def expand_signals(system: System, patterns, mds=None, causality=("output",)) -> list:
    """``"component.variable"`` names matching the glob ``patterns`` (outputs by default)."""
    mds = mds or _model_descriptions(system)
    out = []
    for pattern in patterns:
        comp, var = split_signal(pattern, "signal")
        if comp not in mds:
            raise SystemDescriptionError(f"signal {pattern!r}: no component {comp!r}")
        names = [v.name for v in mds[comp].modelVariables
                 if causality is None or v.causality in causality]
        hits = match_variables(var, names)
        if not hits:
            raise SystemDescriptionError(f"signal {pattern!r} matches no variable of {comp!r}")
        out += [f"{comp}.{n}" for n in hits if f"{comp}.{n}" not in out]
    return out


def _unit_of(var):
    if var.unit:
        return var.unit
    declared = getattr(var, "declaredType", None)
    return getattr(declared, "unit", None) if declared is not None else None


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def _ssd_tree_for_export(system: System, ssd_dir: Path) -> ET.ElementTree:
    """:func:`orchestrator.system.ssd_tree` plus what other tools use.

    * output connectors for every recorded signal (fmpy's SSP runner records
      connectors only), each with its unit, and ``ssd:Units`` with the base
      units from the modelDescriptions;
    * the ``com.opensimulationplatform`` annotation with the fixed step, read
      by libcosim's SSP loader.
    """
    tree = ssd_tree(system, ssd_dir)
    root = tree.getroot()
    mds = _model_descriptions(system)
    observed = expand_signals(system, system.record, mds, causality=("output",))
    units = {}
    elements = root.find("ssd:System/ssd:Elements", NS)
    for c_el in elements.findall("ssd:Component", NS):
        name = c_el.get("name")
        md = mds[name]
        variables = {v.name: v for v in md.modelVariables}
        udefs = {u.name: u for u in (md.unitDefinitions or [])}
        cons = c_el.find("ssd:Connectors", NS)
        if cons is None:
            cons = ET.Element(_q("ssd", "Connectors"))
            c_el.insert(0, cons)
        present = {con.get("name") for con in cons.findall("ssd:Connector", NS)}
        for sig in observed:
            comp, var = split_signal(sig)
            if comp == name and var not in present:
                con = ET.SubElement(cons, _q("ssd", "Connector"), name=var, kind="output")
                ET.SubElement(con, _q("ssc", "Real"))
                present.add(var)
        for con in cons.findall("ssd:Connector", NS):
            real = con.find("ssc:Real", NS)
            var = variables.get(con.get("name"))
            unit = _unit_of(var) if var is not None else None
            if real is not None and unit:
                real.set("unit", unit)
                units.setdefault(unit, udefs.get(unit))
    if units:
        u_el = ET.Element(_q("ssd", "Units"))
        for uname in sorted(units):
            ue = ET.SubElement(u_el, _q("ssc", "Unit"), name=uname)
            base = units[uname].baseUnit if units[uname] is not None else None
            attrs = {}
            if base is not None:
                for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                    if getattr(base, k):
                        attrs[k] = str(getattr(base, k))
                if base.factor != 1.0:
                    attrs["factor"] = _fmt_real(base.factor)
                if base.offset != 0.0:
                    attrs["offset"] = _fmt_real(base.offset)
            ET.SubElement(ue, _q("ssc", "BaseUnit"), attrs)
        # SSD order: System, Enumerations?, Units?, DefaultExperiment?
        exp = root.find("ssd:DefaultExperiment", NS)
        root.insert(list(root).index(exp), u_el)
    anns = root.find("ssd:DefaultExperiment/ssd:Annotations", NS)
    ann = ET.SubElement(anns, _q("ssc", "Annotation"), type="com.opensimulationplatform")
    alg = ET.SubElement(ann, f"{{{OSP_SSP_NS}}}Algorithm")
    ET.SubElement(alg, f"{{{OSP_SSP_NS}}}FixedStepAlgorithm",
                  baseStepSize=_fmt_real(system.step_size))
    ET.indent(root)
    return tree


def _copy_fmus(system: System, dest: Path) -> System:
    """A copy of ``system`` whose FMUs are copied into ``dest`` (one file per FMU)."""
    dest.mkdir(parents=True, exist_ok=True)
    sys2 = copy.deepcopy(system)
    done = {}
    for comp in sys2.components:
        src = Path(comp.fmu_path).resolve()
        if src not in done:
            target = dest / src.name
            shutil.copy2(src, target)
            done[src] = target
        comp.fmu_path = done[src]
    return sys2


def _write_tree(tree: ET.ElementTree, path: Path) -> Path:
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    return path


def write_ssp(system: System, out_dir, name: str | None = None) -> Path:
    """Write ``system`` as a self-contained SSP 1.0 package ``<out_dir>/<name>.ssp``.

    The archive holds ``SystemStructure.ssd`` (validated with
    :func:`validate_ssd` before zipping) and the FMUs under ``resources/``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name or system.name}.ssp"
    with tempfile.TemporaryDirectory(prefix="hydroelastic_ssp_") as tmp:
        stage = Path(tmp)
        staged = _copy_fmus(system, stage / "resources")
        ssd = _write_tree(_ssd_tree_for_export(staged, stage), stage / SSD_NAME)
        validate_ssd(ssd)
        tmp_zip = path.with_suffix(".ssp.part")
        with zipfile.ZipFile(tmp_zip, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(ssd, SSD_NAME)
            for f in sorted((stage / "resources").iterdir()):
                # FMUs are zip files already: store them
                zf.write(f, f"resources/{f.name}", compress_type=zipfile.ZIP_STORED)
        os.replace(tmp_zip, path)
    LOG.info("wrote %s", path)
    return path


def osp_tree(system: System, osp_dir: Path) -> ET.ElementTree:
    """The OSP-IS ``OspSystemStructure.xml`` (libcosim) of ``system``.

    Simulators with their source (relative to ``osp_dir``) and the parameter
    values as ``InitialValues``; ``VariableConnection`` s output first,
    input second; fixed-step algorithm with ``BaseStepSize``.
    """
    system.validate()
    # plain tags and an explicit default namespace: libcosim's parser wants the
    # OSP-IS namespace as the default one (a prefixed <ns0:OspSystemStructure>
    # made libcosimpy 0.0.6 crash with a segfault)
    q = lambda tag: tag
    root = ET.Element(q("OspSystemStructure"), xmlns=OSP_NS, version="0.1")
    ET.SubElement(root, q("StartTime")).text = _fmt_real(system.start_time)
    ET.SubElement(root, q("BaseStepSize")).text = _fmt_real(system.step_size)
    ET.SubElement(root, q("Algorithm")).text = "fixedStep"
    sims = ET.SubElement(root, q("Simulators"))
    for comp in system.components:
        rel = os.path.relpath(Path(comp.fmu_path).resolve(), Path(osp_dir).resolve())
        s_el = ET.SubElement(sims, q("Simulator"), name=comp.name, source=Path(rel).as_posix())
        if comp.parameters:
            ivs = ET.SubElement(s_el, q("InitialValues"))
            for key, value in comp.parameters.items():
                iv = ET.SubElement(ivs, q("InitialValue"), variable=key)
                if isinstance(value, bool):
                    ET.SubElement(iv, q("Boolean"), value="true" if value else "false")
                elif isinstance(value, int):
                    ET.SubElement(iv, q("Integer"), value=str(value))
                elif isinstance(value, float):
                    ET.SubElement(iv, q("Real"), value=_fmt_real(value))
                else:
                    ET.SubElement(iv, q("String"), value=value)
    conns = ET.SubElement(root, q("Connections"))
    for conn in system.connections:
        vc = ET.SubElement(conns, q("VariableConnection"))
        ET.SubElement(vc, q("Variable"), simulator=conn.from_component, name=conn.from_variable)
        ET.SubElement(vc, q("Variable"), simulator=conn.to_component, name=conn.to_variable)
    ET.indent(root)
    return ET.ElementTree(root)


def write_osp(system: System, out_dir) -> Path:
    """Write ``<out_dir>/OspSystemStructure.xml`` with the FMUs beside it.

    The folder also gets the ``SystemStructure.ssd`` of the same system (FMU
    sources in the same folder), so libcosim's SSP loader and
    :func:`orchestrator.system.read_ssd` read it as well.  Returns the XML path.
    """
    out_dir = Path(out_dir)
    staged = _copy_fmus(system, out_dir)
    path = _write_tree(osp_tree(staged, out_dir), out_dir / OSP_FILE)
    ssd = _write_tree(_ssd_tree_for_export(staged, out_dir), out_dir / SSD_NAME)
    validate_ssd(ssd)
    LOG.info("wrote %s and %s", path, ssd)
    return path


def export_system(case, structure: str, fmt: str, out, *, lambda_over_L: float = 1.0,
                  dt=None, t_end=None, n_steps=None, build_dir=None) -> dict:
    """Export the system of a case: ``fmt`` in {"ssp", "osp", "both"}.

    Returns ``{"system": System, "ssp": Path, "osp": Path}`` (the formats written).
    """
    if fmt not in ("ssp", "osp", "both"):
        raise ValueError(f"format = {fmt!r}; allowed 'ssp', 'osp', 'both'")
    system, _ = exported_system(case, structure, lambda_over_L, dt=dt, t_end=t_end,
                                n_steps=n_steps, build_dir=build_dir)
    out = Path(out)
    written = {"system": system}
    if fmt in ("ssp", "both"):
        written["ssp"] = write_ssp(system, out)
    if fmt in ("osp", "both"):
        written["osp"] = write_osp(system, out / f"{system.name}_osp")
    return written


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------
def _schema(name: str):
    from lxml import etree
    import fmpy
    d = Path(fmpy.__file__).parent / "ssp" / "schema"
    return etree.XMLSchema(etree.parse(str(d / name)))


def validate_ssd(ssd) -> None:
    """Validate a ``SystemStructure.ssd`` (path, or a ``.ssp`` archive) against SSP 1.0.

    The SSD against ``SystemStructureDescription.xsd`` and every inline
    ``ssv:ParameterSet`` against ``SystemStructureParameterValues.xsd`` (the
    schemas fmpy ships).  Raises ``SystemDescriptionError`` with the
    schema's messages.
    """
    from lxml import etree
    ssd = Path(ssd)
    if ssd.suffix.lower() == ".ssp":
        with zipfile.ZipFile(ssd) as zf:
            doc = etree.fromstring(zf.read(SSD_NAME)).getroottree()
    else:
        doc = etree.parse(str(ssd))
    problems = []
    schema = _schema("SystemStructureDescription.xsd")
    if not schema.validate(doc):
        problems += [f"line {e.line}: {e.message}" for e in schema.error_log]
    ssv = _schema("SystemStructureParameterValues.xsd")
    for pset in doc.getroot().iter(_q("ssv", "ParameterSet")):
        if not ssv.validate(etree.ElementTree(copy.deepcopy(pset))):
            problems += [f"ParameterSet {pset.get('name')}: {e.message}" for e in ssv.error_log]
    if problems:
        raise SystemDescriptionError(f"{ssd} does not validate against SSP 1.0:\n  "
                                     + "\n  ".join(problems))


def variable_problems(fmu) -> list[str]:
    """``fmpy.validation.validate_fmu`` problems plus missing units and descriptions.

    Every Real variable must have a unit (FMI 2 has units for Real only) and
    every variable a description; the model a description too.
    """
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    problems = list(validate_fmu(str(fmu)))
    md = read_model_description(str(fmu))
    if not md.description:
        problems.append(f"{Path(fmu).name}: the model has no description")
    for v in md.modelVariables:
        if v.type == "Real" and not _unit_of(v):
            problems.append(f"{Path(fmu).name}: Real variable {v.name!r} has no unit")
        if not v.description:
            problems.append(f"{Path(fmu).name}: variable {v.name!r} has no description")
    return problems


# --------------------------------------------------------------------------
# reading an export back
# --------------------------------------------------------------------------
class Exported:
    """An exported system opened for running: ``.system`` (FMU paths resolved),
    ``.dir`` (its folder; a ``.ssp`` is extracted to a temp folder, removed by
    :meth:`close` or at the end of a ``with`` block) and ``.kind``."""

    def __init__(self, path):
        path = Path(path)
        self.path = path
        self.tmp = None
        if path.suffix.lower() == ".ssp":
            self.kind = "ssp"
            self.tmp = tempfile.mkdtemp(prefix="hydroelastic_ssp_")
            with zipfile.ZipFile(path) as zf:
                zf.extractall(self.tmp)
            self.dir = Path(self.tmp)
        elif path.is_dir():
            self.kind = "osp" if (path / OSP_FILE).is_file() else "ssd"
            self.dir = path
        elif path.name == OSP_FILE or path.suffix.lower() == ".ssd":
            self.kind = "osp" if path.name == OSP_FILE else "ssd"
            self.dir = path.parent
        else:
            raise FileNotFoundError(f"{path}: not a .ssp, .ssd, {OSP_FILE} or a folder with one")
        if not (self.dir / SSD_NAME).is_file():
            raise FileNotFoundError(f"{self.dir} has no {SSD_NAME} (export it with "
                                    f"'hydroelastic export-system')")
        self.system = read_ssd(self.dir / SSD_NAME)

    def close(self):
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------
_FMU_MODULE = None


def _forget_fmu_modules(before) -> None:
    """Drop the FMU modules a finished run imported into this process.

    pythonfmu imports each FMU's script and the vendored ``hecore_<hash>``
    package from the unpacked FMU folder, which libcosim and fmpy delete with
    the instances.  Left in ``sys.modules`` they break the next load or build
    in this process that needs a submodule they had not imported (measured:
    a Hydro-only libcosim run, then a structure FMU build:
    ``ModuleNotFoundError: hecore_<hash>.structure``).  Only modules that were
    not there before the run and do not live in a folder kept by
    :func:`_extracted` are dropped; no instance of them is alive any more.
    """
    import re
    import sys
    global _FMU_MODULE
    if _FMU_MODULE is None:
        _FMU_MODULE = re.compile(r"^(hecore_[0-9a-f]+(\..*)?|[A-Za-z_]+_[0-9a-f]{10})$")
    kept = tuple(str(Path(d)) for d in _EXTRACTED.values())
    for name in [m for m in sys.modules if m not in before and _FMU_MODULE.match(m)]:
        f = getattr(sys.modules[name], "__file__", None) or ""
        if not (kept and f.startswith(kept)):
            del sys.modules[name]


def _n_steps(system: System, n_steps):
    return system.n_steps if n_steps is None else int(n_steps)


def run_jacobi(system: System, signals=COMPARED_SIGNALS, n_steps=None) -> dict:
    """The orchestrator's run (the exported scheme: Jacobi, hold) of ``system``.

    Returns ``{"time": (N,), signal: (N,)}`` for steps 1..N (the initial row is
    left out, as the other masters do not report it).
    """
    from orchestrator.master import run
    s = copy.deepcopy(system)
    n = _n_steps(s, n_steps)
    s.stop_time = s.start_time + n * s.step_size
    s.record = list(signals)
    s.record_every = 1
    if (s.scheme.kind, s.scheme.extrapolation) != ("jacobi", "hold"):
        raise SystemDescriptionError(
            f"{s.name}: scheme {s.scheme.kind}/{s.scheme.extrapolation}; exported systems "
            "are Jacobi/hold (export them with 'hydroelastic export-system')")
    import sys
    before = set(sys.modules)
    try:
        ds = run(s)
    finally:
        _forget_fmu_modules(before)
    names = expand_signals(s, signals)
    out = {"time": ds["time"].values[1:]}
    out.update({k: ds[k].values[1:] for k in names})
    return out


def run_libcosim(path, signals=COMPARED_SIGNALS, n_steps=None, loader: str = "auto",
                 log_level: str = "WARNING") -> dict:
    """Run an exported system in libcosim (libcosimpy), fixed step, and record signals.

    Parameters
    ----------
    path : path
        A ``.ssp`` archive, a folder with ``OspSystemStructure.xml`` and/or
        ``SystemStructure.ssd``, or one of those files.
    signals : list of str
        ``"component.variable"`` globs, recorded after every step with a
        last-value observer.
    n_steps : int, optional
        Default: the system's ``(stop - start) / step``.
    loader : {"auto", "osp", "ssp"}
        ``from_osp_config_file`` or ``from_ssp_file`` (with the step in ns);
        "auto": OSP-IS when the folder has it, SSP otherwise.

    Returns
    -------
    dict
        ``{"time": (N,), signal: (N,)}`` for steps 1..N, time in s.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message
    import sys
    log_output_level(getattr(CosimLogLevel, log_level.upper()))
    before = set(sys.modules)
    with Exported(path) as e:
        system = e.system
        n = _n_steps(system, n_steps)
        h_ns = round(system.step_size * 1e9)
        if loader == "auto":
            loader = "osp" if e.kind == "osp" else "ssp"
        if loader == "osp":
            if not (e.dir / OSP_FILE).is_file():
                raise FileNotFoundError(f"{e.dir} has no {OSP_FILE}")
            ex = CosimExecution.from_osp_config_file(str(e.dir / OSP_FILE))
        elif loader == "ssp":
            src = e.path if e.kind == "ssp" else e.dir / SSD_NAME
            ex = CosimExecution.from_ssp_file(str(src), step_size=h_ns)
        else:
            raise ValueError(f"loader = {loader!r}; allowed 'auto', 'osp', 'ssp'")
        obs = CosimObserver.create_last_value()
        if not ex.add_observer(obs):
            raise RuntimeError(f"libcosim: add_observer failed: {get_last_error_message()}")
        names = expand_signals(system, signals)
        index, refs = {}, {}
        for comp in {split_signal(s)[0] for s in names}:
            idx = ex.slave_index_from_instance_name(comp)
            if idx is None:
                raise RuntimeError(f"libcosim execution has no simulator {comp!r}")
            index[comp] = idx
            refs[comp] = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
        plan = {}
        for s in names:
            comp, var = split_signal(s)
            plan.setdefault(comp, []).append((s, refs[comp][var]))
        out = {s: np.empty(n) for s in names}
        time = np.empty(n)
        for k in range(n):
            if not ex.step(1):
                raise RuntimeError(f"libcosim step {k + 1} failed: {get_last_error_message()}")
            time[k] = ex.status().current_time / 1e9
            for comp, items in plan.items():
                vals = obs.last_real_values(index[comp], [r for _, r in items])
                for (s, _), v in zip(items, vals):
                    out[s][k] = v
        del ex, obs
    _forget_fmu_modules(before)
    out["time"] = time
    return out


def run_fmus_libcosim(fmus: dict, step_size: float, n_steps: int, signals,
                      initial_values: dict | None = None, log_level: str = "WARNING") -> dict:
    """Run unconnected FMUs side by side in one libcosim execution.

    Parameters
    ----------
    fmus : dict
        ``{instance name: FMU path}``, added with ``CosimLocalSlave``.
    step_size : float
        s (should be a :func:`libcosim_step`).
    signals : list of str
        ``"instance.variable"`` (exact names) recorded after every step.
    initial_values : dict
        ``{instance: {variable: value}}`` (Real, Integer or Boolean), set as
        libcosim initial values (inputs then stay at them).

    Returns ``{"time": (N,), signal: (N,)}``.
    """
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message
    import sys
    log_output_level(getattr(CosimLogLevel, log_level.upper()))
    before = set(sys.modules)
    ex = CosimExecution.from_step_size(round(step_size * 1e9))
    slaves, index, vrs = [], {}, {}
    for name, path in fmus.items():
        slave = CosimLocalSlave(fmu_path=str(Path(path).resolve()), instance_name=name)
        idx = ex.add_local_slave(slave)
        if idx < 0:
            raise RuntimeError(f"libcosim: cannot add {path}: {get_last_error_message()}")
        slaves.append(slave)
        index[name] = idx
        md = read_model_description(str(path))
        vrs[name] = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    for name, values in (initial_values or {}).items():
        for var, value in values.items():
            vr, typ = vrs[name][var]
            setter = {"Real": ex.real_initial_value, "Integer": ex.integer_initial_value,
                      "Boolean": ex.boolean_initial_value}[typ]
            if not setter(index[name], vr, value):
                raise RuntimeError(f"libcosim: initial value {name}.{var} = {value!r}: "
                                   f"{get_last_error_message()}")
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    plan = {}
    for s in signals:
        comp, var = split_signal(s)
        plan.setdefault(comp, []).append((s, vrs[comp][var][0]))
    out = {s: np.empty(n_steps) for s in signals}
    time = np.empty(n_steps)
    for k in range(n_steps):
        if not ex.step(1):
            raise RuntimeError(f"libcosim step {k + 1} failed: {get_last_error_message()}")
        time[k] = ex.status().current_time / 1e9
        for comp, items in plan.items():
            for (s, _), v in zip(items, obs.last_real_values(index[comp], [r for _, r in items])):
                out[s][k] = v
    del ex, obs, slaves
    _forget_fmu_modules(before)
    out["time"] = time
    return out


def fmpy_parameter_set(ssp):
    """The SSD's component parameter bindings as the one ``parameter_set`` that
    ``fmpy.ssp.simulate_ssp`` takes (names prefixed ``component.``).

    fmpy's runner ignores the ParameterBindings of the SSD itself; and it
    sets a Boolean as ``value != 0.0``, so the string ``"false"`` would give
    true: Booleans are passed as 0.0 / 1.0.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd as fmpy_read
    ssd = fmpy_read(str(ssp))
    params = []
    for comp in find_components(ssd.system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    value = p.value
                    if p.type == "Boolean":
                        value = 1.0 if str(value).strip() in ("true", "1") else 0.0
                    params.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                                            value=value))
    return ParameterSet(name="exported", parameters=params)


def run_fmpy_ssp(ssp, signals=COMPARED_SIGNALS, n_steps=None) -> dict:
    """Run an exported ``.ssp`` with ``fmpy.ssp.simulate_ssp`` (its own Jacobi loop).

    What fmpy's SSP runner does (fmpy 0.3.32, ``fmpy/ssp/simulation.py``):
    every connector starts at 0.0 (no initial exchange), all FMUs step on the
    connector values of the previous step (Jacobi, hold), ``step_size`` and
    ``stop_time`` are arguments (the DefaultExperiment is ignored; the
    default step is stop_time / 100), the loop is ``while time < stop_time:
    ... time += step_size`` (accumulated, so it may do one step more), the
    SSD's ParameterBindings are not applied (only a ``parameter_set``
    argument, see :func:`fmpy_parameter_set`), and each result row is
    labelled with the *start* time of the step while holding the outputs at
    its end.  Only connectors are recorded (the export adds output
    connectors for the recorded signals).

    Returns ``{"time": (N,), signal: (N,)}`` for steps 1..N with the end times.
    """
    from fmpy.ssp.simulation import simulate_ssp
    with Exported(ssp) as e:
        system = e.system
        names = expand_signals(system, signals)
    n = _n_steps(system, n_steps)
    h = system.step_size
    import sys
    before = set(sys.modules)
    try:
        res = simulate_ssp(str(ssp), start_time=system.start_time,
                           stop_time=system.start_time + n * h, step_size=h,
                           parameter_set=fmpy_parameter_set(ssp))
    finally:
        _forget_fmu_modules(before)
    if len(res) < n:
        raise RuntimeError(f"fmpy's SSP runner returned {len(res)} rows for {n} steps")
    missing = [s for s in names if s not in res.dtype.names]
    if missing:
        raise RuntimeError(f"fmpy's SSP runner recorded no {missing[:3]} (not connectors)")
    out = {"time": res["time"][:n] + h}
    out.update({s: np.asarray(res[s][:n], float) for s in names})
    out["rows"] = len(res)
    return out


def compare(a: dict, b: dict, signals=None) -> dict:
    """Differences of two run dicts (``b`` is the reference).

    For each signal ``max_n |a_n - b_n| / max_n |b_n|`` (each signal against its
    own magnitude: a pointwise relative difference is meaningless at zero
    crossings) and the number of steps where the two are not bit-identical.

    Returns ``{"max_rel": float, "signal": worst signal, "steps": N,
    "not_identical": int, "per_signal": {signal: rel}}``.
    """
    signals = signals or [k for k in b if k not in ("time", "rows") and k in a]
    n = min(len(a["time"]), len(b["time"]))
    per, not_identical = {}, 0
    for s in signals:
        x, y = np.asarray(a[s][:n]), np.asarray(b[s][:n])
        scale = max(float(np.max(np.abs(y))), np.finfo(float).tiny)
        per[s] = float(np.max(np.abs(x - y)) / scale)
        not_identical += int(np.count_nonzero(x != y))
    worst = max(per, key=per.get)
    return dict(max_rel=per[worst], signal=worst, steps=n, not_identical=not_identical,
                per_signal=per,
                max_time_diff=float(np.max(np.abs(np.asarray(a["time"][:n])
                                                  - np.asarray(b["time"][:n])))))


# --------------------------------------------------------------------------
# FMI cross-check artefacts
# --------------------------------------------------------------------------
CROSS_CHECK_MODELS = ("StructureModal", "StructureFEM", "Hydro")


def _version() -> str:
    try:
        from importlib.metadata import version
        return version("hydroelastic")
    except Exception:   # pragma: no cover - not installed
        return "0.1.0"


_EXTRACTED = {}


def _extracted(fmu) -> str:
    """The FMU unpacked into a folder that lives as long as the process.

    Work-around for a host-side hazard of these FMUs (reported to the lead):
    FMUs of one code version share the vendored package ``hecore_<hash>``;
    the first FMU loaded in a process imports it from *its* unpacked folder,
    and a host that deletes that folder (fmpy.simulate_fmu, the master) and
    then loads another FMU needing a not yet imported submodule gets
    ``ModuleNotFoundError: hecore_<hash>.structure`` at instantiate.
    """
    import atexit
    from fmpy import extract
    key = str(Path(fmu).resolve())
    if key not in _EXTRACTED:
        if not _EXTRACTED:
            atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True)
                                     for d in _EXTRACTED.values()])
        _EXTRACTED[key] = extract(key)
    return _EXTRACTED[key]


def _drive(fmu, inputs: dict, h: float, n: int, outputs=None):
    """Drive one FMU as fmpy.simulate_fmu does: inputs (arrays over t_0..t_N) set at t_n,
    then doStep(t_n, h); outputs at t_0 .. t_N.  Returns (names, array (N+1, k))."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = outputs or [v.name for v in md.modelVariables
                          if v.causality == "output" and v.type == "Real"]
    d = _extracted(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=d,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="xc")
    in_names = list(inputs)
    in_vr = [vr[k] for k in in_names]
    out_vr = [vr[k] for k in outputs]
    table = np.column_stack([inputs[k] for k in in_names]) if in_names else None
    y = np.empty((n + 1, len(outputs)))
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        if in_names:
            slave.setReal(in_vr, list(table[0]))
        slave.exitInitializationMode()
        y[0] = slave.getReal(out_vr)
        for k in range(n):
            if in_names:
                slave.setReal(in_vr, list(table[k]))
            slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            y[k + 1] = slave.getReal(out_vr)
        slave.terminate()
    finally:
        slave.freeInstance()
    return outputs, y


def _write_xc_csv(path: Path, t, names, columns):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, quoting=csv.QUOTE_NONE, escapechar="\\")
        fh.write(",".join(f'"{n}"' for n in ["time"] + list(names)) + "\n")
        for k in range(len(t)):
            w.writerow([repr(float(t[k]) + 0.0)] + [repr(float(c[k]) + 0.0) for c in columns])


def cross_check(out, case="paper_barge", n_steps: int = 200, build_dir=None) -> dict:
    """FMI Cross-Check artefacts of the case's FMUs (StructureModal, StructureFEM, Hydro).

    Layout (FMI Cross-Check rules):
    ``<out>/fmus/2.0/cs/linux64/hydroelastic/<version>/<Model>/`` with
    ``<Model>.fmu``, ``<Model>_in.csv`` (inputs at the communication points),
    ``<Model>_ref.csv`` (every Real output at t_0 .. t_N), ``<Model>_ref.opt``
    (StartTime, StopTime, StepSize, RelTol) and ``ReadMe.md``.  The FMU
    parameters keep their defaults (wave: the case's amplitude at
    lambda/L = 1, ramp over 3 periods; structure ``force_interpolation = 0``,
    inputs held over the step).  Inputs: the structure FMUs get the wave
    excitation their Hydro FMU produces at rest (``F_exc`` of a run with
    v = 0); the Hydro FMU gets harmonic interface motions (v, and the
    consistent w and a, which only the hydro-side variant uses).  The
    references are computed by driving each FMU through fmpy's FMI 2 API
    with the inputs set at t_n before ``doStep(t_n, h)`` (what
    ``fmpy.simulate_fmu`` does with an input table).

    Returns ``{model: folder}``.
    """
    from hydroelastic.case import resolve
    from hydroelastic.studies.runs import STEPS_PER_PERIOD, prepare
    case = resolve(case)
    pm = prepare(case, "modal", build_dir=build_dir)
    pf = prepare(case, "fem", build_dir=build_dir)
    omega = case.wave_frequency(1.0)
    h = libcosim_step(2 * math.pi / omega / STEPS_PER_PERIOD)
    t = np.arange(n_steps + 1) * h
    root = Path(out) / "fmus" / "2.0" / "cs" / "linux64" / "hydroelastic" / _version()
    # structure inputs: the excitation of the matching Hydro FMU at rest
    excitation = {}
    for key, p in (("modal", pm), ("stations", pf)):
        names, y = _drive(p["hydro_fmu"], {}, h, n_steps,
                          outputs=None)
        excitation[key] = {nm.replace("F_exc", "F"): y[:, i] for i, nm in enumerate(names)
                           if nm.startswith("F_exc[")}
    from fmpy import read_model_description
    hydro_md = read_model_description(str(pm["hydro_fmu"]))
    n_h = sum(1 for v in hydro_md.modelVariables if v.name.startswith("v["))
    hydro_in = {}
    for i in range(n_h):
        amp = 0.05 if i != 1 else 0.05 / case.length      # pitch dof: rad/s
        ph = 0.5 * i
        hydro_in[f"v[{i + 1}]"] = amp * np.sin(omega * t + ph)
        hydro_in[f"w[{i + 1}]"] = -amp / omega * np.cos(omega * t + ph)
        hydro_in[f"a[{i + 1}]"] = amp * omega * np.cos(omega * t + ph)
    models = {"StructureModal": (pm["structure_fmu"], excitation["modal"]),
              "StructureFEM": (pf["structure_fmu"], excitation["stations"]),
              "Hydro": (pm["hydro_fmu"], hydro_in)}
    written = {}
    for model, (fmu, inputs) in models.items():
        d = root / model
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy2(fmu, d / f"{model}.fmu")
        names, y = _drive(d / f"{model}.fmu", inputs, h, n_steps)
        _write_xc_csv(d / f"{model}_in.csv", t, list(inputs), [inputs[k] for k in inputs])
        _write_xc_csv(d / f"{model}_ref.csv", t, names, [y[:, i] for i in range(len(names))])
        (d / f"{model}_ref.opt").write_text(
            f"StartTime, 0.0\nStopTime, {_fmt_real(n_steps * h)}\n"
            f"StepSize, {_fmt_real(h)}\nRelTol, 1e-06\n")
        (d / "ReadMe.md").write_text(
            f"# {model} ({case.name})\n\n"
            f"Built by the hydroelastic toolkit {_version()} from `{Path(fmu).name}`.\n"
            f"Co-simulation, fixed step {h!r} s, {n_steps} steps; default parameters.\n"
            f"Inputs (`{model}_in.csv`) are set at each communication point t_n and held "
            f"over [t_n, t_n + h] (zero-order hold, the FMU's default).\n"
            f"Host needs: Python 3.11 with numpy, scipy, xarray (pythonfmu FMU); "
            f"see docs/fmus-in-other-simulators.md.\n")
        written[model] = d
    return written


def check_cross_check(folder, rtol: float = 1e-9) -> dict:
    """Re-simulate one cross-check folder with ``fmpy.simulate_fmu`` (inputs from
    ``_in.csv``, options from ``_ref.opt``) and compare with ``_ref.csv``.

    Returns ``{"max_rel": float, "signal": str, "rows": int}`` (relative to each
    signal's largest magnitude).
    """
    from fmpy import simulate_fmu
    from fmpy.util import read_csv, read_ref_opt_file
    folder = Path(folder)
    model = folder.name
    opts = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    ref = read_csv(str(folder / f"{model}_ref.csv"))
    inp = read_csv(str(folder / f"{model}_in.csv"))
    outputs = [n for n in ref.dtype.names if n != "time"]
    # simulate_fmu takes an unpacked FMU folder too (see _extracted for why)
    res = simulate_fmu(_extracted(folder / f"{model}.fmu"), start_time=opts["StartTime"],
                       stop_time=opts["StopTime"], step_size=opts["StepSize"],
                       output_interval=opts["StepSize"], input=inp, output=outputs)
    if len(res) != len(ref):
        raise AssertionError(f"{model}: {len(res)} rows simulated, {len(ref)} in the reference")
    worst, sig = 0.0, None
    for n in outputs:
        scale = max(float(np.max(np.abs(ref[n]))), np.finfo(float).tiny)
        e = float(np.max(np.abs(res[n] - ref[n]))) / scale
        if e >= worst:
            worst, sig = e, n
    tdiff = float(np.max(np.abs(res["time"] - ref["time"])))
    return dict(max_rel=worst, signal=sig, rows=len(res), max_time_diff=tdiff,
                ok=worst <= rtol)


# --------------------------------------------------------------------------
# variables table
# --------------------------------------------------------------------------
def _index_template(descs):
    """``"... dof {i}"`` style template of an array's descriptions, or None."""
    if len(descs) < 2:
        return None
    a, b = descs[0], descs[1]
    p = 0
    while p < min(len(a), len(b)) and a[p] == b[p]:
        p += 1
    s = 0
    while s < min(len(a), len(b)) - p and a[-1 - s] == b[-1 - s]:
        s += 1
    # back off to the start of the number
    while p > 0 and a[p - 1].isdigit():
        p -= 1
    pre, suf = a[:p], a[len(a) - s:] if s else ""
    if all(d == f"{pre}{k + 1}{suf}" for k, d in enumerate(descs)):
        return f"{pre}i{suf}"
    return None


def _ranges(idx):
    idx = sorted(idx)
    out, start = [], idx[0]
    for a, b in zip(idx, idx[1:] + [None]):
        if b != a + 1:
            out.append(f"{start}" if start == a else f"{start}-{a}")
            if b is not None:
                start = b
    return ",".join(out)


def variable_rows(fmu) -> list[dict]:
    """Variables of an FMU, arrays ``x[1..n]`` grouped: name, causality,
    variability, type, unit, start, description."""
    import re
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    groups = {}
    rx = re.compile(r"^(.*)\[(\d+)\]$")
    for v in md.modelVariables:
        m = rx.match(v.name)
        base, i = (m.group(1), int(m.group(2))) if m else (v.name, None)
        groups.setdefault((base, v.causality), []).append((i, v))
    rows = []
    for (base, _), items in groups.items():
        v0 = items[0][1]
        n = len(items)
        units = [(_unit_of(v) or "") for _, v in items]
        if len(set(units)) <= 1:
            unit = units[0] or "-"
        else:
            main = max(set(units), key=units.count)
            other = {}
            for k, u in enumerate(units):
                if u != main:
                    other.setdefault(u, []).append(k + 1)
            unit = main + "".join(f"; {u} at [{_ranges(ix)}]" for u, ix in other.items())
        descs = [v.description or "" for _, v in items]
        desc = descs[0] if n == 1 else (_index_template(descs) or descs[0] + " (element 1)")
        if items[0][0] is None:
            name = base
        else:
            name = f"{base}[1..{n}]" if n > 1 else f"{base}[1]"
        start = ""
        if v0.causality == "parameter":
            starts = sorted({str(v.start) for _, v in items})
            start = starts[0] if len(starts) == 1 else "per element"
        rows.append(dict(name=name, causality=v0.causality, variability=v0.variability,
                         type=v0.type, unit=unit, start=start, description=desc))
    return rows


def fmu_table(fmus: dict) -> str:
    """Markdown tables (one per FMU) generated from the modelDescriptions.

    ``fmus``: ``{title: FMU path}``.
    """
    from fmpy import read_model_description
    parts = []
    for title, fmu in fmus.items():
        md = read_model_description(str(fmu))
        parts.append(f"### {title}: `{md.modelName}` ({Path(fmu).name})\n\n{md.description}\n")
        parts.append("| variable | causality | variability | type | unit | start | description |")
        parts.append("| --- | --- | --- | --- | --- | --- | --- |")
        for r in variable_rows(fmu):
            parts.append("| `{name}` | {causality} | {variability} | {type} | {unit} | {start} "
                         "| {d} |".format(d=r["description"].replace("|", "\\|"), **r))
        parts.append("")
    return "\n".join(parts)


def default_fmus(case="paper_barge", build_dir=None) -> dict:
    """``{title: FMU}`` of a case: structure modal, structure FEM, hydro (modal and stations)."""
    from hydroelastic.studies.runs import prepare
    pm = prepare(case, "modal", build_dir=build_dir)
    pf = prepare(case, "fem", build_dir=build_dir)
    return {"StructureModal": pm["structure_fmu"], "StructureFEM": pf["structure_fmu"],
            "Hydro (modal basis)": pm["hydro_fmu"], "Hydro (stations basis)": pf["hydro_fmu"]}


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------
def _add_case(p):
    p.add_argument("--case", default="paper_barge",
                   help="built-in case (paper_barge, issc_6750teu) or a case TOML file")


def _print_comparison(label, c):
    print(f"{label}: {c['steps']} steps, max relative difference {c['max_rel']:.3e} "
          f"({c['signal']}), {c['not_identical']} values not bit-identical, "
          f"time grid difference {c['max_time_diff']:.1e} s")


def cmd_export_system(args) -> int:
    """Write the SSP package and/or the OSP-IS folder of a case's coupled system."""
    w = export_system(args.case, args.structure, args.format, args.out,
                      lambda_over_L=args.lambda_over_L, dt=args.dt, t_end=args.t_end,
                      build_dir=args.build_dir)
    s = w["system"]
    print(f"{s.name}: {s.n_steps} steps of {s.step_size!r} s, Jacobi/hold, structure "
          f"force_interpolation = 0")
    for k in ("ssp", "osp"):
        if k in w:
            print(f"wrote {w[k]}")
    return 0


def cmd_cosim(args) -> int:
    """Run an exported system in libcosim; optionally compare with the orchestrator."""
    signals = args.signals.split(",") if args.signals else list(COMPARED_SIGNALS)
    r = run_libcosim(args.system, signals, n_steps=args.steps, loader=args.loader)
    n = len(r["time"])
    loader = args.loader
    if loader == "auto":
        p = Path(args.system)
        loader = "osp" if (p / OSP_FILE).is_file() or p.name == OSP_FILE else "ssp"
    print(f"libcosim ({loader} loader): {n} steps to t = {r['time'][-1]:.6g} s")
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        names = [k for k in r if k != "time"]
        _write_xc_csv(out, r["time"], names, [r[k] for k in names])
        print(f"wrote {out}")
    code = 0
    if args.compare:
        with Exported(args.system) as e:
            ref = run_jacobi(e.system, signals, n_steps=n)
        c = compare(r, ref)
        _print_comparison("libcosim vs orchestrator Jacobi/hold", c)
        code = 0 if c["max_rel"] <= 1e-9 else 1
        if Path(args.system).suffix.lower() == ".ssp":
            c2 = compare(run_fmpy_ssp(args.system, signals, n_steps=n), ref)
            _print_comparison("fmpy SSP runner vs orchestrator Jacobi/hold", c2)
            code = code or (0 if c2["max_rel"] <= 1e-9 else 1)
    return code


def cmd_cross_check(args) -> int:
    """FMI Cross-Check artefacts of a case's FMUs, re-simulated with fmpy as a check."""
    written = cross_check(args.out, args.case, n_steps=args.steps, build_dir=args.build_dir)
    code = 0
    for model, d in written.items():
        c = check_cross_check(d)
        print(f"{model:15s} {d}  fmpy.simulate_fmu vs _ref.csv: max rel {c['max_rel']:.2e} "
              f"({c['signal']}), {c['rows']} rows")
        probs = variable_problems(d / f"{model}.fmu")
        for p in probs:
            print(f"  problem: {p}")
        code = code or (0 if c["ok"] and not probs else 1)
    return code


def cmd_fmu_table(args) -> int:
    """Variables/units tables of a case's FMUs (markdown), from their modelDescriptions."""
    text = fmu_table(default_fmus(args.case, args.build_dir))
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    return 0


def register(subparsers) -> None:
    """Add ``export-system``, ``cosim``, ``cross-check`` and ``fmu-table`` to the CLI."""
    s = subparsers.add_parser("export-system", help="write the coupled system as an SSP "
                              "package and/or an OSP-IS folder (libcosim)")
    _add_case(s)
    s.add_argument("--structure", choices=["modal", "fem"], default="modal")
    s.add_argument("--format", choices=["ssp", "osp", "both"], default="both")
    s.add_argument("--out", default="results/export")
    s.add_argument("--lambda-over-L", type=float, default=1.0)
    s.add_argument("--dt", type=float, default=None,
                   help="step (s), default T/50; rounded to a multiple of 2**-9 s")
    s.add_argument("--t-end", type=float, default=None, help="run length (s), default 40 T")
    s.add_argument("--build-dir", default=None, help="FMU build folder (default build/<case>)")
    s.set_defaults(func=cmd_export_system)

    s = subparsers.add_parser("cosim", help="run an exported system in libcosim (DNV OSP)")
    s.add_argument("--system", required=True,
                   help=".ssp, or a folder with OspSystemStructure.xml / SystemStructure.ssd")
    s.add_argument("--loader", choices=["auto", "osp", "ssp"], default="auto")
    s.add_argument("--steps", type=int, default=None, help="default: the whole experiment")
    s.add_argument("--signals", default=None,
                   help="comma-separated component.variable globs (default structure.M[*], "
                        "hydro.F[*])")
    s.add_argument("--out", default=None, help="CSV of the recorded signals")
    s.add_argument("--compare", action="store_true",
                   help="also run the orchestrator's Jacobi/hold (and fmpy's SSP runner "
                        "for a .ssp) and print the differences")
    s.set_defaults(func=cmd_cosim)

    s = subparsers.add_parser("cross-check", help="FMI Cross-Check artefacts of a case's FMUs")
    _add_case(s)
    s.add_argument("--out", default="results/cross-check")
    s.add_argument("--steps", type=int, default=200)
    s.add_argument("--build-dir", default=None)
    s.set_defaults(func=cmd_cross_check)

    s = subparsers.add_parser("fmu-table", help="variables/units table of a case's FMUs")
    _add_case(s)
    s.add_argument("--out", default=None, help="markdown file (default: print)")
    s.add_argument("--build-dir", default=None)
    s.set_defaults(func=cmd_fmu_table)
