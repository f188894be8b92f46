"""SSP 1.0 file form of a :class:`~orchestrator.system.System`: ``SystemStructure.ssd``.

:func:`write_ssd` / :func:`read_ssd` store a system as an SSP 1.0
``SystemStructure.ssd``:

* ``ssd:System/ssd:Elements/ssd:Component`` per FMU (type
  ``application/x-fmu-sharedlibrary``, ``source`` = FMU path relative to the
  ``.ssd``), with ``ssd:Connectors`` for the connected variables (kind
  ``input``/``output``, ``ssc:Real``) and ``ssd:ParameterBindings`` holding an
  inline ``ssv:ParameterSet`` with the parameter values;
* ``ssd:System/ssd:Connections``;
* ``ssd:DefaultExperiment`` with ``startTime``/``stopTime``;
* master settings SSP has no element for (step size, scheme, recording,
  divergence bound; a component's input mode) in
  ``ssd:Annotations/ssc:Annotation type="org.hydroelastic.master"`` of the
  ``ssd:DefaultExperiment`` (and of each ``ssd:Component``).

Reading resolves the FMU sources against the folder of the ``.ssd`` and
returns absolute paths.  The self-contained ``.ssp`` package and the OSP-IS
form for libcosim are written by :mod:`orchestrator.export`.

Only the standard library is used here (``xml.etree.ElementTree``).
"""
from __future__ import annotations

import logging
import math
import os
import urllib.parse
import xml.etree.ElementTree as ET
from datetime import datetime, timezone
from pathlib import Path

from .system import Component, Connection, Scheme, System, SystemDescriptionError

LOG = logging.getLogger(__name__)

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "hm": "urn:org.hydroelastic.master:1.0",
}
ANNOTATION_TYPE = "org.hydroelastic.master"
FMU_MIME = "application/x-fmu-sharedlibrary"
SSD_NAME = "SystemStructure.ssd"

# --------------------------------------------------------------------------
# SSD writing
# --------------------------------------------------------------------------
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def qname(prefix: str, tag: str) -> str:
    """``{namespace}tag`` of an SSP element (``prefix`` a key of :data:`NS`)."""
    return f"{{{NS[prefix]}}}{tag}"


def fmt_real(value: float) -> str:
    """xs:double lexical form that reads back to the same float."""
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    if math.isnan(value):
        return "NaN"
    return repr(float(value))


def _parse_real(text: str, where: str) -> float:
    try:
        return float(text.strip().replace("INF", "inf"))
    except (AttributeError, ValueError):
        raise SystemDescriptionError(f"{where} = {text!r} is not a number") from None


def _parse_int(text: str, where: str) -> int:
    try:
        return int(text.strip())
    except (AttributeError, ValueError):
        raise SystemDescriptionError(f"{where} = {text!r} is not an integer") from None


def _parse_bool(text: str, where: str) -> bool:
    t = (text or "").strip()
    if t in ("true", "1"):
        return True
    if t in ("false", "0"):
        return False
    raise SystemDescriptionError(f"{where} = {text!r} is not an xs:boolean")


def _source_uri(fmu_path: Path, ssd_dir: Path) -> str:
    fmu = Path(os.path.abspath(fmu_path))
    try:
        rel = os.path.relpath(fmu, os.path.abspath(ssd_dir))
    except ValueError:              # other drive on Windows
        return fmu.as_uri()
    return urllib.parse.quote(Path(rel).as_posix())


def _resolve_source(source: str, ssd_dir: Path) -> Path:
    parsed = urllib.parse.urlparse(source)
    if parsed.scheme == "file":
        return Path(urllib.parse.unquote(parsed.path)).resolve()
    if parsed.scheme and len(parsed.scheme) > 1:
        raise SystemDescriptionError(
            f"Component source = {source!r}: only relative paths and file: URIs are supported")
    return (ssd_dir / urllib.parse.unquote(source)).resolve()


def _parameter_element(parent, name, value):
    par = ET.SubElement(parent, qname("ssv", "Parameter"), name=name)
    if isinstance(value, bool):
        ET.SubElement(par, qname("ssv", "Boolean"), value="true" if value else "false")
    elif isinstance(value, int):
        ET.SubElement(par, qname("ssv", "Integer"), value=str(value))
    elif isinstance(value, float):
        ET.SubElement(par, qname("ssv", "Real"), value=fmt_real(value))
    else:
        ET.SubElement(par, qname("ssv", "String"), value=value)


