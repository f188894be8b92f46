"""Native FMUs (docs/native-fmus.md): compiled C stepping the operators of the Python FMUs.

- the generic runtime on its own: hand-made programs (no physics) against numpy;
- native == Python FMUs through the project's master, 2000 coupled steps of paper_barge,
  structure x radiation model x wave kind;
- fmpy validation, FMU state get/set/serialise, refusals (a parameter or a step the
  operators are not built for);
- a plain C host (dlopen, no Python in the process) coupling the native FMUs;
- libcosim running the native OSP export bit-identically to the Jacobi run.
"""
import math
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmus.native import NativeError, build_native_fmu
from fmus.native.program import T_REAL, V_INPUT, V_OUTPUT, Program
from fmus.native.toolchain import compile_runtime, fmi_headers, host_platform

pytestmark = pytest.mark.skipif(host_platform() != "linux64" or shutil.which("cc") is None,
                                reason="the native tests build for linux64 with the system cc")

N_STEPS = 2000
HERE = Path(__file__).parent


def _rel(a, b, skip=()):
    """max |a - b| / max |a| per signal, the worst signal (not the signals in ``skip``)."""
    worst, name = 0.0, None
    for k in a.data_vars:
        if k.split("[")[0] in skip:
            continue
        x, y = a[k].values, b[k].values
        if x.dtype.kind != "f":
            assert np.array_equal(x, y), k
            continue
        scale = np.max(np.abs(x))
        if scale == 0:
            assert np.max(np.abs(y)) == 0, k
            continue
        e = float(np.max(np.abs(x - y)) / scale)
        if e > worst:
            worst, name = e, k
    return worst, name


# --- the runtime on its own ---------------------------------------------------------------
def _tiny_fmu(path: Path, prog: Program, inputs: dict, outputs: dict, h: float):
    """An FMU of a hand-made program: Real inputs / outputs {name: (register, size)}."""
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName="Tiny",
                      guid="{00000000-0000-0000-0000-000000000001}",
                      variableNamingConvention="structured")
    ET.SubElement(root, "CoSimulation", modelIdentifier="Tiny", canGetAndSetFMUstate="true",
                  canSerializeFMUstate="true")
    ET.SubElement(root, "DefaultExperiment", startTime="0", stopTime=str(10 * h),
                  stepSize=repr(h))
    mv = ET.SubElement(root, "ModelVariables")
    vr, outs = 0, []
    for table, kind in ((inputs, V_INPUT), (outputs, V_OUTPUT)):
        for name, (reg, n) in table.items():
            for i in range(n):
                sv = ET.SubElement(mv, "ScalarVariable", name=f"{name}[{i + 1}]",
                                   valueReference=str(vr),
                                   causality="input" if kind == V_INPUT else "output",
                                   variability="continuous")
                if kind == V_INPUT:
                    ET.SubElement(sv, "Real", start="0")
                else:
                    sv.set("initial", "calculated")
                    ET.SubElement(sv, "Real")
                    outs.append(len(mv))
                prog.variable(vr, T_REAL, kind, reg + i, f"{name}[{i + 1}]")
                vr += 1
    ms = ET.SubElement(root, "ModelStructure")
    o = ET.SubElement(ms, "Outputs")
    for idx in outs:
        ET.SubElement(o, "Unknown", index=str(idx))
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", ET.tostring(root))
        zf.write(compile_runtime("linux64"), "binaries/linux64/Tiny.so")
        zf.writestr("resources/native.bin", prog.to_bytes(h))
    return path


def _slave(path):
    s, md, v = _instance(path, "t")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, {k: x.valueReference for k, x in v.items()}


