"""Design values of one finished sea state: time domain beside frequency domain.

:func:`analyse_record` turns one co-simulation record (VBM, VSF and the vertical
deflection at every output section) into the rows of ``short_term.csv``
(:data:`SHORT_TERM_COLUMNS`) and, with
section moduli, of ``fatigue.csv`` (:data:`FATIGUE_COLUMNS`); :func:`write_state`
writes them per sea state (``loads_<name>.csv``, ``loads_<name>.nc`` with the
response spectra) and the midship figures.  Columns and units: docs/design-loads.md.
"""
from __future__ import annotations

import csv
import logging
import math
from pathlib import Path

import numpy as np

from orchestrator.files import atomic_path

from . import fatigue, short_term, spectral

LOG = logging.getLogger(__name__)

SHORT_TERM_COLUMNS = (
    "name", "group", "seed", "quantity", "unit", "x_section", "x_over_L", "duration_stats_s",
    "td_std", "fd_std", "fd_std_se_gauss", "td_mean", "td_max_pos", "td_max_neg",
    "td_n_peaks", "td_n_troughs", "td_upcrossing_rate_hz", "fd_upcrossing_rate_hz",
    "fd_peak_rate_hz", "fd_m0", "fd_m2", "fd_m4", "fd_alpha2", "fd_eps",
    "td_weibull_shape_pos", "td_weibull_scale_pos", "td_weibull_shape_neg",
    "td_weibull_scale_neg", "td_mpm_weibull_pos", "td_mpm_weibull_neg", "fd_mpm_rayleigh",
    "td_ks_p_pos", "td_ks_p_neg", "split_omega", "td_std_wf", "td_std_hf", "fd_std_wf",
    "fd_std_hf", "td_max_pos_wf", "td_max_neg_wf", "td_max_abs_hf")
FATIGUE_COLUMNS = (
    "name", "group", "seed", "x_section", "x_over_L", "section_modulus_m3", "scf", "sn_curve",
    "duration_stats_s", "td_stress_std_mpa", "fd_stress_std_mpa", "damage_rainflow",
    "damage_rainflow_wf", "springing_share_rainflow", "damage_narrow_band",
    "damage_range_counting", "damage_dirlik", "damage_dirlik_wf", "springing_share_dirlik",
    "damage_rainflow_per_year")


def _fd_row(sp, q, j):
    s, wf, hf = sp.stats[q], sp.wf[q], sp.hf[q]
    g = lambda d, k: float(np.atleast_1d(d[k])[j])
    return dict(fd_std=g(s, "std"), fd_std_se_gauss=g(s, "std") * float(sp.se_gauss[q][j]),
                fd_upcrossing_rate_hz=g(s, "nu0"), fd_peak_rate_hz=g(s, "nu_p"),
                fd_m0=g(s, "m0"), fd_m2=g(s, "m2"), fd_m4=g(s, "m4"), fd_alpha2=g(s, "alpha2"),
                fd_eps=g(s, "eps"), fd_mpm_rayleigh=g(s, "mpm"), fd_std_wf=g(wf, "std"),
                fd_std_hf=g(hf, "std"))


def _td_row(st):
    keys = ("std", "mean", "max_pos", "max_neg", "n_peaks", "n_troughs",
            "weibull_shape_pos", "weibull_scale_pos", "weibull_shape_neg", "weibull_scale_neg",
            "mpm_weibull_pos", "mpm_weibull_neg", "ks_p_pos", "ks_p_neg", "std_wf", "std_hf",
            "max_pos_wf", "max_neg_wf", "max_abs_hf")
    out = {f"td_{k}": st[k] for k in keys}
    out["td_upcrossing_rate_hz"] = st["upcrossing_rate"]
    return out


