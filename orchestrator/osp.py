"""OSP-IS variable groups: ``<model>_OspModelDescription.xml`` and connections by port.

The OSP Interface Specification (OSP-IS) describes an FMU's variables in
groups of physical meaning in a file beside the FMU, and an
``OspSystemStructure.xml`` may connect two such groups at once
(``VariableGroupConnection``).  Here:

* :func:`mechanical_ports`: the ports of a system (a :class:`PortPlan`): every
  pair of array elements ``effort[i]`` -> ``effort[j]`` and ``flow[j]`` ->
  ``flow[i]`` connected in opposite directions between two components is one
  mechanical port on each side (force and velocity of one interface dof);
* :func:`model_description_tree` / :func:`write_model_descriptions`: the
  ``<modelName>_OspModelDescription.xml`` of each FMU, beside it;
* :func:`group_connection_elements`: the ``VariableGroupConnection`` elements
  of :func:`orchestrator.export.osp_tree`;
* :func:`model_description_problems` and :func:`osp_problems`: checks of the
  files against the FMUs' modelDescription.xml (variables exist, causalities
  and units match, ports connect an output to an input), which libcosim does
  not do before it runs.

What the names and the layout follow (looked up, not guessed):

* element and attribute names, the order of the children of
  ``VariableGroups`` (a sequence: every ``LinearMechanicalPort`` before every
  ``AngularMechanicalPort``), ``Variable ref=``, ``version="1.0"``, at most 3
  ``Variable`` per group: ``OspModelDescription-1.0.0.xsd`` of
  open-simulation-platform/osp-validator
  (osp-model-description/src/main/resources/), namespace
  ``https://open-simulation-platform.com/OspModelDescription/1.0.0``;
  ``LinearMechanicalPortType`` holds exactly one ``Force`` then one
  ``LinearVelocity`` of opposite causalities, ``AngularMechanicalPortType``
  one ``Torque`` then one ``AngularVelocity``; units are ``fmi2Unit``
  (``Unit name=`` with a ``BaseUnit`` of SI exponents);
* libcosim (``src/cosim/osp_config_parser.cpp``, ``load_osp_config``) reads
  ``model->description()->name + "_OspModelDescription.xml"`` (the FMI
  ``modelName``) from the FMU's folder, else from the folder of
  ``OspSystemStructure.xml``; nothing in ``<Simulator>`` names it.  It
  connects two ports by their nested groups in document order and each group
  by its variables in order, the direction from the causalities
  (``connect_variable_groups``); a group connection is expanded into scalar
  connections, and an input connected twice is an error ("Target variable is
  already connected", ``system_structure.cpp``): a port connection replaces
  the scalar ones of its variables, it cannot be added to them.  It finds
  elements with ``getElementsByTagName``, so the files use the OSP namespace
  as the default one (no prefix), as ``OspSystemStructure.xml`` does;
* ``VariableGroupConnection`` with two ``VariableGroup simulator= name=``:
  the OspSystemStructure schema embedded in libcosimpy 0.0.6's libcosimc.so
  (version 0.1.1) and open-simulation-platform.github.io
  ``/libcosim/configuration``.
"""
from __future__ import annotations

import logging
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .files import atomic_path
from .system import System, SystemDescriptionError
from .variables import model_descriptions, unit_of

LOG = logging.getLogger(__name__)

OSP_MD_NS = "https://open-simulation-platform.com/OspModelDescription/1.0.0"
OSP_MD_VERSION = "1.0"
OSP_MD_SUFFIX = "_OspModelDescription.xml"

#: port kind: (port element, effort group, flow group)
PORT_TYPES = {"linear": ("LinearMechanicalPort", "Force", "LinearVelocity"),
              "angular": ("AngularMechanicalPort", "Torque", "AngularVelocity")}
#: SI exponents (kg, m, s, rad) each group's variables must have
GROUP_DIMENSIONS = {"Force": (1, 1, -2, 0), "Torque": (1, 2, -2, 0),
                    "LinearVelocity": (0, 1, -1, 0), "AngularVelocity": (0, 0, -1, 1)}