def test_runtime_alone_convolution_blocks_wave_and_band_against_numpy(tmp_path):
    """The generic operations on random data: the FIR convolution directly and in FFT
    blocks (B = 8, C = 50, N = 64), the wave sum with its ramp, a tridiagonal and a dense
    product, the speed state (bit for bit), against numpy's sums of the same terms (no
    physics anywhere)."""
    rng = np.random.default_rng(3)
    n, C, B, h = 3, 50, 8, 0.1
    W = rng.normal(size=(C, n, n))                # W[s]: weight of the s-th most recent input
    chrono = np.ascontiguousarray(W[::-1].transpose(1, 0, 2)).reshape(n, C * n)
    N = 64
    G = np.conjugate(np.fft.rfft(W[::-1], n=N, axis=0))
    near = np.ascontiguousarray(W[B - 1::-1].transpose(1, 0, 2)).reshape(n, B * n)
    om, ph = rng.uniform(0.3, 2, 5), rng.uniform(0, 6, 5)
    coef = rng.normal(size=(10, 2))
    d0, up, lo = rng.normal(size=4), rng.normal(size=3), rng.normal(size=3)
    A = rng.normal(size=(2, 4))
    p = Program()
    u = p.reg("u", n)
    ring1, ring2 = p.reg("ring1", 2 * C * n), p.reg("ring2", 2 * C * n)
    pos1, cnt1, pos2, cnt2 = (p.reg(k, 1) for k in ("p1", "c1", "p2", "c2"))
    blk, far = p.reg("blk", [-1.0]), p.reg("far", B * n)
    y1, y2 = p.reg("y1", n), p.reg("y2", n)
    t, wave = p.reg("t", 1), p.reg("wave", 2)
    s, band = p.reg("s", rng.normal(size=4)), p.reg("band", 4)
    dense = p.reg("dense", 2)
    p.op("init", "SETTIME", t)
    p.op("step", "RING", n, C, u, ring1, pos1, cnt1)
    p.op("step", "CONV", n, C, p.const(chrono, column_major=True), ring1, pos1, y1)
    p.op("step", "RING", n, C, u, ring2, pos2, cnt2)
    p.op("step", "CONVB", n, C, B, N, p.const(near, column_major=True),
         p.const(np.concatenate([G.transpose(0, 2, 1).real.ravel(),
                                 G.transpose(0, 2, 1).imag.ravel()])), ring2, pos2, cnt2,
         blk, far, y2)
    p.n_work = 4 * (N // 2 + 1) * n + 4 * N
    p.op("step", "TIME", t)
    phasors, wcount = p.reg("phasors", 11), p.reg("wcount", 1)
    rot = p.const(np.concatenate([np.cos(om * h), np.sin(om * h)]))
    p.op("step", "WAVE", 5, 2, p.const(om), p.const(ph), p.const(coef.T), t, wave,
         p.const([0.35]), rot, phasors, wcount, 7)
    p.op("step", "BAND", 4, p.const(d0), p.const(up), p.const(lo), s, band)
    p.gemv("step", A, s, dense)
    # an output map reading blocks of its input: the zero columns skipped, the same bits
    nb = 30
    Zb = rng.normal(size=(2, 40, nb)) * (rng.uniform(size=(2, 40, nb)) < 0.8)
    Zb[0, :16, 20:] = Zb[0, 16:24] = Zb[0, 24:, :20] = Zb[1, 20:] = 0.0
    ub, zd, zs = p.reg("ub", nb), p.reg("zd", 40), p.reg("zs", 40)
    for out, skip in ((zd, False), (zs, True)):
        first = len(p.ops["step"])
        p.gemv("step", Zb[0], ub, out, skip_zeros=skip)
        p.gemv("step", Zb[1], ub, out, acc=True, skip_zeros=skip)
    assert sum(o[1] * o[2] for o in p.ops["step"][first:]) < 0.6 * 2 * 40 * nb
    # the U-terms' state: x integrated, v extrapolated to the step's end from the means
    sx, sve, svm, shm = p.reg("sx", n), p.reg("sve", n), p.reg("svm", n), p.reg("shm", 1)
    p.op("step", "SPEED", n, u, svm, shm, sx, sve)
    fmu = _tiny_fmu(tmp_path / "tiny.fmu", p, {"u": (u, n), "ub": (ub, nb)},
                    {"y1": (y1, n), "y2": (y2, n), "wave": (wave, 2), "band": (band, 4),
                     "dense": (dense, 2), "zd": (zd, 40), "zs": (zs, 40), "sx": (sx, n),
                     "sve": (sve, n)}, h)
    ref_x, ref_vm, ref_hm = np.zeros(n), np.zeros(n), 0.0
    sl, vr = _slave(fmu)
    U = rng.normal(size=(120, n))
    sv = np.asarray(p._x[list(p.regs).index("s")])
    ref_band = d0 * sv
    ref_band[:-1] += up * sv[1:]
    ref_band[1:] += lo * sv[:-1]
    for k in range(U.shape[0]):
        sl.setReal([vr[f"u[{i + 1}]"] for i in range(n)], list(U[k]))
        Ub = rng.normal(size=nb)
        sl.setReal([vr[f"ub[{i + 1}]"] for i in range(nb)], list(Ub))
        sl.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        get = lambda name, m: np.array(sl.getReal([vr[f"{name}[{i + 1}]"]  # noqa: E731
                                                   for i in range(m)]))
        hist = U[max(0, k - C + 1):k + 1][::-1]           # most recent first
        ref = -np.einsum("sij,sj->i", W[:hist.shape[0]], hist)
        scale = np.max(np.abs(ref)) + 1e-300
        assert np.max(np.abs(get("y1", n) - ref)) <= 1e-13 * scale
        assert np.max(np.abs(get("y2", n) - ref)) <= 1e-13 * scale     # the FFT blocks
        tt = (k + 1) * h
        r = 0.5 * (1 - math.cos(math.pi * min(tt / 0.35, 1.0)))
        th = om * tt + ph
        ref_w = r * (np.cos(th) @ coef[:5] + np.sin(th) @ coef[5:])
        assert np.max(np.abs(get("wave", 2) - ref_w)) <= 1e-13 * np.max(np.abs(ref_w))
        ref_z = Zb[0] @ Ub + Zb[1] @ Ub
        assert np.array_equal(get("zs", 40), get("zd", 40))        # bit for bit
        assert np.max(np.abs(get("zs", 40) - ref_z)) <= 1e-14 * np.max(np.abs(ref_z))
        gap = 0.5 * ((ref_hm or h) + h)          # fmus.hydro.radiation.HydroModel.advance
        ref_ve = U[k] + (U[k] - ref_vm) * (0.5 * h / gap)
        ref_vm, ref_hm = U[k].copy(), h
        ref_x += h * U[k]
        assert np.array_equal(get("sve", n), ref_ve) and np.array_equal(get("sx", n), ref_x)
    assert np.max(np.abs(get("band", 4) - ref_band)) <= 1e-14 * np.max(np.abs(ref_band))
    assert np.max(np.abs(get("dense", 2) - A @ sv)) <= 1e-14 * np.max(np.abs(A @ sv))
    sl.terminate()
    sl.freeInstance()


# --- native == Python through the master --------------------------------------------------
@pytest.fixture(scope="module")
def native_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("native")


def _system(coupled_fmus, structure, radiation, wave, n=N_STEPS, **kw):
    from hydroelastic.case import resolve
    from hydroelastic.coupling import coupled_system
    case = resolve("paper_barge")
    omega = case.wave_frequency(1.0)
    T = 2 * math.pi / omega
    h = T / 50
    hp = dict(wave_frequency=omega, ramp_time=3 * T, wave_amplitude=1.0,
              radiation_model=radiation, wave_kind=wave, Hs=4.0, Tp=T, wave_duration=n * h)
    f = coupled_fmus[structure]
    return coupled_system(f["structure"], f["hydro"], step_size=h, stop_time=n * h,
                          hydro_parameters=hp, **kw)


@pytest.mark.parametrize("structure,radiation,wave", [
    ("modal", 0, 0), ("modal", 0, 1), ("modal", 1, 0), ("modal", 1, 1),
    ("fem", 0, 0), ("fem", 1, 1)])
def test_native_equals_python_over_2000_coupled_steps(coupled_fmus, native_dir, structure,
                                                      radiation, wave):
    """Every recorded signal within 1e-10 of its maximum, the accelerations included
    (measured: modal 4.5e-11, the Python wave phase's rounding; FE 5e-13, both evaluators
    stepping the one wet-mode Newmark matrix)."""
    from orchestrator.master import run
    from hydroelastic.native import native_system
    system = _system(coupled_fmus, structure, radiation, wave,
                     record=["structure.*", "hydro.F[*]", "hydro.eta", "hydro.F_rad[*]"])
    ref = run(system)
    nat = run(native_system(system, native_dir, ["linux64"]))
    worst, name = _rel(ref, nat)
    acc = _rel(ref, nat, skip=[k.split("[")[0] for k in ref.data_vars
                               if not k.startswith("structure.a[")])[0]
    print(f"\n{structure} radiation {radiation} wave {wave}: native vs Python max rel "
          f"{worst:.3g} ({name}); accelerations {acc:.3g}")
    assert np.max(np.abs(ref["structure.M[6]"].values)) > 1e7       # a real response
    assert worst <= 1e-10


@pytest.fixture(scope="module")
def at_speed(tmp_path_factory):
    """wigley3_journee at Fn 0.2 (the shipped database), modal: the Python FMUs with the
    U-terms - B_inf v - C_inf x in the Hydro FMU (docs/forward-speed.md)."""
    from hydroelastic.case import resolve
    from hydroelastic.operation import with_speed
    from hydroelastic.studies.prepare import prepare
    case = with_speed(resolve("wigley3_journee"), 0.2)
    return prepare(case, "modal", tmp_path_factory.mktemp("fmus_speed"))


def _speed_system(p, wave, n=N_STEPS):
    from hydroelastic.studies.runs import wave_system
    omega = p.case.wave_frequency(1.0)
    hp = dict(wave_kind=wave, Hs=0.05, Tp=2 * math.pi / omega)
    system, _, _ = wave_system(p.case, "modal", 1.0, n_steps=n, prepared=p,
                               hydro_parameters=hp)
    hp["wave_duration"] = system.stop_time
    return wave_system(p.case, "modal", 1.0, n_steps=n, prepared=p, hydro_parameters=hp)[0]


@pytest.mark.parametrize("wave", [0, 1])
def test_native_equals_python_at_forward_speed(at_speed, native_dir, wave):
    """Fn 0.2, convolution radiation: the native Hydro FMU steps the U-terms' state (x, the
    extrapolated v) as the Python model does; every recorded signal within 1e-10 of its
    maximum over 2000 coupled steps, and the U-terms a real share of F_rad."""
    from orchestrator.master import run
    from hydroelastic.native import native_system
    system = _speed_system(at_speed, wave)
    from hydroelastic.hydrodynamics.storage import coefficients
    system.record = ["structure.*", "hydro.F[*]", "hydro.eta", "hydro.F_rad[*]", "hydro.v[*]"]
    ref = run(system)
    nat = run(native_system(system, native_dir, ["linux64"]))
    worst, name = _rel(ref, nat)
    n = sum(1 for k in ref.data_vars if k.startswith("hydro.v["))
    V = np.array([ref[f"hydro.v[{i}]"].values for i in range(1, n + 1)])
    Fr = np.array([ref[f"hydro.F_rad[{i}]"].values for i in range(1, n + 1)])
    share = np.max(np.abs(coefficients(at_speed.database).damping_inf @ V)) / np.max(np.abs(Fr))
    print(f"\nFn 0.2 wave {wave}: native vs Python max rel {worst:.3g} ({name}); "
          f"|B_inf v| / |F_rad| {share:.3g}")
    assert share > 1e-2          # the U-terms a real part of the force compared
    assert worst <= 1e-10


def test_native_fmu_at_speed_validates_and_restores_its_state(at_speed, native_dir):
    """fmpy validation of the native Hydro FMU at speed, and its state (the U-terms'
    registers with the rest) got, set and serialised mid-run: the run continues alike."""
    from fmpy.validation import validate_fmu
    from hydroelastic.native import native_system
    system = _speed_system(at_speed, 0, n=200)
    nat = native_system(system, native_dir, ["linux64"])
    path = {c.name: Path(c.fmu_path) for c in nat.components}["hydro"]
    assert validate_fmu(str(path)) == [], path
    _state_round_trip(path, system.step_size)


# --- the FMI side ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def modal_native(coupled_fmus, native_dir):
    """The native modal structure and Hydro FMUs of the default regular run."""
    from hydroelastic.native import native_system
    s = native_system(_system(coupled_fmus, "modal", 0, 0, n=200), native_dir, ["linux64"])
    return s, {c.name: Path(c.fmu_path) for c in s.components}


def test_fmpy_validation_reports_no_problem(modal_native, coupled_fmus, native_dir):
    from fmpy.validation import validate_fmu
    from hydroelastic.native import native_system
    fem = native_system(_system(coupled_fmus, "fem", 1, 0, n=200), native_dir, ["linux64"])
    for path in [*modal_native[1].values(), *(Path(c.fmu_path) for c in fem.components)]:
        assert validate_fmu(str(path)) == [], path
        with zipfile.ZipFile(path) as zf:
            assert not any(n.endswith(".py") for n in zf.namelist())


def test_only_the_generated_file_skips_the_schema_check(modal_native, tmp_path):
    """The builder marks the native FMU it wrote (validated above); the master's parse
    skips the schema for that file only: a schema-breaking copy is refused unmarked, or
    marked for another version of the file, and read when its mark fits."""
    import os
    from fmpy.model_description import ValidationError
    from orchestrator import hosting
    src = modal_native[1]["structure"]
    assert hosting.generated_here(src)
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(bad, "w") as zo:
        for item in zi.infolist():
            data = zi.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'variableNamingConvention="structured"',
                                    b'variableNamingConvention="bogus"')
                assert b'"bogus"' in data
            zo.writestr(item, data)
    with pytest.raises(ValidationError):
        hosting.model_description(bad)
    st = bad.stat()
    mark = bad.with_suffix(hosting.GENERATED_SUFFIX)
    mark.write_text(f"{st.st_size} {st.st_mtime_ns + 1}")
    with pytest.raises(ValidationError):
        hosting.model_description(bad)
    mark.write_text(f"{st.st_size} {st.st_mtime_ns}")
    assert hosting.model_description(bad).variableNamingConvention == "bogus"
    os.utime(bad, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))     # changed since: checked
    with pytest.raises(ValidationError):
        hosting.model_description(bad)