def record_series(rec: dict, case, deflection: str = "elastic") -> dict:
    """The series of a record per quantity, (n_t, n_sections): ``M``, ``V`` and, when the
    record has the deflection (``w_all``, ``heave``, ``pitch``), ``w`` as
    :func:`hydroelastic.loads.deflection.girder_deflection` of kind ``deflection``."""
    from .deflection import girder_deflection
    out = {"M": np.asarray(rec["M_all"]), "V": np.asarray(rec["V_all"])}
    if rec.get("w_all") is not None:
        out["w"] = girder_deflection(rec["w_all"], rec["heave"], rec["pitch"], case,
                                     deflection)
    return out


def analyse_record(rec: dict, transfer, case, *, split_fraction=short_term.SPLIT_FRACTION,
                   moduli=None, curve=None, scf: float = 1.0) -> dict:
    """Short-term (and fatigue) rows of one record.

    ``rec`` holds the sea state (``Hs``, ``Tp``, ``gamma``, ``spectrum``, ``seed``,
    ``name``, ``group``), ``dt``, ``t_stats_start``, ``time`` and the series
    ``M_all``, ``V_all`` (n_t, n_sections) and, for the deflection rows, ``w_all``,
    ``heave``, ``pitch`` (:func:`record_series`; the deflection of the kind of
    ``transfer.deflection``).  Returns ``short_term`` and ``fatigue`` row lists, the
    ``spectra`` (:class:`spectral.StateSpectra`) and the midship ``peaks`` for the
    figures.
    """
    t = np.asarray(rec["time"])
    sel = t >= rec["t_stats_start"] - 1e-9
    dt = float(rec["dt"])
    duration = int(sel.sum()) * dt
    split = split_fraction * transfer.two_node_omega
    sp = spectral.state_spectra(transfer, rec, duration, split)
    xs = list(case.x_sections)
    jm = case.midship_section
    base = dict(name=rec["name"], group=rec.get("group", rec["name"]), seed=rec["seed"],
                duration_stats_s=duration, split_omega=split)
    rows, frows, peaks = [], [], {}
    from .deflection import quantity_label
    kind = getattr(transfer, "deflection", "elastic")
    series = record_series(rec, case, kind)
    label = lambda q: quantity_label(q, kind)           # noqa: E731 - w_elastic, w_total
    arrays = {q: ([], []) for q in series}
    for q, Y in series.items():
        Y = Y[sel]
        for j, x in enumerate(xs):
            fd = _fd_row(sp, q, j)
            st = short_term.record_statistics(Y[:, j], dt, split, sigma_fd=fd["fd_std"])
            rows.append(dict(base, quantity=label(q), unit=spectral.UNITS[q], x_section=x,
                             x_over_L=x / case.length, **_td_row(st), **fd))
            arrays[q][0].append(st["_peaks"])
            arrays[q][1].append(st["_troughs"])
            if q == "M" and j == jm:
                peaks = dict(peaks=st["_peaks"], troughs=st["_troughs"], sigma=fd["fd_std"],
                             w_pos=(st["weibull_shape_pos"], st["weibull_scale_pos"]),
                             w_neg=(st["weibull_shape_neg"], st["weibull_scale_neg"]))
            if q == "M" and moduli is not None:
                frows.append(_fatigue_row(base, Y[:, j], dt, sp, j, x, case, moduli[j], scf,
                                          curve, duration, split))
    return dict(short_term=rows, fatigue=frows, spectra=sp, peaks=peaks, cycles=arrays)


def _padded(arrays) -> np.ndarray:
    """Ragged per-section arrays as (n_max, n_sections), NaN-padded."""
    n = max([a.size for a in arrays] + [1])
    out = np.full((n, len(arrays)), np.nan)
    for j, a in enumerate(arrays):
        out[:a.size, j] = a
    return out