_PORT_TAGS = {v[0]: k for k, v in PORT_TYPES.items()}
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
MAX_GROUP_VARIABLES = 3


@dataclass(frozen=True)
class Port:
    """A mechanical port of one component: effort (force) and flow (velocity) variables.

    ``kind`` is "linear" (Force, LinearVelocity) or "angular" (Torque,
    AngularVelocity).
    """

    name: str
    effort: str
    flow: str
    kind: str = "linear"

    def group_names(self) -> tuple:
        """Names of the effort and flow groups nested in the port."""
        eff = PORT_TYPES[self.kind][1]
        return f"{self.name}_{eff.lower()}", f"{self.name}_velocity"


@dataclass(frozen=True)
class PortLink:
    """Port ``a_port`` of component ``a`` (the effort source) to ``b_port`` of ``b``."""

    a: str
    a_port: str
    b: str
    b_port: str


@dataclass
class PortPlan:
    """The ports of a system: ``ports`` per component, the ``links`` between them and the
    scalar connections they replace (``covered``: (from, variable, to, variable))."""

    ports: dict = field(default_factory=dict)
    links: list = field(default_factory=list)
    covered: set = field(default_factory=set)


def _index(name: str, array: str):
    m = re.fullmatch(rf"{re.escape(array)}\[(\d+)\]", name)
    return int(m.group(1)) if m else None


def _base_of(md, unit):
    """(kg, m, s, A, K, mol, cd, rad) exponents of ``unit`` in ``md``, or None."""
    for u in md.unitDefinitions or []:
        if u.name == unit and u.baseUnit is not None:
            return tuple(int(getattr(u.baseUnit, k)) for k in _BASE)
    return None


def _kind(md, flow_var: str) -> str:
    """'angular' when the flow variable's unit is an angular velocity, else 'linear'."""
    var = {v.name: v for v in md.modelVariables}.get(flow_var)
    base = _base_of(md, unit_of(var)) if var is not None else None
    return "angular" if base is not None and base[7] == 1 and base[1] == 0 else "linear"


def mechanical_ports(system: System, effort: str = "F", flow: str = "v", labels=None,
                     prefix: str = "dof_", mds=None) -> PortPlan:
    """The mechanical ports of ``system``: one per pair of opposite array connections.

    Connections ``A.effort[i] -> B.effort[j]`` and ``B.flow[j] -> A.flow[i]``
    give port ``prefix + label`` on A (effort ``effort[i]``, flow ``flow[i]``)
    and on B (index j), linked A to B.  A port is angular when its flow
    variable's unit is an angular velocity (rad/s).

    Parameters
    ----------
    system : System
    effort, flow : str
        Array names (without brackets) of the force and velocity variables.
    labels : dict, optional
        ``{component: [label of element 1, label of element 2, ...]}``; a
        component not in it is labelled by the index ("dof_3").
    prefix : str
        Prepended to each label.
    mds : dict, optional
        ``{component: fmpy ModelDescription}`` (read from the FMUs otherwise).

    Returns
    -------
    PortPlan
    """
    mds = mds or model_descriptions(system)
    labels = labels or {}
    conns = {(c.from_component, c.from_variable, c.to_component, c.to_variable)
             for c in system.connections}
    plan = PortPlan(ports={c.name: [] for c in system.components})

    def port(comp, i):
        names = labels.get(comp)
        label = names[i - 1] if names and i <= len(names) else str(i)
        p = Port(f"{prefix}{label}", f"{effort}[{i}]", f"{flow}[{i}]",
                 _kind(mds[comp], f"{flow}[{i}]"))
        known = {q.name: q for q in plan.ports[comp]}
        if p.name in known and known[p.name] != p:
            raise SystemDescriptionError(f"{comp}: two ports are named {p.name!r} "
                                         f"({known[p.name]} and {p})")
        if p.name not in known:
            plan.ports[comp].append(p)
        return p

    for c in system.connections:
        i, j = _index(c.from_variable, effort), _index(c.to_variable, effort)
        if i is None or j is None:
            continue
        back = (c.to_component, f"{flow}[{j}]", c.from_component, f"{flow}[{i}]")
        if back not in conns:
            continue
        pa, pb = port(c.from_component, i), port(c.to_component, j)
        if pa.kind != pb.kind:
            raise SystemDescriptionError(
                f"port {c.from_component}.{pa.name} is {pa.kind} but {c.to_component}."
                f"{pb.name} is {pb.kind} (the units of {flow}[{i}] and {flow}[{j}] differ)")
        plan.links.append(PortLink(c.from_component, pa.name, c.to_component, pb.name))
        plan.covered |= {(c.from_component, c.from_variable, c.to_component, c.to_variable),
                         back}
    return plan


