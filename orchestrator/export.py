"""Export a :class:`~orchestrator.system.System` for other co-simulation masters.

* :func:`write_ssp`: a self-contained **SSP 1.0 package** (``<name>.ssp``:
  ``SystemStructure.ssd`` with components, connections, parameter values,
  units and the DefaultExperiment, the FMUs under ``resources/``), validated
  against the SSP 1.0 schemas that fmpy ships (:func:`validate_ssd`), for
  fmpy's SSP runner, libcosim's SSP loader or any SSP tool;
* :func:`write_osp`: an **OSP-IS** folder (``OspSystemStructure.xml``, DNV's
  Open Simulation Platform / libcosim format, with the FMUs beside it and the
  same ``SystemStructure.ssd``, so that both libcosim loaders and
  :func:`orchestrator.ssd.read_ssd` read the folder); given the system's
  mechanical ports (:func:`orchestrator.osp.mechanical_ports`) it also writes
  each FMU's ``<modelName>_OspModelDescription.xml`` and connects the ports
  with ``VariableGroupConnection`` s instead of their scalar connections;
* :class:`Exported`: an export opened again (a ``.ssp`` is unpacked);
* :func:`libcosim_step`: the step that libcosim's nanosecond clock and the
  doubles of the other masters represent alike.

Foreign fixed-step masters are Jacobi masters that hold the inputs over the
step and do not extrapolate: a system meant for them has the scheme
Jacobi/hold, which the orchestrator then runs the same way
(:func:`orchestrator.cosim.run_jacobi`).  Running an export in libcosim or
fmpy and comparing is :mod:`orchestrator.cosim`.
"""
from __future__ import annotations

import copy
import logging
import math
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from .osp import PortPlan, group_connection_elements, write_model_descriptions
from .ssd import NS, SSD_NAME, fmt_real, qname, read_ssd, ssd_tree
from .system import System, SystemDescriptionError, split_signal
from .variables import expand_signals, model_descriptions, unit_of

LOG = logging.getLogger(__name__)

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
OSP_SSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_FILE = "OspSystemStructure.xml"
ET.register_namespace("osp", OSP_SSP_NS)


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


def export_ssd_tree(system: System, ssd_dir: Path) -> ET.ElementTree:
    """:func:`orchestrator.ssd.ssd_tree` plus what other tools use.

    * output connectors for every recorded signal (fmpy's SSP runner records
      connectors only), each with its unit, and ``ssd:Units`` with the base
      units from the modelDescriptions;
    * the ``com.opensimulationplatform`` annotation with the fixed step, read
      by libcosim's SSP loader.
    """
    tree = ssd_tree(system, ssd_dir)
    root = tree.getroot()
    mds = model_descriptions(system)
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
            cons = ET.Element(qname("ssd", "Connectors"))
            c_el.insert(0, cons)
        present = {con.get("name") for con in cons.findall("ssd:Connector", NS)}
        for sig in observed:
            comp, var = split_signal(sig)
            if comp == name and var not in present:
                con = ET.SubElement(cons, qname("ssd", "Connector"), name=var, kind="output")
                ET.SubElement(con, qname("ssc", "Real"))
                present.add(var)
        for con in cons.findall("ssd:Connector", NS):
            real = con.find("ssc:Real", NS)
            var = variables.get(con.get("name"))
            unit = unit_of(var) if var is not None else None
            if real is not None and unit:
                real.set("unit", unit)
                units.setdefault(unit, udefs.get(unit))
    if units:
        u_el = ET.Element(qname("ssd", "Units"))
        for uname in sorted(units):
            ue = ET.SubElement(u_el, qname("ssc", "Unit"), name=uname)
            base = units[uname].baseUnit if units[uname] is not None else None
            attrs = {}
            if base is not None:
                for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                    if getattr(base, k):
                        attrs[k] = str(getattr(base, k))
                if base.factor != 1.0:
                    attrs["factor"] = fmt_real(base.factor)
                if base.offset != 0.0:
                    attrs["offset"] = fmt_real(base.offset)
            ET.SubElement(ue, qname("ssc", "BaseUnit"), attrs)
        # SSD order: System, Enumerations?, Units?, DefaultExperiment?
        exp = root.find("ssd:DefaultExperiment", NS)
        root.insert(list(root).index(exp), u_el)
    anns = root.find("ssd:DefaultExperiment/ssd:Annotations", NS)
    ann = ET.SubElement(anns, qname("ssc", "Annotation"), type="com.opensimulationplatform")
    alg = ET.SubElement(ann, f"{{{OSP_SSP_NS}}}Algorithm")
    ET.SubElement(alg, f"{{{OSP_SSP_NS}}}FixedStepAlgorithm",
                  baseStepSize=fmt_real(system.step_size))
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
    with tempfile.TemporaryDirectory(prefix="orchestrator_ssp_") as tmp:
        stage = Path(tmp)
        staged = _copy_fmus(system, stage / "resources")
        ssd = _write_tree(export_ssd_tree(staged, stage), stage / SSD_NAME)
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


