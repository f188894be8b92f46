"""Result files that explain themselves: a run as an xarray Dataset with dimensions, units
and provenance, and CSV files with units in their headers.

The master records flat signals (``structure.M[3]``, ``hydro.eta``); this module turns a
regular-wave run into

- ``bending_moment(time, x)``, ``shear_force(time, x)``, ``deflection(time, x)``
  (the interface displacement reconstructed at the output sections from the basis,
  w(x) = sum_i phi_i(x) w_i), ``heave(time)``, ``pitch(time)``,
  ``modal_amplitude(time, mode)``, ``excitation_force(time, dof)``,
  ``wave_elevation(time)``, with coordinates ``x`` (m) and ``x_over_L``;
- the steady amplitudes and phases of the co-simulation and of the frequency-domain
  reference (``bending_moment_amplitude(x)``, ``..._phase(x)``, ``..._fd``);
- CF attributes (``units``, ``long_name``, ``standard_name`` where one exists,
  ``Conventions``) and the provenance: the case file text, the package version, the
  FMUs' SHA-256, the scheme, the step, the database key.

Phases (docs/conventions.md section 2): a response y(t) = |y| cos(omega t + phase) with
the wave elevation at midship eta = A cos(omega t); phase > 0 leads the crest.  A complex
amplitude X of the exp(-i omega t) convention has phase = -arg(X).

CSV convention: one header row, each column ``name [unit]``; a quantity at a section is
``name@x=143.3m [unit]`` (x in m, printed with up to 10 significant digits).
"""
from __future__ import annotations

import csv
import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import xarray as xr

from orchestrator.files import atomic_path

#: the quantities at the output sections: name -> (recorded prefix, units, long name)
SECTION_QUANTITIES = {
    "bending_moment": ("M", "N m", "vertical bending moment (sagging positive)"),
    "shear_force": ("V", "N", "vertical shear force (V = dM/dx)"),
    "deflection": ("w", "m", "vertical deflection of the beam axis (up positive, rigid "
                             "motion included)"),
}
#: frequency-domain variable of each section quantity (hydroelastic.frequency_domain)
FD_NAME = {"bending_moment": "bending_moment", "shear_force": "shear_force"}

_BASES: dict = {}


def section_basis(case, basis: str) -> np.ndarray:
    """The interface fields at the output sections, (n_dof, n_sections): deflection at the
    sections = w_dof @ section_basis (cached per case and basis)."""
    from .structure import basis_from_case
    key = (case.key(), basis)
    if key not in _BASES:
        _BASES[key] = np.asarray(basis_from_case(case, basis)(np.asarray(case.x_sections)))
    return _BASES[key]


def recorded_deflection(ds, case, basis: str) -> np.ndarray:
    """Deflection (n_t, n_sections) of a master record with ``structure.w[i]``."""
    phi = section_basis(case, basis)
    W = np.stack([ds[f"structure.w[{i + 1}]"].values for i in range(phi.shape[0])], axis=1)
    return W @ phi


def phase_deg(X) -> np.ndarray:
    """Phase in degrees relative to the wave crest at midship of exp(-i omega t) amplitudes."""
    return np.degrees(-np.angle(np.asarray(X)))


def fmt_x(x: float) -> str:
    """A coordinate without float noise: 28.66, not 28.660000000000004."""
    return f"{float(x):.10g}"


def _sha256(path) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


def provenance(case, prepared=None, system=None) -> dict:
    """Global attributes naming where a result comes from."""
    from .version import __version__
    text = ""
    if case.source and Path(case.source).is_file():
        text = Path(case.source).read_text(encoding="utf-8", errors="replace")
    attrs = dict(Conventions="CF-1.8", source=f"hydroelastic {__version__}",
                 institution="hydroelastic toolkit", case_name=case.name,
                 case_key=case.key(), case_file=str(case.source), case_file_text=text,
                 phase_convention="y = |y| cos(omega t + phase), eta_midship = A cos(omega t)",
                 x_convention="x from the aft end (or the AP) to the bow, z up")
    if prepared is not None:
        attrs.update(structure=prepared.structure, basis=prepared.basis,
                     database_key=str(prepared.database.attrs.get("database_key", "")),
                     structure_fmu=str(prepared.structure_fmu),
                     structure_fmu_sha256=_sha256(prepared.structure_fmu),
                     hydro_fmu=str(prepared.hydro_fmu),
                     hydro_fmu_sha256=_sha256(prepared.hydro_fmu))
    if system is not None:
        attrs.update(step_size=float(system.step_size),
                     scheme=json.dumps(asdict(system.scheme), default=str))
    return attrs