# --------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------
def model_description_path(fmu, model_name: str) -> Path:
    """Where libcosim looks first for an FMU's OSP model description: beside the FMU."""
    return Path(fmu).resolve().parent / f"{model_name}{OSP_MD_SUFFIX}"


def model_description_tree(md, ports) -> ET.ElementTree:
    """The ``OspModelDescription`` (OSP-IS 1.0.0) of an FMU with mechanical ``ports``.

    ``UnitDefinitions`` holds the units of the port variables with the SI
    exponents of the FMU's own unit definitions; ``VariableGroups`` one
    ``LinearMechanicalPort`` (``Force``, ``LinearVelocity``) or
    ``AngularMechanicalPort`` (``Torque``, ``AngularVelocity``) per port, the
    linear ones first (the schema's sequence).
    """
    variables = {v.name: v for v in md.modelVariables}
    units = {}
    for p in ports:
        for name in (p.effort, p.flow):
            if name not in variables:
                raise SystemDescriptionError(f"{md.modelName}: port {p.name} names "
                                             f"{name!r}, which the FMU does not have")
            unit = unit_of(variables[name])
            if unit:
                units[unit] = next((u for u in md.unitDefinitions or [] if u.name == unit),
                                   None)
    # plain tags, default namespace: libcosim looks elements up by their tag name
    root = ET.Element("OspModelDescription", xmlns=OSP_MD_NS, version=OSP_MD_VERSION)
    if units:
        defs = ET.SubElement(root, "UnitDefinitions")
        for name in sorted(units):
            u_el = ET.SubElement(defs, "Unit", name=name)
            base = units[name].baseUnit if units[name] is not None else None
            if base is not None:
                attrs = {k: str(int(getattr(base, k))) for k in _BASE}
                attrs.update(factor=repr(float(base.factor)), offset=repr(float(base.offset)))
                ET.SubElement(u_el, "BaseUnit", attrs)
    groups = ET.SubElement(root, "VariableGroups")
    for kind in PORT_TYPES:                  # LinearMechanicalPort before AngularMechanicalPort
        port_tag, eff_tag, flow_tag = PORT_TYPES[kind]
        for p in (q for q in ports if q.kind == kind):
            p_el = ET.SubElement(groups, port_tag, name=p.name)
            for tag, gname, var in zip((eff_tag, flow_tag), p.group_names(), (p.effort, p.flow)):
                g_el = ET.SubElement(p_el, tag, name=gname)
                attrs = {"ref": var}
                unit = unit_of(variables[var])
                if unit:
                    attrs["unit"] = unit
                ET.SubElement(g_el, "Variable", attrs)
    ET.indent(root)
    return ET.ElementTree(root)


def write_model_descriptions(system: System, plan: PortPlan) -> None:
    """Write ``<modelName>_OspModelDescription.xml`` beside each FMU that has ports (each
    file written beside and moved in place).

    Components that share an FMU (or a model name in one folder) share the
    file; their ports must then be the same.
    """
    mds = model_descriptions(system)
    files = {}
    for comp in system.components:
        ports = plan.ports.get(comp.name) or []
        if not ports:
            continue
        path = model_description_path(comp.fmu_path, mds[comp.name].modelName)
        if path in files:
            if set(files[path][1]) != set(ports):
                raise SystemDescriptionError(
                    f"{path.name}: components {files[path][0]} and {comp.name!r} share the "
                    "model name (one OSP model description) but have different ports")
            files[path][0].append(comp.name)
            continue
        files[path] = ([comp.name], ports)
        with atomic_path(path) as tmp:
            model_description_tree(mds[comp.name], ports).write(tmp, encoding="UTF-8",
                                                                 xml_declaration=True)
        LOG.info("wrote %s (%d ports)", path, len(ports))