def _annotation(parent):
    anns = ET.SubElement(parent, qname("ssd", "Annotations"))
    return ET.SubElement(anns, qname("ssc", "Annotation"), type=ANNOTATION_TYPE)


def ssd_tree(system: System, ssd_dir: Path) -> ET.ElementTree:
    """Build the ``SystemStructure.ssd`` element tree of ``system``.

    Parameters
    ----------
    system : System
    ssd_dir : Path
        Folder the ``.ssd`` will live in (FMU sources are relative to it).
    """
    system.validate()
    root = ET.Element(qname("ssd", "SystemStructureDescription"), {
        "version": "1.0", "name": system.name, "generationTool": "orchestrator",
        "generationDateAndTime": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    })
    sys_el = ET.SubElement(root, qname("ssd", "System"), name=system.name)
    elements = ET.SubElement(sys_el, qname("ssd", "Elements"))
    for comp in system.components:
        c_el = ET.SubElement(elements, qname("ssd", "Component"), {
            "name": comp.name, "type": FMU_MIME,
            "source": _source_uri(comp.fmu_path, ssd_dir), "implementation": "CoSimulation"})
        connectors = []
        for conn in system.connections:
            if conn.from_component == comp.name:
                connectors.append((conn.from_variable, "output"))
            if conn.to_component == comp.name:
                connectors.append((conn.to_variable, "input"))
        connectors = list(dict.fromkeys(connectors))
        if connectors:
            cons = ET.SubElement(c_el, qname("ssd", "Connectors"))
            for var, kind in connectors:
                con = ET.SubElement(cons, qname("ssd", "Connector"), name=var, kind=kind)
                ET.SubElement(con, qname("ssc", "Real"))
        if comp.parameters:
            bindings = ET.SubElement(c_el, qname("ssd", "ParameterBindings"))
            binding = ET.SubElement(bindings, qname("ssd", "ParameterBinding"))
            values = ET.SubElement(binding, qname("ssd", "ParameterValues"))
            pset = ET.SubElement(values, qname("ssv", "ParameterSet"), version="1.0", name=comp.name)
            pars = ET.SubElement(pset, qname("ssv", "Parameters"))
            for key, value in comp.parameters.items():
                _parameter_element(pars, key, value)
        ann = _annotation(c_el)
        ET.SubElement(ann, qname("hm", "Component"), inputMode=comp.input_mode)
    if system.connections:
        conns = ET.SubElement(sys_el, qname("ssd", "Connections"))
        for conn in system.connections:
            ET.SubElement(conns, qname("ssd", "Connection"), {
                "startElement": conn.from_component, "startConnector": conn.from_variable,
                "endElement": conn.to_component, "endConnector": conn.to_variable})
    exp = ET.SubElement(root, qname("ssd", "DefaultExperiment"), {
        "startTime": fmt_real(system.start_time), "stopTime": fmt_real(system.stop_time)})
    master = ET.SubElement(_annotation(exp), qname("hm", "Master"), {
        "stepSize": fmt_real(system.step_size),
        "recordEvery": str(system.record_every),
        "divergenceBound": fmt_real(system.divergence_bound)})
    s = system.scheme
    scheme = ET.SubElement(master, qname("hm", "Scheme"), {
        "kind": s.kind, "extrapolation": s.extrapolation, "relaxation": s.relaxation,
        "omega0": fmt_real(s.omega0), "tolerance": fmt_real(s.tolerance),
        "maxIterations": str(s.max_iterations), "iteration": s.iteration,
        "reuse": str(s.reuse), "filterTolerance": fmt_real(s.filter_tolerance),
        "freshResidual": "true" if s.fresh_residual else "false"})
    for comp in s.order:
        ET.SubElement(scheme, qname("hm", "Step"), component=comp)
    for signal in system.record:
        ET.SubElement(master, qname("hm", "Record"), signal=signal)
    ET.indent(root)
    return ET.ElementTree(root)