def osp_tree(system: System, osp_dir: Path, ports: PortPlan | None = None) -> ET.ElementTree:
    """The OSP-IS ``OspSystemStructure.xml`` (libcosim) of ``system``.

    Simulators with their source (relative to ``osp_dir``) and the parameter
    values as ``InitialValues``; ``VariableConnection`` s output first,
    input second; fixed-step algorithm with ``BaseStepSize``.  With ``ports``
    (a :class:`~orchestrator.osp.PortPlan`) a ``VariableGroupConnection`` per
    port link replaces the scalar connections the link covers (libcosim
    expands it into the same scalar connections and refuses an input
    connected twice); the other connections stay scalar.
    """
    system.validate()
    # plain tags and an explicit default namespace: libcosim's parser wants the
    # OSP-IS namespace as the default one (a prefixed <ns0:OspSystemStructure>
    # made libcosimpy 0.0.6 crash with a segfault)
    q = lambda tag: tag
    root = ET.Element(q("OspSystemStructure"), xmlns=OSP_NS, version="0.1")
    ET.SubElement(root, q("StartTime")).text = fmt_real(system.start_time)
    ET.SubElement(root, q("BaseStepSize")).text = fmt_real(system.step_size)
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
                    ET.SubElement(iv, q("Real"), value=fmt_real(value))
                else:
                    ET.SubElement(iv, q("String"), value=value)
    conns = ET.SubElement(root, q("Connections"))
    covered = ports.covered if ports is not None else set()
    for conn in system.connections:
        if (conn.from_component, conn.from_variable, conn.to_component,
                conn.to_variable) in covered:
            continue
        vc = ET.SubElement(conns, q("VariableConnection"))
        ET.SubElement(vc, q("Variable"), simulator=conn.from_component, name=conn.from_variable)
        ET.SubElement(vc, q("Variable"), simulator=conn.to_component, name=conn.to_variable)
    if ports is not None:
        conns.extend(group_connection_elements(ports))
    ET.indent(root)
    return ET.ElementTree(root)


def write_osp(system: System, out_dir, ports: PortPlan | None = None) -> Path:
    """Write ``<out_dir>/OspSystemStructure.xml`` with the FMUs beside it.

    The folder also gets the ``SystemStructure.ssd`` of the same system (FMU
    sources in the same folder, scalar connections: SSP has no variable
    groups), so libcosim's SSP loader and :func:`orchestrator.ssd.read_ssd`
    read it as well.  With ``ports`` (:func:`orchestrator.osp.mechanical_ports`
    of ``system``) each FMU with ports gets its
    ``<modelName>_OspModelDescription.xml`` beside it, where libcosim looks
    for it, and the ports are connected by group (:func:`osp_tree`).
    Returns the XML path.
    """
    out_dir = Path(out_dir)
    staged = _copy_fmus(system, out_dir)
    if ports is not None:
        write_model_descriptions(staged, ports)
    path = _write_tree(osp_tree(staged, out_dir, ports), out_dir / OSP_FILE)
    ssd = _write_tree(export_ssd_tree(staged, out_dir), out_dir / SSD_NAME)
    validate_ssd(ssd)
    LOG.info("wrote %s and %s", path, ssd)
    return path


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
    for pset in doc.getroot().iter(qname("ssv", "ParameterSet")):
        if not ssv.validate(etree.ElementTree(copy.deepcopy(pset))):
            problems += [f"ParameterSet {pset.get('name')}: {e.message}" for e in ssv.error_log]
    if problems:
        raise SystemDescriptionError(f"{ssd} does not validate against SSP 1.0:\n  "
                                     + "\n  ".join(problems))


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
            self.tmp = tempfile.mkdtemp(prefix="orchestrator_ssp_")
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
            raise FileNotFoundError(f"{self.dir} has no {SSD_NAME} (write it with "
                                    f"orchestrator.export.write_ssp or write_osp)")
        self.system = read_ssd(self.dir / SSD_NAME)

    def close(self):
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