def group_connection_elements(plan: PortPlan) -> list:
    """``VariableGroupConnection`` elements (plain tags) of the plan's links."""
    out = []
    for link in plan.links:
        vgc = ET.Element("VariableGroupConnection")
        ET.SubElement(vgc, "VariableGroup", simulator=link.a, name=link.a_port)
        ET.SubElement(vgc, "VariableGroup", simulator=link.b, name=link.b_port)
        out.append(vgc)
    return out


# --------------------------------------------------------------------------
# checks
# --------------------------------------------------------------------------
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _groups(root) -> dict:
    """``{group name: element}`` of every group (nested ones too) of an OSP model description."""
    out = {}
    vgs = root.find(f"{{{OSP_MD_NS}}}VariableGroups")
    for el in (vgs.iter() if vgs is not None else ()):
        if el is not vgs and _local(el.tag) != "Variable" and el.get("name") is not None:
            out.setdefault(el.get("name"), []).append(el)
    return out


def model_description_problems(path, fmu, md=None) -> list[str]:
    """Problems of an OSP model description against the FMU's modelDescription.xml.

    Checked: it parses; root ``OspModelDescription`` in the OSP-IS 1.0.0
    namespace with ``version="1.0"``; the file name is the FMU's
    ``<modelName>_OspModelDescription.xml``; group names are unique; every
    ``Variable ref`` is a Real variable of the FMU with causality input or
    output, its ``unit`` the FMU variable's unit; each group holds 1 to 3
    variables of one causality; each mechanical port holds its effort group
    then its flow group, of opposite causalities, with the SI dimensions of
    a force / torque and a linear / angular velocity; every unit defined has
    the FMU's SI exponents for it; the ports are in the schema's order.

    ``md``: the FMU's model description if the caller has read it already.  Returns a
    list of messages (empty: no problem).
    """
    path = Path(path)
    md = read_model_description(str(fmu)) if md is None else md
    where = path.name
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        return [f"{where}: cannot be read: {e}"]
    problems = []
    if root.tag != f"{{{OSP_MD_NS}}}OspModelDescription":
        problems.append(f"{where}: root element {root.tag} (expected OspModelDescription "
                        f"in {OSP_MD_NS})")
    if root.get("version") != OSP_MD_VERSION:
        problems.append(f"{where}: version {root.get('version')!r} (OSP-IS 1.0.0 fixes "
                        f"{OSP_MD_VERSION!r})")
    if path.name != f"{md.modelName}{OSP_MD_SUFFIX}":
        problems.append(f"{where}: libcosim looks for {md.modelName}{OSP_MD_SUFFIX} "
                        f"(the FMU's modelName)")
    q = lambda tag: f"{{{OSP_MD_NS}}}{tag}"  # noqa: E731
    defined = {}
    for u in root.iterfind(f"{q('UnitDefinitions')}/{q('Unit')}"):
        b = u.find(q("BaseUnit"))
        base = tuple(int(b.get(k, "0")) for k in _BASE) if b is not None else None
        defined[u.get("name")] = base
        fmu_base = _base_of(md, u.get("name"))
        if base is not None and fmu_base is not None and base != fmu_base:
            problems.append(f"{where}: unit {u.get('name')!r} has SI exponents {base}, the "
                            f"FMU's {fmu_base}")
    for name, els in _groups(root).items():
        if len(els) > 1:
            problems.append(f"{where}: {len(els)} variable groups are named {name!r}")
    variables = {v.name: v for v in md.modelVariables}

    def group_causality(g):
        """Check the group's variables; return their causality (None if mixed/missing)."""
        refs = g.findall(q("Variable"))
        tag = _local(g.tag)
        if tag in GROUP_DIMENSIONS and not 1 <= len(refs) <= MAX_GROUP_VARIABLES:
            problems.append(f"{where}: {tag} {g.get('name')!r} has {len(refs)} variables "
                            f"(1 to {MAX_GROUP_VARIABLES})")
        causes = set()
        for r in refs:
            ref, var = r.get("ref"), variables.get(r.get("ref"))
            if var is None:
                problems.append(f"{where}: {tag} {g.get('name')!r} names variable {ref!r}, "
                                f"which {Path(fmu).name} does not have")
                continue
            causes.add(var.causality)
            if var.type != "Real" or var.causality not in ("input", "output"):
                problems.append(f"{where}: {ref} is a {var.type} {var.causality} (a port "
                                "variable is a Real input or output)")
            unit = unit_of(var)
            if r.get("unit") is not None and r.get("unit") != unit:
                problems.append(f"{where}: {ref} has unit {r.get('unit')!r} here, {unit!r} "
                                f"in the FMU")
            base = defined.get(unit) or _base_of(md, unit)
            want = GROUP_DIMENSIONS.get(tag)
            if want and base is not None and (base[0], base[1], base[2], base[7]) != want:
                problems.append(f"{where}: {ref} in {tag} {g.get('name')!r} has unit "
                                f"{unit!r}, not a {tag} (kg, m, s, rad exponents {want})")
        if len(causes) > 1:
            problems.append(f"{where}: {tag} {g.get('name')!r} mixes causalities {causes}")
        return causes.pop() if len(causes) == 1 else None

    vgs = root.find(q("VariableGroups"))
    kinds_seen = []
    for p_el in (list(vgs) if vgs is not None else []):
        tag = _local(p_el.tag)
        if tag not in _PORT_TAGS:
            for g in p_el.iter():
                if g.find(q("Variable")) is not None:
                    group_causality(g)
            continue
        kinds_seen.append(list(PORT_TYPES).index(_PORT_TAGS[tag]))
        _, eff_tag, flow_tag = PORT_TYPES[_PORT_TAGS[tag]]
        children = list(p_el)
        if [_local(c.tag) for c in children] != [eff_tag, flow_tag]:
            problems.append(f"{where}: {tag} {p_el.get('name')!r} holds "
                            f"{[_local(c.tag) for c in children]} (exactly {eff_tag}, "
                            f"{flow_tag})")
            continue
        ce, cf = (group_causality(c) for c in children)
        if ce is not None and ce == cf:
            problems.append(f"{where}: {tag} {p_el.get('name')!r}: {eff_tag} and "
                            f"{flow_tag} are both {ce} (opposite causalities)")
    if kinds_seen != sorted(kinds_seen):
        problems.append(f"{where}: LinearMechanicalPort elements must come before the "
                        "AngularMechanicalPort ones (the schema's sequence)")
    return problems