def _ssd_file(path) -> Path:
    path = Path(path)
    if path.is_dir() or path.suffix.lower() != ".ssd":
        path = path / SSD_NAME
    return path


def write_ssd(system: System, path) -> Path:
    """Write ``system`` as an SSP 1.0 system structure description.

    Parameters
    ----------
    system : System
    path : str or Path
        The ``.ssd`` file, or a folder to write ``SystemStructure.ssd`` into.

    Returns
    -------
    Path
        The file written.
    """
    path = _ssd_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tree = ssd_tree(system, path.parent)
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    LOG.info("wrote %s", path)
    return path


# --------------------------------------------------------------------------
# SSD reading
# --------------------------------------------------------------------------
def _master_annotation(parent, where: str):
    """The single child element of the ``org.hydroelastic.master`` annotation, or None."""
    for ann in parent.findall("ssd:Annotations/ssc:Annotation", NS):
        if ann.get("type") == ANNOTATION_TYPE:
            children = list(ann)
            if len(children) != 1:
                raise SystemDescriptionError(
                    f"{where}: the {ANNOTATION_TYPE!r} annotation must hold one element")
            return children[0]
    return None


def _read_parameter_set(pset, where: str) -> dict:
    params = {}
    for par in pset.findall("ssv:Parameters/ssv:Parameter", NS):
        name = par.get("name")
        loc = f"{where} parameter {name!r}"
        typed = [child for child in par if child.tag.startswith("{" + NS["ssv"] + "}")
                 and child.tag != qname("ssv", "Annotations")]
        if len(typed) != 1:
            raise SystemDescriptionError(f"{loc}: expected one typed value element")
        el = typed[0]
        kind = el.tag.split("}")[1]
        text = el.get("value")
        if kind == "Real":
            params[name] = _parse_real(text, loc)
        elif kind == "Integer":
            params[name] = _parse_int(text, loc)
        elif kind == "Boolean":
            params[name] = _parse_bool(text, loc)
        elif kind == "String":
            params[name] = text if text is not None else ""
        else:
            raise SystemDescriptionError(
                f"{loc}: ssv:{kind} values are not supported (Real, Integer, Boolean, String)")
    return params


def _read_bindings(c_el, ssd_dir: Path, where: str) -> dict:
    params = {}
    for binding in c_el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        if binding.get("prefix"):
            raise SystemDescriptionError(f"{where}: ParameterBinding prefix is not supported")
        source = binding.get("source")
        if source:
            if binding.get("sourceBase", "SSD") != "SSD":
                raise SystemDescriptionError(
                    f"{where}: ParameterBinding sourceBase='component' is not supported")
            ssv_path = _resolve_source(source, ssd_dir)
            try:
                pset = ET.parse(ssv_path).getroot()
            except (OSError, ET.ParseError) as exc:
                raise SystemDescriptionError(
                    f"{where}: cannot read parameter file {ssv_path}: {exc}") from exc
            psets = [pset]
        else:
            psets = binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        for pset in psets:
            params.update(_read_parameter_set(pset, where))
    return params


def _read_components(sys_el, path: Path) -> list:
    components = []
    ssd_dir = path.parent
    elements = sys_el.find("ssd:Elements", NS)
    for el in (elements if elements is not None else []):
        tag = el.tag.split("}")[1]
        if tag != "Component":
            raise SystemDescriptionError(f"{path}: ssd:{tag} elements are not supported "
                                         "(a flat system of FMU components only)")
        name = el.get("name")
        where = f"{path}: component {name!r}"
        if el.get("type", FMU_MIME) != FMU_MIME:
            raise SystemDescriptionError(f"{where}: type {el.get('type')!r} is not {FMU_MIME!r}")
        source = el.get("source")
        if not source:
            raise SystemDescriptionError(f"{where}: no source")
        extra = _master_annotation(el, where)
        input_mode = extra.get("inputMode", "mean") if extra is not None else "mean"
        try:
            components.append(Component(name, _resolve_source(source, ssd_dir),
                                        _read_bindings(el, ssd_dir, where), input_mode))
        except SystemDescriptionError as exc:
            raise SystemDescriptionError(f"{path}: {exc}") from None
    return components