def test_the_host_unpacks_its_own_binaries_only(modal_native, tmp_path):
    """The master's unpacked folder of an FMU: the model description, the resources and
    this platform's binaries; not the other platforms' (a native FMU carries five)."""
    import fmpy
    from orchestrator import hosting
    src = modal_native[1]["hydro"]
    fmu = tmp_path / "five.fmu"
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(fmu, "w") as zo:
        for item in zi.infolist():
            zo.writestr(item, zi.read(item))
        zo.writestr("binaries/win64/Hydro.dll", b"MZ")
    folder = Path(hosting.unpacked(fmu))
    hosting.release_unpacked(str(folder))
    got = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
    with zipfile.ZipFile(src) as zi:
        want = sorted(n for n in zi.namelist() if not n.endswith("/"))
    assert got == want and any(n.startswith(f"binaries/{fmpy.platform}/") for n in got)


def test_same_variables_units_ranges_as_the_python_fmu(modal_native, coupled_fmus):
    from fmpy import read_model_description
    for name, src in (("structure", coupled_fmus["modal"]["structure"]),
                      ("hydro", coupled_fmus["modal"]["hydro"])):
        a = read_model_description(str(src))
        b = read_model_description(str(modal_native[1][name]))
        key = lambda v: (v.name, v.valueReference, v.type, v.causality, v.variability,  # noqa
                         v.unit, v.min, v.max)
        assert [key(v) for v in a.modelVariables] == [key(v) for v in b.modelVariables]
        assert b.coSimulation.canGetAndSetFMUstate and b.coSimulation.canSerializeFMUstate
        assert not b.coSimulation.needsExecutionTool
        assert a.defaultExperiment.stopTime == b.defaultExperiment.stopTime