def _find_model_description(fmu: Path, config_dir: Path, model_name: str):
    """libcosim's lookup: beside the FMU, else beside OspSystemStructure.xml."""
    for d in (fmu.parent, config_dir):
        p = d / f"{model_name}{OSP_MD_SUFFIX}"
        if p.is_file():
            return p
    return None


def _flatten(group_el, q) -> list:
    """(group tag, [variable refs]) of a group and its nested groups, in document order."""
    out = []
    refs = [r.get("ref") for r in group_el.findall(q("Variable"))]
    if refs:
        out.append((_local(group_el.tag), refs))
    for child in group_el:
        if _local(child.tag) != "Variable":
            out += _flatten(child, q)
    return out


def osp_problems(osp_xml) -> list[str]:
    """Problems of an ``OspSystemStructure.xml`` with group connections (libcosim's view).

    The OSP model description of every simulator with one (found where
    libcosim finds it) is checked with :func:`model_description_problems`;
    every ``VariableGroupConnection`` must join two groups that exist, of the
    same type and shape, each variable pair an output and an input of the
    same unit; no input may be the target of two connections (scalar or
    expanded from a group).  Returns a list of messages (empty: no problem).
    """
    osp_xml = Path(osp_xml)
    if osp_xml.is_dir():
        osp_xml = osp_xml / "OspSystemStructure.xml"
    root = ET.parse(osp_xml).getroot()
    ns = root.tag[1:].split("}")[0] if root.tag.startswith("{") else ""
    qs = lambda tag: f"{{{ns}}}{tag}" if ns else tag  # noqa: E731
    qm = lambda tag: f"{{{OSP_MD_NS}}}{tag}"  # noqa: E731
    problems, sims = [], {}
    for s in root.iterfind(f"{qs('Simulators')}/{qs('Simulator')}"):
        fmu = (osp_xml.parent / s.get("source")).resolve()
        md = read_model_description(str(fmu))
        vars_ = {v.name: v for v in md.modelVariables}
        mdp = _find_model_description(fmu, osp_xml.parent, md.modelName)
        groups = {}
        if mdp is not None:
            problems += model_description_problems(mdp, fmu, md)
            groups = {n: els[0] for n, els in _groups(ET.parse(mdp).getroot()).items()}
        sims[s.get("name")] = (vars_, groups, mdp)
    targets = {}

    def connect(a, va, b, vb, what):
        (vars_a, _, _), (vars_b, _, _) = sims[a], sims[b]
        xa, xb = vars_a.get(va), vars_b.get(vb)
        if xa is None or xb is None:
            problems.append(f"{what}: {a}.{va} or {b}.{vb} does not exist")
            return
        if {xa.causality, xb.causality} != {"input", "output"}:
            problems.append(f"{what}: {a}.{va} ({xa.causality}) and {b}.{vb} "
                            f"({xb.causality}) are not an output and an input")
            return
        if unit_of(xa) != unit_of(xb):
            problems.append(f"{what}: {a}.{va} is in {unit_of(xa)}, {b}.{vb} in {unit_of(xb)}")
        tgt = f"{b}.{vb}" if xb.causality == "input" else f"{a}.{va}"
        if tgt in targets:
            problems.append(f"{what}: input {tgt} is already connected by {targets[tgt]}")
        targets[tgt] = what

    conns = root.find(qs("Connections"))
    for vc in (conns.iterfind(qs("VariableConnection")) if conns is not None else ()):
        (a, b) = vc.findall(qs("Variable"))
        connect(a.get("simulator"), a.get("name"), b.get("simulator"), b.get("name"),
                f"VariableConnection {a.get('simulator')}.{a.get('name')}")
    for vgc in (conns.iterfind(qs("VariableGroupConnection")) if conns is not None else ()):
        ends = [(e.get("simulator"), e.get("name")) for e in vgc.findall(qs("VariableGroup"))]
        what = f"VariableGroupConnection {ends[0][0]}.{ends[0][1]} - {ends[1][0]}.{ends[1][1]}"
        els = []
        for sim, name in ends:
            if sim not in sims:
                problems.append(f"{what}: no simulator {sim!r}")
            elif sims[sim][2] is None:
                problems.append(f"{what}: {sim} has no {OSP_MD_SUFFIX[1:]} where libcosim "
                                "looks (beside its FMU or this file)")
            elif name not in sims[sim][1]:
                problems.append(f"{what}: {sim} has no variable group {name!r}")
            else:
                els.append(sims[sim][1][name])
        if len(els) != 2:
            continue
        fa, fb = _flatten(els[0], qm), _flatten(els[1], qm)
        if _local(els[0].tag) != _local(els[1].tag) or [(t, len(r)) for t, r in fa] != \
                [(t, len(r)) for t, r in fb]:
            problems.append(f"{what}: the groups differ in type or shape ({fa} vs {fb})")
            continue
        for (_, ra), (_, rb) in zip(fa, fb):
            for va, vb in zip(ra, rb):
                connect(ends[0][0], va, ends[1][0], vb, what)
    return problems