def _read_connections(sys_el, path: Path) -> list:
    connections = []
    for el in sys_el.findall("ssd:Connections/ssd:Connection", NS):
        if el.get("startElement") is None or el.get("endElement") is None:
            raise SystemDescriptionError(
                f"{path}: connections to system connectors are not supported "
                f"({el.get('startConnector')} -> {el.get('endConnector')})")
        connections.append(Connection(el.get("startElement"), el.get("startConnector"),
                                      el.get("endElement"), el.get("endConnector")))
    return connections


#: hm:Scheme attribute, Scheme field, parser (str: as is)
_SCHEME_ATTRIBUTES = (("kind", "kind", str), ("extrapolation", "extrapolation", str),
                      ("relaxation", "relaxation", str),
                      ("omega0", "omega0", _parse_real),
                      ("tolerance", "tolerance", _parse_real),
                      ("maxIterations", "max_iterations", _parse_int),
                      ("iteration", "iteration", str),
                      ("reuse", "reuse", _parse_int),
                      ("filterTolerance", "filter_tolerance", _parse_real),
                      ("freshResidual", "fresh_residual", _parse_bool))


def _read_scheme_fields(master, path: Path) -> dict:
    """The :class:`Scheme` keyword arguments of the ``hm:Scheme`` element (may be none)."""
    sch = master.find("hm:Scheme", NS)
    scheme_kw = {}
    if sch is not None:
        where = f"{path}: hm:Scheme"
        for attr, key, parse in _SCHEME_ATTRIBUTES:
            if sch.get(attr) is not None:
                text = sch.get(attr)
                scheme_kw[key] = text if parse is str else parse(text, f"{where} {attr}")
        scheme_kw["order"] = [s.get("component") for s in sch.findall("hm:Step", NS)]
    return scheme_kw


def read_ssd(path) -> System:
    """Read a system written by :func:`write_ssd` (or any SSD of the same shape).

    Parameters
    ----------
    path : str or Path
        The ``.ssd`` file or the folder holding ``SystemStructure.ssd``.

    Returns
    -------
    System
        With absolute FMU paths (sources resolved against the ``.ssd`` folder).
    """
    path = _ssd_file(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SystemDescriptionError(f"cannot read {path}: {exc}") from exc
    if root.tag != qname("ssd", "SystemStructureDescription"):
        raise SystemDescriptionError(f"{path}: root element {root.tag!r} is not an SSP 1.0 "
                                     "ssd:SystemStructureDescription")
    sys_el = root.find("ssd:System", NS)
    if sys_el is None:
        raise SystemDescriptionError(f"{path}: no ssd:System")
    components = _read_components(sys_el, path)
    connections = _read_connections(sys_el, path)
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is None:
        raise SystemDescriptionError(f"{path}: no ssd:DefaultExperiment (start and stop time)")
    master = _master_annotation(exp, f"{path}: DefaultExperiment")
    if master is None or master.tag != qname("hm", "Master"):
        raise SystemDescriptionError(
            f"{path}: DefaultExperiment has no {ANNOTATION_TYPE!r} annotation with the "
            "master settings (hm:Master stepSize=...)")
    scheme_kw = _read_scheme_fields(master, path)
    where = f"{path}: hm:Master"
    if master.get("stepSize") is None:
        raise SystemDescriptionError(f"{where} has no stepSize")
    try:
        return System(
            components=components,
            connections=connections,
            start_time=_parse_real(exp.get("startTime", "0"), f"{path}: startTime"),
            stop_time=_parse_real(exp.get("stopTime", ""), f"{path}: stopTime"),
            step_size=_parse_real(master.get("stepSize"), f"{where} stepSize"),
            scheme=Scheme(**scheme_kw),
            record=[r.get("signal") for r in master.findall("hm:Record", NS)],
            record_every=_parse_int(master.get("recordEvery", "1"), f"{where} recordEvery"),
            divergence_bound=_parse_real(master.get("divergenceBound", "1e12"),
                                         f"{where} divergenceBound"),
            name=root.get("name") or sys_el.get("name") or "system",
        )
    except SystemDescriptionError as exc:
        raise SystemDescriptionError(f"{path}: {exc}") from None