#: the messages the FMUs of _instance logged (a logger without fmpy's proxy, which keeps
#: one global Python logger: the master's, gone after its run)
MESSAGES = []


def _log(env, name, status, category, message):
    MESSAGES.append(message.decode())


def _instance(path, name="u"):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    import fmpy
    md = read_model_description(str(path))
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(_log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    s.instantiate(callbacks=cb)
    s._keep = cb
    return s, md, {v.name: v for v in md.modelVariables}


def test_state_get_set_and_serialise_restore_the_run(modal_native):
    _state_round_trip(modal_native[1]["hydro"], modal_native[0].step_size)


def _state_round_trip(path, h):
    """300 steps of a Hydro FMU, its state got and serialised, 60 more steps three times:
    on, after fmi2SetFMUstate, after the deserialised state: bit-identical."""
    s, md, v = _instance(path)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    n = sum(1 for k in v if k.startswith("v["))
    vin = [v[f"v[{i}]"].valueReference for i in range(1, n + 1)]
    out = [v[f"F[{i}]"].valueReference for i in range(1, n + 1)]

    def steps(k0, k1):
        rows = []
        for k in range(k0, k1):
            s.setReal(vin, list(0.1 * np.sin(0.3 * k + np.arange(n))))
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.getReal(out))
        return np.array(rows)
    steps(0, 300)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    a = steps(300, 360)
    s.setFMUstate(state)
    b = steps(300, 360)
    s.setFMUstate(s.deSerializeFMUstate(blob))
    c = steps(300, 360)
    assert np.max(np.abs(a)) > 0
    assert np.array_equal(a, b) and np.array_equal(a, c)
    s.freeFMUstate(state)
    s.terminate()
    s.freeInstance()