def _coords(case, ds):
    xs = np.asarray(case.x_sections, float)
    return {"time": ("time", ds["time"].values, dict(units="s", standard_name="time",
                                                     long_name="time")),
            "x": ("x", xs, dict(units="m", long_name="x of the output section, from the aft "
                                                      "end (or the AP)")),
            "x_over_L": ("x", np.round(xs / case.length, 9),
                         dict(units="1", long_name="x / L"))}


def run_dataset(case, ds, prepared, system=None, run=None, status="completed") -> xr.Dataset:
    """The self-describing Dataset of a regular-wave run (``run``: a WaveRun for the steady
    amplitudes and the FD reference; without it the time series only)."""
    coords = _coords(case, ds)
    n_x = len(case.x_sections)
    data = {}
    for name, (prefix, units, long) in SECTION_QUANTITIES.items():
        if prefix == "w":
            if "structure.w[1]" not in ds:
                continue
            values = recorded_deflection(ds, case, prepared.basis)
        else:
            values = np.stack([ds[f"structure.{prefix}[{j + 1}]"].values
                               for j in range(n_x)], axis=1)
        data[name] = (("time", "x"), values, dict(units=units, long_name=long))
    if "structure.q[1]" in ds:
        data["heave"] = ("time", ds["structure.q[1]"].values,
                         dict(units="m", long_name="heave at the centre of gravity (up +)"))
        data["pitch"] = ("time", ds["structure.q[2]"].values,
                         dict(units="rad", long_name="pitch (bow up +)"))
    if "hydro.eta" in ds:
        data["wave_elevation"] = ("time", ds["hydro.eta"].values, dict(
            units="m", long_name="incident wave elevation at midship",
            standard_name="sea_surface_height_above_mean_sea_level"))
    for k, v in ds.data_vars.items():
        if k in ("iterations", "residual"):
            data[k] = (("time",), v.values, dict(v.attrs))
    out = xr.Dataset(data, coords=coords)
    if run is not None:
        _add_amplitudes(out, run)
    out.attrs.update(provenance(case, prepared, system))
    out.attrs.update(title=f"{case.name}: regular-wave co-simulation ({prepared.structure} "
                           f"structure)", status=status)
    if run is not None:
        out.attrs.update(lambda_over_L=float(run.lambda_over_L), omega=float(run.omega),
                         wave_amplitude=float(case.wave_amplitude),
                         settled=int(bool(run.settled)))
    return out


def _add_amplitudes(out, run) -> None:
    units = {"M": "N m", "V": "N", "w": "m"}
    names = {"M": "bending_moment", "V": "shear_force", "w": "deflection"}
    for key, name in names.items():
        if key not in run.amplitudes:
            continue
        for suffix, amp, ph in (("", run.amplitudes, run.phases),
                                ("_fd", run.reference, run.reference_phases)):
            src = "co-simulation" if not suffix else "frequency-domain reference"
            out[f"{name}_amplitude{suffix}"] = ("x", np.asarray(amp[key]), dict(
                units=units[key], long_name=f"steady amplitude of the {name.replace('_', ' ')}"
                                            f" ({src})"))
            if key in ph:
                out[f"{name}_phase{suffix}"] = ("x", np.asarray(ph[key]), dict(
                    units="degree", long_name=f"phase of the {name.replace('_', ' ')} "
                                              f"relative to the wave crest at midship ({src})"))


def _csv_columns(out: xr.Dataset):
    cols = [("time [s]", out["time"].values)]
    for name in ("wave_elevation", "heave", "pitch"):
        if name in out:
            cols.append((f"{name} [{out[name].attrs['units']}]", out[name].values))
    for name in SECTION_QUANTITIES:
        if name in out:
            u = out[name].attrs["units"]
            for j, x in enumerate(out["x"].values):
                cols.append((f"{name}@x={fmt_x(x)}m [{u}]", out[name].values[:, j]))
    return cols


def write_run(out: xr.Dataset, out_dir, stem: str) -> dict:
    """``<stem>.nc`` (the Dataset) and ``<stem>.csv`` (its time series), atomically."""
    from orchestrator.results import _to_netcdf
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    nc, path_csv = out_dir / f"{stem}.nc", out_dir / f"{stem}.csv"
    with atomic_path(nc) as tmp:
        _to_netcdf(out, tmp)
    cols = _csv_columns(out)
    with atomic_path(path_csv) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([c[0] for c in cols])
        w.writerows(zip(*[[repr(float(v)) for v in c[1]] for c in cols]))
    return {"netcdf": nc, "csv": path_csv}