def _fatigue_row(base, m, dt, sp, j, x, case, Z, scf, curve, duration, split):
    s = fatigue.stress(m, Z, scf)
    s_wf = fatigue.stress(short_term.split_wf_hf(m, dt, split)[0], Z, scf)
    d_rf = fatigue.rainflow_damage(s, curve)
    d_rf_wf = fatigue.rainflow_damage(s_wf, curve)
    k = (scf / Z / 1e6) ** 2
    S = sp.S["M"][:, j] * k
    m_all = spectral.moments(sp.omega, S)
    m_wf = spectral.moments(sp.omega, np.where(sp.omega <= split, S, 0.0))
    dd = fatigue.spectral_damage(m_all, duration, curve)
    dd_wf = fatigue.spectral_damage(m_wf, duration, curve)
    share = lambda tot, wf: (1 - wf / tot) if tot > 0 else math.nan
    return dict(base, x_section=x, x_over_L=x / case.length, section_modulus_m3=float(Z),
                scf=scf, sn_curve=curve.name, td_stress_std_mpa=float(np.std(s)),
                fd_stress_std_mpa=math.sqrt(m_all[0]), damage_rainflow=d_rf,
                damage_rainflow_wf=d_rf_wf, springing_share_rainflow=share(d_rf, d_rf_wf),
                damage_narrow_band=dd["narrow_band"], damage_range_counting=dd["range_counting"],
                damage_dirlik=dd["dirlik"], damage_dirlik_wf=dd_wf["dirlik"],
                springing_share_dirlik=share(dd["dirlik"], dd_wf["dirlik"]),
                damage_rainflow_per_year=d_rf / duration * 365.25 * 86400)


def squared(unit: str) -> str:
    """The square of a unit: ``N m`` -> ``N2 m2``."""
    return " ".join(f"{tok}2" for tok in unit.split())


def column_unit(column: str, unit: str) -> str:
    """The unit of a :data:`SHORT_TERM_COLUMNS` column of a quantity in ``unit``."""
    if column in ("fd_m0",):
        return squared(unit)
    if column == "fd_m2":
        return f"{squared(unit)} rad2/s2"
    if column == "fd_m4":
        return f"{squared(unit)} rad4/s4"
    if column.endswith("_hz"):
        return "Hz"
    if column in ("duration_stats_s",):
        return "s"
    if column == "split_omega":
        return "rad/s"
    if ("shape" in column or "ks_p" in column or column.startswith(("td_n_", "fd_alpha2",
                                                                    "fd_eps")) or
            column == "seed"):
        return "1"
    return unit


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer,)):
        return str(int(v))
    return v


#: design-load columns of text (no unit): their headers are the name alone
TEXT_COLUMNS = frozenset({"name", "group", "quantity", "unit", "spectrum", "structure",
                          "sn_curve", "level", "period"})
#: design-load columns of a fixed unit (CSV spelling, docs/design-loads.md)
FIXED_UNITS = {
    "Hs": "m", "Tp": "s", "T_given": "s", "heading_deg": "deg", "duration_s": "s",
    "duration_stats_s": "s", "gamma": "-", "seed": "-", "dt": "s", "x_section": "m",
    "x_over_L": "-", "t_stats_start": "s", "n_samples": "-", "section": "-", "n_seeds": "-",
    "p": "-", "occurrences": "-", "count": "-", "weight": "-", "sea_states": "-",
    "cycles": "-", "probability_per_cycle": "-", "exceedance_per_cycle": "-",
    "wave_energy_fraction": "-", "contribution": "-", "scf": "-",
    "section_modulus_m3": "m3", "split_omega": "rad/s", "nu0_hz": "Hz",
    "life_dirlik_years": "year", "std_M": "N m", "max_M": "N m", "min_M": "N m",
    "max_abs_M": "N m", "ur_s11_hog": "N m", "ur_s11_sag": "N m", "speed_kn": "kn",
    "screened": "-", "screen": "-", "spectral_share_pos": "-", "spectral_share_neg": "-",
    "time_domain_cells": "-", "time_domain_probability": "-",
}