def test_a_parameter_or_step_the_operators_are_not_built_for_is_refused(modal_native,
                                                                       coupled_fmus, tmp_path):
    from fmpy.fmi1 import FMICallException
    path = modal_native[1]["hydro"]
    s, md, v = _instance(path)
    built = float(v["wave_frequency"].start)
    s.setReal([v["wave_frequency"].valueReference], [built])            # its value: fine
    MESSAGES.clear()
    with pytest.raises(FMICallException):
        s.setReal([v["wave_frequency"].valueReference], [1.5 * built])
    assert "this native FMU was built with wave_frequency" in MESSAGES[-1], MESSAGES
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    h = modal_native[0].step_size
    with pytest.raises(FMICallException):        # the step after a refused call (as pythonfmu)
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
    assert "were refused since the last step" in MESSAGES[-1]
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.5 * h)
    assert "operators are computed for the step h" in MESSAGES[-1], MESSAGES
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)    # the built step
    s.terminate()
    s.freeInstance()
    src = coupled_fmus["modal"]["structure"]
    with pytest.raises(NativeError, match="damping_ratio = 2.0 must be in"):
        build_native_fmu(src, tmp_path / "x.fmu", {"damping_ratio": 2.0}, platforms=["linux64"])
    with pytest.raises(NativeError, match="'dampingratio' is not a parameter"):
        build_native_fmu(src, tmp_path / "x.fmu", {"dampingratio": 0.1}, platforms=["linux64"])
    assert not (tmp_path / "x.fmu").exists()


