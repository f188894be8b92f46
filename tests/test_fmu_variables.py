"""The variable tables of fmus/variables.py: the committed docs, the registration and the
modelDescriptions they generate, and the range checks (pure, in process, through fmpy)."""
import json
import re
import math
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmus.variables import (BOOL, COMMAND, CONFIG, DOC, HYDRO, INT, PAR, REAL, STRUCTURE,
                            TABLES, Var, render_markdown, rule, violation)

ROOT = Path(__file__).resolve().parents[1]


# --- the docs ----------------------------------------------------------------------------
def test_committed_doc_is_the_generated_one():
    path = ROOT / DOC
    committed = path.read_text() if path.exists() else ""
    generated = render_markdown()
    if committed != generated:
        print(f"\n{DOC} is stale (or missing): regenerate it with\n    {COMMAND}\n")
    assert committed == generated, f"{DOC} is stale: regenerate it with `{COMMAND}`"


def test_doc_lists_every_variable():
    text = render_markdown()
    for spec in TABLES.values():
        for row in spec["table"]:
            assert (f"`{row.name}[1..{row.size}]`" if row.size else f"`{row.name}`") in text


# --- the rows ----------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs,words", [
    (dict(name="x", causality=PAR, unit="furlong"), "unit 'furlong'"),
    (dict(name="x", causality=PAR, unit="1", range="[0, inf]"), "infinite end is open"),
    (dict(name="x", causality=PAR, unit="1", range="0..1"), "is not '[lo, hi)'"),
    (dict(name="x", causality=PAR, unit="1", range="[lo, 1)"), "'lo' is not in CONTEXT"),
    (dict(name="x", causality=PAR, unit="1", choices={0: "a"}), "choices are for an Integer"),
    (dict(name="x", causality="output", unit="1", range="[0, 1]"), "only parameters"),
    (dict(name="x", causality=PAR, type=INT, unit="1"), "an Integer or Boolean has none"),
    (dict(name="x", causality=PAR), "a Real has a unit"),
    (dict(name="x", causality=PAR, unit="1", start="abc"), "start 'abc'"),
    (dict(name="x", causality=PAR, type=BOOL, size="n"), "arrays are Real"),
    (dict(name="x", causality="local", unit="1"), "causality 'local'"),
])
def test_bad_rows_are_refused(kwargs, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        Var(**kwargs)


@pytest.mark.parametrize("table", [STRUCTURE, HYDRO], ids=["structure", "hydro"])
def test_tables_are_consistent(table):
    names = [row.name for row in table]
    assert len(names) == len(set(names))
    for row in table:
        assert ("{i}" in row.description) == bool(row.size), row.name
        assert row.description and row.description == " ".join(row.description.split())
        if row.causality == PAR and not (isinstance(row.start, str) or row.interval() is None):
            ctx = {"x_aft": 0.0, "x_fore": 1.0}
            assert violation(row, row.start, ctx) is None, row.name     # start is allowed


def test_rule_and_limits():
    assert rule((0.0, 1.0, False, True)) == "in [0, 1)"
    assert rule((0.0, math.inf, True, True)) == "> 0"
    assert rule((0.5, math.inf, False, True)) == ">= 0.5"
    assert rule((-math.inf, 3.0, True, False)) == "<= 3"
    assert rule(("x_aft", "x_fore", False, False)) == "in [x_aft, x_fore]"
    row = {r.name: r for r in STRUCTURE}
    assert row["damping_ratio"].limits({}) == (0.0, 1.0)          # closure of [0, 1)
    assert row["mass_scale"].limits({}) == (0.0, None)
    assert row["force_interpolation"].limits({}) == (0, 1)
    assert row["x_section"].limits({"x_aft": -1.5, "x_fore": 200}) == (-1.5, 200.0)
    assert rule(row["x_section"].interval()) == "in [x_aft, x_fore]"


def _rows():
    return {r.name: r for r in STRUCTURE} | {"hydro." + r.name: r for r in HYDRO}


@pytest.mark.parametrize("name,value,ctx,expected", [
    ("damping_ratio", 1.5, {}, "parameter damping_ratio = 1.5 must be in [0, 1)"),
    ("damping_ratio", 1.0, {}, "parameter damping_ratio = 1.0 must be in [0, 1)"),
    ("damping_ratio", 0.0, {}, None),
    ("damping_ratio", -1e-300, {}, "parameter damping_ratio = -1e-300 must be in [0, 1)"),
    ("damping_ratio", math.nan, {}, "parameter damping_ratio = nan must be finite"),
    ("mass_scale", 0.0, {}, "parameter mass_scale = 0.0 must be > 0 (it multiplies the mass "
                            "per length; negative or zero mass)"),
    ("mass_scale", math.inf, {}, "parameter mass_scale = inf must be finite"),
    ("deflection_limit", 0.0, {}, "parameter deflection_limit = 0.0 m must be > 0"),
    ("newmark_delta", 0.5, {}, None),
    ("force_interpolation", 2, {}, "parameter force_interpolation = 2; allowed 0 (hold), "
                                   "1 (linear ramp to the value set)"),
    ("force_interpolation", 1, {}, None),
    ("x_section", 286.6, {"x_aft": 0.0, "x_fore": 286.6}, None),
    ("x_section", 300.0, {"x_aft": 0.0, "x_fore": 286.6},
     "parameter x_section = 300.0 m must be in [0, 286.6] (inside the hull)"),
    ("q_start", 1e9, {}, None),
    ("hydro.memory_time", 0.0, {}, "parameter memory_time = 0.0 s must be > 0"),
    ("hydro.wave_kind", 7, {}, "parameter wave_kind = 7; allowed 0 (regular), 1 (JONSWAP), "
                               "2 (Pierson-Moskowitz)"),
    ("hydro.seed", -1, {}, "parameter seed = -1 must be >= 0"),
    ("hydro.gamma", 1.0, {}, None),
    ("hydro.wave_heading", -7.0, {}, None),
])
def test_violation_messages(name, value, ctx, expected):
    assert violation(_rows()[name], value, ctx) == expected


def test_adapters_choices_match_the_table():
    from fmus.hydro.fmu import RADIATION_MODELS, WAVE_KINDS
    rows = {r.name: r for r in HYDRO}
    assert set(WAVE_KINDS) == set(rows["wave_kind"].choices)
    assert set(RADIATION_MODELS) == set(rows["radiation_model"].choices)


# --- the slaves in process: registration and modelDescription from the tables -------------
def _slave(tmp_path, cls, config, data=None):
    res = tmp_path / cls.__name__
    res.mkdir()
    (res / "config.json").write_text(json.dumps(config))
    if data:
        np.savez(res / "data.npz", **{k: np.asarray(v) for k, v in data.items()})
    return cls(instance_name="t", resources=str(res))


@pytest.fixture(scope="module")
def configs(paper_case, shipped_databases):
    from hydroelastic.build import hydro_config, structure_config
    return dict(modal=(structure_config(paper_case, "modal", "modal"), None),
                modal_stations=(structure_config(paper_case, "modal", "stations"), None),
                fem=(structure_config(paper_case, "fem", "stations"), None),
                hydro=hydro_config(paper_case, "modal", shipped_databases["modal"]))


def _classes():
    from fmus.hydro.fmu import HydroSlave
    from fmus.structure.fmu import StructureFEMSlave, StructureModalSlave
    return dict(modal=StructureModalSlave, modal_stations=StructureModalSlave,
                fem=StructureFEMSlave, hydro=HydroSlave)


def _context(key, cfg):
    """The context of an FMU, computed here from its config.json (a cross-check of the
    adapters' own)."""
    from fmus.structure.basis import dof_units
    w, f = cfg["dof_units"], cfg["dof_force_units"]
    ctx = {"n": len(cfg["dof_names"]), "dof": w, "dof/s": [u + "/s" for u in w],
           "dof/s2": [u + "/s2" for u in w], "dof_force": f}
    if key != "hydro":
        n_modes = 2 + cfg["n_elastic_modes_output"]
        ctx.update(n_sections=len(cfg["x_sections"]), n_modes=n_modes,
                   mode=dof_units("modal", n_modes)[0], x_aft=cfg["beam"]["x_aft"],
                   x_fore=cfg["beam"]["x_fore"], stations=cfg["basis"] == "stations",
                   fem=cfg["kind"] == "fem")
    return ctx


def _expected(key, cfg):
    """(name, row, index, unit, start) of every variable, in value-reference order."""
    table = HYDRO if key == "hydro" else STRUCTURE
    ctx = _context(key, cfg)
    out = []
    for row in table:
        if row.only and not ctx[row.only]:
            continue
        start = cfg[row.start[len(CONFIG):]] if isinstance(row.start, str) else row.start
        if not row.size:
            out.append((row.name, row, None, row.unit, start))
            continue
        n = ctx[row.size]
        units = ctx[row.unit] if row.unit in ctx else [row.unit] * n
        starts = start if isinstance(start, list) else [start] * n
        out += [(f"{row.name}[{i + 1}]", row, i, units[i], starts[i]) for i in range(n)]
    return out, ctx


@pytest.mark.parametrize("key", ["modal", "modal_stations", "fem", "hydro"])
def test_model_description_is_generated_from_the_table(tmp_path, configs, key):
    cfg, data = configs[key]
    slave = _slave(tmp_path, _classes()[key], cfg, data)
    expected, ctx = _expected(key, cfg)
    root = slave.to_xml()
    svs = list(root.find("ModelVariables"))
    assert [sv.get("name") for sv in svs] == [e[0] for e in expected]
    for vr, (sv, (name, row, index, unit, start)) in enumerate(zip(svs, expected)):
        assert int(sv.get("valueReference")) == vr
        assert sv.get("causality") == row.causality, name
        assert sv.get("variability") == row.variability, name
        desc = row.description.format(i=index + 1) if row.size else row.description
        assert sv.get("description") == desc, name
        typed = sv[0]
        assert typed.tag == row.type, name
        assert typed.get("unit") == unit, name
        if row.causality in ("input", PAR):
            got = typed.get("start")
            if row.type == REAL:
                assert float(got) == pytest.approx(float(start), rel=1e-15, abs=0), name
            else:
                assert got == (str(start).lower() if row.type == BOOL else str(start)), name
        else:
            assert typed.get("start") is None, name
        lo, hi = row.limits(ctx)
        for attr, value in (("min", lo), ("max", hi)):
            if value is None:
                assert typed.get(attr) is None, (name, attr)
            else:
                assert float(typed.get(attr)) == value, (name, attr)
    # the start value of every parameter is allowed by its own range
    for name, row, index, unit, start in expected:
        if row.causality == PAR:
            assert violation(row, start, ctx, name, unit) is None, name


def _outside(row, ctx):
    """Values just outside each end of a row's range (and non-finite ones for a Real)."""
    vals = []
    if row.choices:
        vals += [min(row.choices) - 1, max(row.choices) + 1]
    elif row.interval() is not None:
        lo, hi, lo_open, hi_open = row.resolved(ctx)
        if math.isfinite(lo):
            vals.append(lo if lo_open else (int(lo) - 1 if row.type == INT
                                            else float(np.nextafter(lo, -math.inf))))
        if math.isfinite(hi):
            vals.append(hi if hi_open else (int(hi) + 1 if row.type == INT
                                            else float(np.nextafter(hi, math.inf))))
    if row.type == REAL:
        vals += [math.nan, math.inf, -math.inf]
    return vals


def _inside(row, ctx):
    """The closed ends of a row's range (allowed)."""
    iv = row.resolved(ctx)
    if row.choices:
        return list(row.choices)
    if iv is None:
        return []
    lo, hi, lo_open, hi_open = iv
    return [e for e, is_open in ((lo, lo_open), (hi, hi_open))
            if math.isfinite(e) and not is_open]


@pytest.mark.parametrize("key", ["modal", "fem", "hydro"])
def test_check_parameters_at_every_end(tmp_path, configs, key):
    from fmus.fmu_support import ModelError
    cfg, data = configs[key]
    slave = _slave(tmp_path, _classes()[key], cfg, data)
    expected, ctx = _expected(key, cfg)
    slave.check_parameters()                                # the start values pass
    n_checked = 0
    for name, row, index, unit, start in expected:
        if row.causality != PAR:
            continue
        def put(value, row=row, index=index):
            if index is None:
                setattr(slave, row.name, value)
            else:
                getattr(slave, row.name)[index] = value
        for value in _inside(row, ctx):
            put(value)
            slave.check_parameters()
        for value in _outside(row, ctx):
            put(value)
            with pytest.raises(ModelError) as info:
                slave.check_parameters()
            assert str(info.value) == violation(row, value, ctx, name, unit)
            assert name in str(info.value) and "\n" not in str(info.value)
            n_checked += 1
        put(start)
    slave.check_parameters()
    assert n_checked > 20


# --- through fmpy: the error status and its log message -------------------------------------
def _unzipped(path, dest):
    dest.mkdir()
    with zipfile.ZipFile(path) as z:
        z.extractall(dest)
    return dest


def _exit_init_messages(md, unzipped, params):
    """Instantiate, set ``params``, exit initialisation mode: (raised, log messages)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                           fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    messages = []

    def logger(env, instance, status, category, message):
        messages.append(message.decode(errors="replace"))
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    fmu.instantiate(loggingOn=True, callbacks=callbacks)
    fmu._keep = (callbacks, logger)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    types = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    for name, value in params.items():
        vr, t = types[name]
        {"Integer": fmu.setInteger, "Boolean": fmu.setBoolean}.get(t, fmu.setReal)([vr], [value])
    try:
        fmu.exitInitializationMode()
    except Exception as err:     # noqa: BLE001 - the instance is left: no call after an error
        return err, messages
    fmu.terminate()
    fmu.freeInstance()
    return None, messages


@pytest.mark.parametrize("key", ["modal", "fem", "hydro"])
def test_every_range_end_is_an_error_status_through_fmpy(tmp_path, structure_fmus,
                                                         coupled_fmus, key):
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    path = coupled_fmus["modal"]["hydro"] if key == "hydro" else structure_fmus[key]
    md = read_model_description(str(path))
    unzipped = _unzipped(path, tmp_path / "fmu")
    cfg = json.loads((unzipped / "resources" / "config.json").read_text())
    expected, ctx = _expected(key, cfg)
    names = [v.name for v in md.modelVariables]
    assert names == [e[0] for e in expected]
    # one value out of range per parameter (every end is checked in process above)
    cases = [(name, row, unit, _outside(row, ctx)[0]) for name, row, index, unit, start
             in expected if row.causality == PAR and not index and _outside(row, ctx)]
    try:
        for name, row, unit, value in cases:
            err, messages = _exit_init_messages(md, unzipped, {name: value})
            assert isinstance(err, FMICallException) and "ExitInitializationMode" in str(err)
            words = violation(row, value, ctx, name, unit)
            assert any(m.endswith(f"exitInitializationMode failed: {words}")
                       for m in messages), (name, value, messages)
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    assert len(cases) >= 8