def design_unit(column: str, unit: str = "unit") -> str | None:
    """The CSV unit of a design-load column (None: a text column), ``unit`` the unit of
    the table's quantity, or ``"unit"``: the row's ``unit`` column (short_term.csv holds
    M, V and w rows; its header ``td_std [unit]`` reads "in the row's unit").

    Raises
    ------
    ValueError
        A column this table of units does not know (a new column needs its unit here).
    """
    base = column[:-3] if column.endswith("_se") else column
    if base in TEXT_COLUMNS:
        return None
    if base in FIXED_UNITS:
        return FIXED_UNITS[base]
    if base.endswith("_mpa"):
        return "MPa"
    if base.endswith("_hz"):
        return "Hz"
    if base.startswith("damage_") and base.endswith("_per_s"):
        return "1/s"
    if base.endswith("_per_year"):
        return "1/year"
    if base.startswith(("damage_", "springing_share")):
        return "-"
    if base == "m0":
        return squared(unit)
    if base in ("std", "value", "value_pos", "value_neg", "value_spectral"):
        return unit
    if base.startswith(("td_", "fd_")) and base in SHORT_TERM_COLUMNS:
        u = column_unit(base, unit)
        return "-" if u == "1" else u
    raise ValueError(f"design-load column {column!r} has no unit in "
                     f"hydroelastic.loads.report.design_unit")


def write_table(path, rows, columns, unit: str = "unit") -> Path:
    """A CSV of dict rows with the given columns, atomically; the headers are
    ``name [unit]`` (:func:`design_unit` with the table's quantity ``unit``)."""
    from ..results import csv_header
    header = [csv_header(c, design_unit(c, unit)) for c in columns]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([_fmt(r.get(c, "")) for c in columns])
    return Path(path)


def write_state(result: dict, rec: dict, out_dir, case, figures: bool = True) -> list:
    """``loads_<name>.csv`` (+ ``fatigue_<name>.csv``), ``loads_<name>.nc`` and, with
    ``figures``, ``spectrum_<name>.png`` and ``peaks_<name>.png`` (midship VBM)."""
    import xarray as xr
    out = Path(out_dir)
    name = rec["name"]
    files = [write_table(out / f"loads_{name}.csv", result["short_term"], SHORT_TERM_COLUMNS)]
    if result["fatigue"]:
        files.append(write_table(out / f"fatigue_{name}.csv", result["fatigue"],
                                 FATIGUE_COLUMNS))
    sp = result["spectra"]
    data = {"S_wave": ("omega", sp.S_wave, {"unit": "m2 s/rad", "description": "wave spectrum"})}
    for q in sp.S:
        data[f"S_{q}"] = (("omega", "x_section"), sp.S[q], {
            "unit": f"{spectral.UNITS[q]}2 s/rad", "description": f"response spectrum |H|^2 S "
                                                                 f"of {q}"})
    num = [c for c in SHORT_TERM_COLUMNS if c not in ("name", "group", "quantity", "unit",
                                                     "x_section", "x_over_L")]
    for q in sp.S:
        rows = [r for r in result["short_term"] if r["quantity"] in (q, f"{q}_elastic",
                                                                     f"{q}_total")]
        if not rows:                  # a record without the deflection (resumed, older)
            continue
        for c in num:
            data[f"{q}_{c}"] = ("x_section", np.array([float(r[c]) for r in rows]),
                                {"unit": column_unit(c, spectral.UNITS[q])})
    for q, (pk, tr) in result.get("cycles", {}).items():
        data[f"{q}_peaks"] = ((f"{q}_peak", "x_section"), _padded(pk), {
            "unit": spectral.UNITS[q], "description": "cycle maxima (largest value between "
                                                      "zero up-crossings), NaN-padded"})
        data[f"{q}_troughs"] = ((f"{q}_trough", "x_section"), _padded(tr), {
            "unit": spectral.UNITS[q], "description": "cycle minima magnitudes (between zero "
                                                      "down-crossings), NaN-padded"})
    attrs = {k: v for k, v in rec.items() if isinstance(v, (int, float, str)) and
             not isinstance(v, bool)}
    ds = xr.Dataset(data, coords={"omega": ("omega", sp.omega, {"unit": "rad/s"}),
                                  "x_section": ("x_section", np.asarray(case.x_sections),
                                                {"unit": "m"})}, attrs=attrs)
    from ..results import cf_units
    with atomic_path(out / f"loads_{name}.nc") as tmp:
        cf_units(ds).to_netcdf(tmp)
    files.append(out / f"loads_{name}.nc")
    if figures:
        files += _figures(result, rec, out, case)
    return files


