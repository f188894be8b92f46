"""FMI Cross-Check artefacts of FMUs, and their check with ``fmpy.simulate_fmu``.

Layout (FMI Cross-Check rules): ``<out>/fmus/2.0/cs/<platform>/<tool>/<version>/<Model>/``
(:func:`cross_check_root`) with ``<Model>.fmu``, ``<Model>_in.csv`` (inputs at
the communication points), ``<Model>_ref.csv`` (every Real output at
t_0 .. t_N), ``<Model>_ref.opt`` (StartTime, StopTime, StepSize, RelTol) and
``ReadMe.md``, written by :func:`write_cross_check_model`.  The references are
computed by :func:`drive_fmu`, which drives the FMU through fmpy's FMI 2 API
with the inputs set at t_n before ``doStep(t_n, h)`` (what
``fmpy.simulate_fmu`` does with an input table); :func:`check_cross_check`
re-simulates a folder with ``fmpy.simulate_fmu`` and compares.
"""
from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from .files import atomic_path, write_text
from .hosting import extracted
from .ssd import fmt_real


def cross_check_root(out, tool: str, version: str, platform: str = "linux64") -> Path:
    """``<out>/fmus/2.0/cs/<platform>/<tool>/<version>``: the folder of a tool's models."""
    return Path(out) / "fmus" / "2.0" / "cs" / platform / tool / version


def drive_fmu(fmu, inputs: dict, h: float, n: int, outputs=None):
    """Drive one FMU as fmpy.simulate_fmu does: inputs (arrays over t_0..t_N) set at t_n,
    then doStep(t_n, h); outputs at t_0 .. t_N (default: every Real output).

    Returns ``(names, array (N+1, k))``.
    """
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = outputs or [v.name for v in md.modelVariables
                          if v.causality == "output" and v.type == "Real"]
    d = extracted(fmu)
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


def write_xc_csv(path: Path, t, names, columns):
    """A Cross-Check CSV: quoted header ``"time","name"...``, shortest round-trip floats."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, quoting=csv.QUOTE_NONE, escapechar="\\")
        fh.write(",".join(f'"{n}"' for n in ["time"] + list(names)) + "\n")
        for k in range(len(t)):
            w.writerow([repr(float(t[k]) + 0.0)] + [repr(float(c[k]) + 0.0) for c in columns])


def write_cross_check_model(folder, model: str, fmu, inputs: dict, h: float, n_steps: int,
                            readme: str) -> Path:
    """Write one model's Cross-Check folder (created if missing) and return it.

    ``inputs``: ``{input name: values at t_0 .. t_N}`` (held over each step);
    ``readme``: the text of ``ReadMe.md``.  The FMU is copied in and driven by
    :func:`drive_fmu` for the reference outputs.
    """
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    t = np.arange(n_steps + 1) * h
    shutil.copy2(fmu, d / f"{model}.fmu")
    names, y = drive_fmu(d / f"{model}.fmu", inputs, h, n_steps)
    write_xc_csv(d / f"{model}_in.csv", t, list(inputs), [inputs[k] for k in inputs])
    write_xc_csv(d / f"{model}_ref.csv", t, names, [y[:, i] for i in range(len(names))])
    write_text(d / f"{model}_ref.opt",
        f"StartTime, 0.0\nStopTime, {fmt_real(n_steps * h)}\n"
        f"StepSize, {fmt_real(h)}\nRelTol, 1e-06\n")
    write_text(d / "ReadMe.md", readme)
    return d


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
    # simulate_fmu takes an unpacked FMU folder too (see hosting.extracted for why)
    res = simulate_fmu(extracted(folder / f"{model}.fmu"), start_time=opts["StartTime"],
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