# --- a plain C host -------------------------------------------------------------------------
def test_plain_c_host_couples_the_native_fmus_without_python(coupled_fmus, native_dir,
                                                              tmp_path):
    """A C host compiled here from fmpy's FMI 2 headers (dlopen, instantiate, initialise,
    step, free) couples the native Structure and Hydro FMUs of paper_barge by Jacobi with
    held inputs for 2000 steps: the result is the project's Jacobi run of the Python FMUs
    to 1e-10, and no libpython is mapped in the host."""
    from fmpy import extract, read_model_description
    from orchestrator.master import run
    from hydroelastic.native import native_system
    from orchestrator.system import Scheme
    system = _system(coupled_fmus, "modal", 0, 0, scheme=Scheme(kind="jacobi",
                                                                extrapolation="hold"),
                     structure_parameters={"force_interpolation": 0},
                     record=["structure.M[*]", "structure.w[*]"])
    ref = run(system)
    nat = native_system(system, native_dir, ["linux64"])
    host = tmp_path / "native_host"
    subprocess.run(["cc", "-O2", "-I", str(fmi_headers()), str(HERE / "native_host.c"), "-o",
                    str(host), "-ldl"], check=True)
    dirs, mds = {}, {}
    for c in nat.components:
        dirs[c.name] = extract(str(c.fmu_path), str(tmp_path / c.name))
        mds[c.name] = {v.name: v.valueReference
                       for v in read_model_description(str(c.fmu_path)).modelVariables}
    S, H = mds["structure"], mds["hydro"]
    n = sum(1 for k in S if k.startswith("F["))
    ns = sum(1 for k in S if k.startswith("M["))
    rec = [f"M[{j}]" for j in range(1, ns + 1)] + [f"w[{i}]" for i in range(1, n + 1)]
    assert all(S[f"F[{i}]"] == S["F[1]"] + i - 1 and H[f"v[{i}]"] == H["v[1]"] + i - 1
               for i in range(1, n + 1))
    res = subprocess.run([str(host), dirs["structure"], dirs["hydro"], str(N_STEPS),
                          repr(system.step_size), str(n), str(S["F[1]"]), str(S["v[1]"]),
                          str(H["v[1]"]), str(H["F[1]"]), str(len(rec)),
                          *(str(S[r]) for r in rec)], capture_output=True, text=True,
                         check=True)
    body, maps = res.stdout.split("maps:\n")
    assert maps.strip() == "", maps                  # no Python in the process
    Y = np.array([[float(x) for x in line.split()] for line in body.strip().splitlines()])
    assert Y.shape == (N_STEPS, 1 + len(rec))
    worst = 0.0
    for j, r in enumerate(rec):
        x = ref[f"structure.{r}"].values[1:]
        worst = max(worst, float(np.max(np.abs(Y[:, 1 + j] - x)) / np.max(np.abs(x))))
    print(f"\nplain C host vs the project's Jacobi run (Python FMUs): max rel {worst:.3g}")
    assert worst <= 1e-10
    assert np.max(np.abs(ref["structure.M[6]"].values)) > 1e7