def _figures(result, rec, out, case) -> list:
    from . import figures as fig
    sp, pk = result["spectra"], result["peaks"]
    j = case.midship_section
    xl = case.x_sections[j] / case.length
    head = f"{case.name} {rec.get('structure', '')} {rec['name']}: Hs {rec['Hs']:g} m, " \
           f"Tp {rec['Tp']:g} s"
    files = [fig.spectrum_figure(sp.omega, sp.S_wave, sp.S["M"][:, j],
                                 f"{head}\nVBM at x/L = {xl:.2f}", out / f"spectrum_{rec['name']}.png",
                                 split_omega=sp.split_omega, two_node=sp.two_node_omega)]
    if pk:
        files.append(fig.peaks_figure(pk["peaks"], pk["troughs"], pk["sigma"], pk["w_pos"],
                                      pk["w_neg"], f"{head}\nVBM cycle maxima (+ sagging) and "
                                      f"minima (- hogging) at x/L = {xl:.2f}",
                                      out / f"peaks_{rec['name']}.png"))
    return files


def scatter_damage(fatigue_rows, occurrences: dict) -> list:
    """Damage per year over the sea states, weighted by their ``occurrences``: per section
    sum_g p_g mean_seeds(D_g / T_g) x 365.25 d (rainflow, its WF part, Dirlik, narrow
    band), and springing's share of the weighted rainflow damage."""
    total = sum(occurrences.values())
    if not total > 0:
        raise ValueError("fatigue over the sea states: the occurrences sum to 0")
    year = 365.25 * 86400
    out = {}
    groups = {}
    for r in fatigue_rows:
        groups.setdefault((r["x_section"], r["group"]), []).append(r)
    for (x, g), rs in groups.items():
        p = occurrences.get(g, 0.0) / total
        row = out.setdefault(x, dict(x_section=x, x_over_L=rs[0]["x_over_L"],
                                     section_modulus_m3=rs[0]["section_modulus_m3"],
                                     sn_curve=rs[0]["sn_curve"], rainflow_per_year=0.0,
                                     rainflow_wf_per_year=0.0, dirlik_per_year=0.0,
                                     narrow_band_per_year=0.0))
        for key, col in (("rainflow_per_year", "damage_rainflow"),
                         ("rainflow_wf_per_year", "damage_rainflow_wf"),
                         ("dirlik_per_year", "damage_dirlik"),
                         ("narrow_band_per_year", "damage_narrow_band")):
            row[key] += p * year * float(np.mean([r[col] / r["duration_stats_s"] for r in rs]))
    for row in out.values():
        rf = row["rainflow_per_year"]
        row["springing_share_rainflow"] = 1 - row["rainflow_wf_per_year"] / rf if rf > 0 \
            else math.nan
    return list(out.values())


def seed_summary(rows) -> list:
    """One row per (group, quantity, section): the mean over seeds of every numeric
    column and, as ``<col>_se``, its standard error; ``n_seeds``."""
    groups = {}
    for r in rows:
        groups.setdefault((r["group"], r["quantity"], r["x_section"]), []).append(r)
    out = []
    for (g, q, x), rs in groups.items():
        row = dict(group=g, quantity=q, x_section=x, x_over_L=rs[0]["x_over_L"],
                   unit=rs[0]["unit"], n_seeds=len(rs))
        for c in SHORT_TERM_COLUMNS:
            if c.startswith(("td_", "fd_")):
                m, se = short_term.seed_mean([float(r[c]) for r in rs])
                row[c], row[f"{c}_se"] = m, se
        out.append(row)
    return out
