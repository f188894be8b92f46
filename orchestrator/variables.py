"""FMU variables: units, signal globs, metadata checks and the variables table.

Read from the model descriptions (fmpy): :func:`unit_of` (a variable's unit,
or its declared type's), :func:`expand_signals` (``"component.variable"``
globs of a system to names), :func:`variable_problems` (fmpy's validation
plus missing units and descriptions), :func:`variable_rows` and
:func:`fmu_table` (markdown tables with arrays ``x[1..n]`` grouped).
"""
from __future__ import annotations

import re
from pathlib import Path

from fmpy import read_model_description

from .system import System, SystemDescriptionError, match_variables, split_signal


def unit_of(var) -> str | None:
    """Unit of a model variable: its own, else its declared type's, else None."""
    if var.unit:
        return var.unit
    declared = getattr(var, "declaredType", None)
    return getattr(declared, "unit", None) if declared is not None else None


def model_descriptions(system: System) -> dict:
    """``{component name: fmpy ModelDescription}`` of a system's FMUs."""
    return {c.name: read_model_description(str(c.fmu_path)) for c in system.components}


def expand_signals(system: System, patterns, mds=None, causality=("output",)) -> list:
    """``"component.variable"`` names matching the glob ``patterns`` (outputs by default)."""
    mds = mds or model_descriptions(system)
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


def variable_problems(fmu) -> list[str]:
    """``fmpy.validation.validate_fmu`` problems plus missing units and descriptions.

    Every Real variable must have a unit (FMI 2 has units for Real only) and
    every variable a description; the model a description too.
    """
    from fmpy.validation import validate_fmu
    problems = list(validate_fmu(str(fmu)))
    md = read_model_description(str(fmu))
    if not md.description:
        problems.append(f"{Path(fmu).name}: the model has no description")
    for v in md.modelVariables:
        if v.type == "Real" and not unit_of(v):
            problems.append(f"{Path(fmu).name}: Real variable {v.name!r} has no unit")
        if not v.description:
            problems.append(f"{Path(fmu).name}: variable {v.name!r} has no description")
    return problems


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
        units = [(unit_of(v) or "") for _, v in items]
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