# --- libcosim -------------------------------------------------------------------------------
def test_libcosim_runs_the_native_osp_export_bit_identically(tmp_path):
    pytest.importorskip("libcosimpy")
    from hydroelastic import export as X
    from orchestrator.ssd import read_ssd
    w = X.export_system("paper_barge", "modal", "osp", tmp_path / "osp", lambda_over_L=1.0,
                        n_steps=300, build_dir=tmp_path / "build", native=True)
    for fmu in w["osp"].parent.glob("*.fmu"):
        with zipfile.ZipFile(fmu) as zf:
            assert "resources/native.bin" in zf.namelist()
    ref = X.run_jacobi(read_ssd(w["osp"].parent), n_steps=300)
    r = X.run_libcosim(w["osp"].parent, loader="osp")
    c = X.compare(r, ref)
    print(f"\nlibcosim native OSP vs Jacobi: {c}")
    assert c["steps"] == 300 and c["not_identical"] == 0 and c["max_time_diff"] == 0.0
    assert np.max(np.abs(r["structure.M[6]"])) > 0


def test_cross_check_artefacts_of_the_native_fmus_re_simulate(tmp_path):
    """The FMI Cross-Check artefacts of the native FMUs (their default parameters), each
    re-simulated by fmpy.simulate_fmu against its _ref.csv."""
    from hydroelastic import export as X
    from orchestrator.crosscheck import check_cross_check
    written = X.cross_check(tmp_path / "xc", "paper_barge", n_steps=50, native=True)
    assert set(written) == {"StructureModal", "StructureFEM", "Hydro"}
    for model, d in written.items():
        with zipfile.ZipFile(d / f"{model}.fmu") as zf:
            assert "resources/native.bin" in zf.namelist()
        assert "no Python" in (d / "ReadMe.md").read_text()
        c = check_cross_check(d)
        assert c["rows"] == 51 and c["max_rel"] <= 1e-12, (model, c)


def test_run_with_native_fmus_from_the_command_line(tmp_path, monkeypatch, capsys):
    """``hydroelastic run --fmus native``: the run's master runs native FMUs (built for it
    into the cache folder), and its result file says so."""
    import xarray as xr
    from hydroelastic.cli import main
    from hydroelastic.native import FMUS_VARIABLE
    monkeypatch.setenv(FMUS_VARIABLE, "python")          # restored after the test
    code = main(["run", "--case", "paper_barge", "--structure", "modal", "--fmus", "native",
                 "--t-end", "30", "--out", str(tmp_path / "run"), "--no-figures"])
    out = capsys.readouterr().out
    assert code == 0, out
    (nc,) = (tmp_path / "run").glob("*.nc")
    with xr.open_dataset(nc) as ds:
        assert ds.attrs["fmus"].startswith("native"), ds.attrs


def test_build_native_from_the_command_line(tmp_path, capsys):
    """``hydroelastic build --native``: beside the Python FMU its native twin, for the FMU's
    start values and DefaultExperiment step; a platform that does not exist is one line."""
    from fmpy import read_model_description
    from hydroelastic.cli import main
    out = tmp_path / "fmus"
    code = main(["build", "--case", "paper_barge", "--structure", "modal", "--no-hydro",
                 "--native", "--platforms", "linux64", "--out", str(out)])
    assert code == 0, capsys.readouterr()
    py, nat = out / "paper_barge_structure_modal_modal.fmu", \
        out / "paper_barge_structure_modal_modal_native.fmu"
    a, b = read_model_description(str(py)), read_model_description(str(nat))
    assert a.defaultExperiment.stepSize == b.defaultExperiment.stepSize
    assert [v.name for v in a.modelVariables] == [v.name for v in b.modelVariables]
    capsys.readouterr()
    code = main(["build", "--case", "paper_barge", "--structure", "modal", "--no-hydro",
                 "--native", "--platforms", "linux32", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "linux32" in err[0] and "linux64" in err[0], err