def amplitude_table_row(case, x, j, amplitudes, phases, reference, reference_phases,
                        structure) -> dict:
    """One row of ``amplitudes.csv``: dimensional amplitudes, phases and the FD values at
    one section (columns with units)."""
    sc = case.scales()
    row = {"structure": structure, "x [m]": fmt_x(x), "x/L [-]": fmt_x(round(x / case.length, 9))}
    for key, name, unit, scale in (("M", "bending_moment", "N m", sc["M"]),
                                   ("V", "shear_force", "N", sc["V"]),
                                   ("w", "deflection", "m", case.wave_amplitude)):
        if key not in amplitudes:
            continue
        row[f"{name} [{unit}]"] = amplitudes[key][j]
        row[f"{name} FD [{unit}]"] = reference[key][j]
        row[f"{name} phase [deg]"] = phases[key][j]
        row[f"{name} phase FD [deg]"] = reference_phases[key][j]
        if key != "w":
            row[f"{name}/{_SCALE_NAME[key]} [-]"] = amplitudes[key][j] / scale
        else:
            row["deflection/A [-]"] = amplitudes[key][j] / scale
    return row


_SCALE_NAME = {"M": "(rho g A L^2 B)", "V": "(rho g A L B)"}


#: the nondimensional RAO quantities: row key -> (variable, normalisation, long name)
RAO_QUANTITIES = {
    "M": ("bending_moment", "VBM / (rho g A L^2 B)", "vertical bending moment RAO"),
    "V": ("shear_force", "VSF / (rho g A L B)", "vertical shear force RAO"),
    "w": ("deflection", "w / A", "deflection RAO"),
}


def rao_dataset(case, rows, prepared=None) -> xr.Dataset:
    """``rao.nc``: the RAOs of a sweep over (structure, lambda_over_L, x), co-simulation and
    frequency domain (``_fd``), nondimensional with their normalisation in the attributes,
    phases in degrees relative to the wave crest at midship."""
    structures = sorted({r["structure"] for r in rows}, key=["modal", "fem"].index)
    lols = sorted({float(r["lambda_over_L"]) for r in rows})
    n_s, n_l, n_x = len(structures), len(lols), len(case.x_sections)
    sc = dict(case.scales(), w=case.wave_amplitude)
    data = {}
    for key, (name, norm, long) in RAO_QUANTITIES.items():
        for suffix, amp_key, ph_key in (("", "amplitudes", "phases"),
                                        ("_fd", "reference", "reference_phases")):
            A = np.full((n_s, n_l, n_x), np.nan)
            P = np.full((n_s, n_l, n_x), np.nan)
            for r in rows:
                if key not in r[amp_key]:
                    continue
                i, k = structures.index(r["structure"]), lols.index(float(r["lambda_over_L"]))
                A[i, k] = np.asarray(r[amp_key][key]) / sc[key]
                P[i, k] = np.asarray(r.get(ph_key, {}).get(key, [np.nan] * n_x))
            src = "co-simulation" if not suffix else "frequency-domain reference"
            data[f"{name}_rao{suffix}"] = (("structure", "lambda_over_L", "x"), A, dict(
                units="1", long_name=f"{long} ({src})", normalisation=norm))
            data[f"{name}_phase{suffix}"] = (("structure", "lambda_over_L", "x"), P, dict(
                units="degree", long_name=f"{long} phase relative to the wave crest at "
                                          f"midship ({src})"))
    xs = np.asarray(case.x_sections, float)
    omega = [case.wave_frequency(l) for l in lols]
    out = xr.Dataset(data, coords={
        "structure": ("structure", structures),
        "lambda_over_L": ("lambda_over_L", lols, dict(units="1", long_name="wave length / L")),
        "omega": ("lambda_over_L", omega, dict(units="rad/s", long_name="wave frequency")),
        "x": ("x", xs, dict(units="m", long_name="x of the output section")),
        "x_over_L": ("x", np.round(xs / case.length, 9), dict(units="1"))})
    out.attrs.update(provenance(case))
    out.attrs.update(title=f"{case.name}: response amplitude operators",
                     normalisation="VBM / (rho g A L^2 B), VSF / (rho g A L B), w / A, "
                                   "with A the wave amplitude, L and B the hull's",
                     rho=case.rho, g=case.g, wave_amplitude=case.wave_amplitude,
                     length=case.length, breadth=case.breadth)
    return out


def write_dataset(out: xr.Dataset, path) -> Path:
    """Write a Dataset to NetCDF atomically."""
    from orchestrator.results import _to_netcdf
    with atomic_path(path) as tmp:
        _to_netcdf(out, tmp)
    return Path(path)
