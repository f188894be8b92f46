"""Fatigue: hull-girder stress, S-N curves, rainflow and spectral (closed-form) damage.

Stress at a section from the vertical bending moment, sigma(t) = SCF M(t) / Z
(Z the section modulus, m3; MPa in everything below).

S-N curves with two slopes (DNVGL-RP-C203, April 2016, eq. 2.4.1 and Tables 2-1,
2-2; shipped in ``data/sn_curves_dnv_rp_c203_2016.csv``):

    log10 N = log10 a1 - m1 log10 S    for N <= N_switch,
    log10 N = log10 a2 - m2 log10 S    for N >  N_switch,

S the stress range (MPa).  No thickness correction is applied (t <= t_ref).

Damage (Palmgren-Miner), over a record or a duration T:

- rainflow: D = sum_i n_i / N(S_i) over the rainflow cycles (ASTM E1049-85) counted
  by the ``rainflow`` package (half cycles count 0.5);
- narrow band (Rayleigh ranges S = 2A, q = 2 sqrt(2 m0)), two-slope closed form
  (DNVGL-RP-C203 sec. 5.3, Weibull shape h = 2):
      D_NB = nu0 T [ q^m1 / a1 Gamma(1 + m1/2, (S1/q)^2) + q^m2 / a2 gamma(1 + m2/2, (S1/q)^2) ]
  with S1 the range at N_switch, Gamma / gamma the upper / lower incomplete gamma
  functions; an upper bound of the rainflow damage of a Gaussian process (Rychlik 1993);
- range counting (ranges Rayleigh with q alpha2 at the rate of maxima nu_p = nu0 / alpha2):
  the same formula with q -> alpha2 q and nu0 -> nu_p: a lower bound (Rychlik 1993);
- Dirlik (1985): the empirical rainflow-range density of a Gaussian process from
  m0, m1, m2, m4, D = nu_p T int p(S) / N(S) dS.
"""
from __future__ import annotations

import csv
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import integrate, special

from ..case_checks import MAX_SECTION_MODULUS_M3

LOG = logging.getLogger(__name__)

DATA = Path(__file__).parent / "data"
SN_FILE = DATA / "sn_curves_dnv_rp_c203_2016.csv"


@dataclass(frozen=True)
class SNCurve:
    """A one- or two-slope S-N curve; stress ranges in MPa."""

    name: str
    m1: float
    log_a1: float
    m2: float | None = None
    log_a2: float | None = None
    n_switch: float | None = None
    source: str = "user"

    @property
    def s_switch(self) -> float:
        """Stress range (MPa) at N_switch (inf for a one-slope curve)."""
        if self.m2 is None:
            return math.inf
        return 10 ** ((self.log_a1 - math.log10(self.n_switch)) / self.m1)

    def cycles(self, S) -> np.ndarray:
        """N(S), cycles to failure at stress ranges S (MPa)."""
        S = np.asarray(S, float)
        with np.errstate(divide="ignore"):
            logS = np.log10(S)
            n1 = 10.0 ** (self.log_a1 - self.m1 * logS)
            if self.m2 is None:
                return n1
            return np.where(S >= self.s_switch, n1, 10.0 ** (self.log_a2 - self.m2 * logS))

    def describe(self) -> str:
        if self.m2 is None:
            return f"{self.name}: m = {self.m1:g}, log a = {self.log_a1:g} ({self.source})"
        return (f"{self.name}: m1 = {self.m1:g}, log a1 = {self.log_a1:g}, m2 = {self.m2:g}, "
                f"log a2 = {self.log_a2:g}, N switch = {self.n_switch:g} ({self.source})")


def builtin_curves() -> dict:
    """The shipped DNVGL-RP-C203 (2016) curves by name (``D-air``, ``E-seawater-cp``...)."""
    out = {}
    with SN_FILE.open(newline="") as fh:
        for r in csv.DictReader(fh):
            out[r["name"]] = SNCurve(r["name"], float(r["m1"]), float(r["log_a1"]),
                                     float(r["m2"]), float(r["log_a2"]), float(r["n_switch"]),
                                     f"{r['source']}, {r['environment']}")
    return out


_USER_KEYS = ("m", "log_a", "m1", "log_a1", "m2", "log_a2", "n_switch")


def _parse_pairs(text: str) -> dict:
    out = {}
    for part in text.split(","):
        if "=" not in part:
            raise ValueError(f"S-N curve {text!r}: {part.strip()!r} is not key=value; allowed "
                             f"keys {', '.join(_USER_KEYS)} (e.g. m1=3,log_a1=12.164,m2=5,"
                             f"log_a2=15.606,n_switch=1e7)")
        k, v = (s.strip() for s in part.split("=", 1))
        if k not in _USER_KEYS:
            raise ValueError(f"S-N curve {text!r}: unknown parameter {k!r}; allowed "
                             f"{', '.join(_USER_KEYS)}")
        if k in out:
            raise ValueError(f"S-N curve {text!r}: parameter {k!r} given twice")
        try:
            out[k] = float(v)
        except ValueError:
            raise ValueError(f"S-N curve {text!r}: {k} = {v!r} is not a number") from None
        if not math.isfinite(out[k]):
            raise ValueError(f"S-N curve {text!r}: {k} = {v} must be finite")
    return out


def parse_curve(text: str) -> SNCurve:
    """A built-in curve name or user parameters ``m1=3,log_a1=12.164,m2=5,log_a2=15.606,
    n_switch=1e7`` (two slopes; ``log_a2`` may be left out: continuity at N_switch gives
    it) or ``m=3,log_a=12.164`` (one slope).  A ValueError names the bad parameter."""
    text = str(text).strip()
    curves = builtin_curves()
    if "=" not in text:
        if text not in curves:
            raise ValueError(f"S-N curve {text!r} is not a shipped curve; allowed: "
                             f"{', '.join(curves)} or parameters m1=..,log_a1=..,m2=..,"
                             f"log_a2=..,n_switch=.. (MPa)")
        return curves[text]
    p = _parse_pairs(text)
    one = {"m", "log_a"} & set(p)
    if one:
        if set(p) != {"m", "log_a"}:
            raise ValueError(f"S-N curve {text!r}: a one-slope curve takes exactly m and "
                             f"log_a; a two-slope curve m1, log_a1, m2, n_switch (log_a2 "
                             f"optional)")
        m1, la1, m2, la2, ns = p["m"], p["log_a"], None, None, None
    else:
        missing = [k for k in ("m1", "log_a1", "m2", "n_switch") if k not in p]
        if missing:
            raise ValueError(f"S-N curve {text!r}: missing {', '.join(missing)} (two slopes "
                             f"need m1, log_a1, m2, n_switch; log_a2 optional)")
        m1, la1, m2, ns = p["m1"], p["log_a1"], p["m2"], p["n_switch"]
        if not ns > 1:
            raise ValueError(f"S-N curve {text!r}: n_switch = {ns:g} must be > 1 cycle")
        s1 = (la1 - math.log10(ns)) / m1
        la2 = p.get("log_a2", math.log10(ns) + m2 * s1)
        gap = la2 - m2 * s1 - math.log10(ns)
        if abs(gap) > 0.02:
            raise ValueError(f"S-N curve {text!r}: the two slopes do not meet at n_switch "
                             f"(log10 N of the second branch there is {math.log10(ns) + gap:.4f}"
                             f", expected {math.log10(ns):.4f}); allowed: |gap| <= 0.02 or "
                             f"leave log_a2 out")
    for k, v in (("m1" if m2 is not None else "m", m1), ("m2", m2)):
        if v is not None and not 1 <= v <= 20:
            raise ValueError(f"S-N curve {text!r}: {k} = {v:g} must be an S-N slope in [1, 20]")
    for k, v in (("log_a1" if m2 is not None else "log_a", la1), ("log_a2", la2)):
        if v is not None and not 0 < v < 40:
            raise ValueError(f"S-N curve {text!r}: {k} = {v:g} must be in (0, 40) "
                             f"(log10 of cycles x MPa^m)")
    return SNCurve("user", m1, la1, m2, la2, ns, "user parameters")


def stress(moment, section_modulus: float, scf: float = 1.0) -> np.ndarray:
    """Hull-girder stress (MPa) from a bending moment (N.m): SCF M / Z."""
    return scf * np.asarray(moment, float) / section_modulus / 1e6


def rainflow_cycles(series) -> tuple:
    """(ranges, counts) of the rainflow cycles of a series (``rainflow.extract_cycles``)."""
    import rainflow
    cyc = list(rainflow.extract_cycles(np.asarray(series, float)))
    if not cyc:
        return np.zeros(0), np.zeros(0)
    a = np.array([(c[0], c[2]) for c in cyc], float)
    return a[:, 0], a[:, 1]


def rainflow_damage(series, curve: SNCurve) -> float:
    """Miner damage of the rainflow cycles of a stress series (MPa)."""
    ranges, counts = rainflow_cycles(series)
    keep = ranges > 0
    return float(np.sum(counts[keep] / curve.cycles(ranges[keep])))


def _weibull2_damage(q: float, rate: float, duration: float, curve: SNCurve) -> float:
    """nu T E[1/N(S)] for Rayleigh-type ranges P(S > s) = exp(-(s/q)^2)."""
    if not q > 0:
        return 0.0

    def term(m, log_a, lower):
        a = 1 + m / 2
        x = (curve.s_switch / q) ** 2 if curve.m2 is not None else 0.0
        part = special.gammainc(a, x) if lower else special.gammaincc(a, x)
        return q ** m / 10 ** log_a * special.gamma(a) * part

    d = term(curve.m1, curve.log_a1, lower=False)
    if curve.m2 is not None:
        d += term(curve.m2, curve.log_a2, lower=True)
    return float(rate * duration * d)


def narrow_band_damage(m0: float, m2: float, duration: float, curve: SNCurve) -> float:
    """Narrow-band (Rayleigh) damage of a Gaussian stress process (moments in MPa2)."""
    nu0 = math.sqrt(m2 / m0) / (2 * math.pi)
    return _weibull2_damage(2 * math.sqrt(2 * m0), nu0, duration, curve)


def range_counting_damage(m0: float, m2: float, m4: float, duration: float,
                          curve: SNCurve) -> float:
    """Range-counting damage (a lower bound of rainflow): ranges with q = alpha2 x the
    narrow-band q at the rate of maxima nu_p."""
    alpha2 = m2 / math.sqrt(m0 * m4)
    nup = math.sqrt(m4 / m2) / (2 * math.pi)
    return _weibull2_damage(alpha2 * 2 * math.sqrt(2 * m0), nup, duration, curve)


def dirlik_pdf_parameters(m0, m1, m2, m4) -> dict:
    """Dirlik's (1985) parameters D1, D2, D3, Q, R of the rainflow-range density."""
    xm = m1 / m0 * math.sqrt(m2 / m4)
    g = m2 / math.sqrt(m0 * m4)
    d1 = 2 * (xm - g ** 2) / (1 + g ** 2)
    r = (g - xm - d1 ** 2) / (1 - g - d1 + d1 ** 2)
    d2 = (1 - g - d1 + d1 ** 2) / (1 - r)
    d3 = 1 - d1 - d2
    q = 1.25 * (g - d3 - d2 * r) / d1
    return dict(D1=d1, D2=d2, D3=d3, Q=q, R=r, alpha2=g)


def dirlik_pdf(S, m0, m1, m2, m4) -> np.ndarray:
    """Dirlik's density of rainflow ranges S (MPa): p(S) = p_Z(S / (2 sqrt m0)) / (2 sqrt m0)."""
    p = dirlik_pdf_parameters(m0, m1, m2, m4)
    z = np.asarray(S, float) / (2 * math.sqrt(m0))
    pz = (p["D1"] / p["Q"] * np.exp(-z / p["Q"])
          + p["D2"] * z / p["R"] ** 2 * np.exp(-z ** 2 / (2 * p["R"] ** 2))
          + p["D3"] * z * np.exp(-z ** 2 / 2))
    return pz / (2 * math.sqrt(m0))


def dirlik_damage(m0, m1, m2, m4, duration: float, curve: SNCurve,
                  exact: bool = False) -> float:
    """Dirlik damage nu_p T int p(S) / N(S) dS: a trapezoid rule on 4001 points of
    Z = S / (2 sqrt m0) up to where every term of p has decayed, or with ``exact``
    ``scipy.integrate.quad`` split at S_switch (the two agree to ~1e-6, tested)."""
    nup = math.sqrt(m4 / m2) / (2 * math.pi)
    s0 = 2 * math.sqrt(m0)
    if exact:
        f = lambda S: dirlik_pdf(S, m0, m1, m2, m4) / curve.cycles(S)
        edges = [0.0, min(curve.s_switch, 60 * s0), 60 * s0]
        total = sum(integrate.quad(f, a, b, limit=200, epsabs=0, epsrel=1e-9)[0]
                    for a, b in zip(edges[:-1], edges[1:]) if b > a)
        return float(nup * duration * total)
    p = dirlik_pdf_parameters(m0, m1, m2, m4)
    zmax = max(12.0, 60 * abs(p["Q"]), 12 * abs(p["R"]))
    S = np.linspace(0.0, zmax, 4001)[1:] * s0
    total = np.trapezoid(dirlik_pdf(S, m0, m1, m2, m4) / curve.cycles(S), S)
    return float(nup * duration * total)


def spectral_damage(m: dict, duration: float, curve: SNCurve) -> dict:
    """Narrow-band, range-counting and Dirlik damage from stress moments m0 m1 m2 m4 (MPa2)."""
    m0, m1, m2, m4 = (float(m[k]) for k in (0, 1, 2, 4))
    if not (m0 > 0 and m2 > 0 and m4 > 0):
        return dict(narrow_band=0.0, range_counting=0.0, dirlik=0.0)
    return dict(narrow_band=narrow_band_damage(m0, m2, duration, curve),
                range_counting=range_counting_damage(m0, m2, m4, duration, curve),
                dirlik=dirlik_damage(m0, m1, m2, m4, duration, curve))


def section_moduli(case, option=None, n_sections: int | None = None):
    """Section moduli (m3) per output section, from ``--section-modulus`` (one number for
    every section, or a comma list with one per output section, in the order of
    ``case.x_sections``), else the case key ``[loads] section_modulus_m3`` (a number or
    a list of one per output section, checked by the case loader) read from
    ``case.extra``; None if neither is given."""
    n = len(case.x_sections) if n_sections is None else n_sections
    where = "--section-modulus"
    value = option
    if value is None:
        value = (getattr(case, "extra", None) or {}).get("loads", {}).get("section_modulus_m3")
        where = "[loads] section_modulus_m3"
        if value is None:
            return None
    if isinstance(value, str):
        try:
            vals = [float(v) for v in value.split(",")]
        except ValueError:
            raise ValueError(f"{where} {value!r}: give a number (m3) or a comma list of "
                             f"{n} numbers, one per output section") from None
    elif isinstance(value, (int, float)):
        vals = [float(value)]
    else:
        vals = [float(v) for v in value]
    if len(vals) not in (1, n):
        raise ValueError(f"{where} {value!r}: {len(vals)} values for {n} output sections; "
                         f"allowed: 1 value (every section) or {n}")
    bad = [v for v in vals if not (v > 0 and math.isfinite(v))]
    if bad:
        raise ValueError(f"{where} {value!r}: section modulus {bad[0]} m3 must be a finite "
                         f"number > 0")
    if any(v > MAX_SECTION_MODULUS_M3 for v in vals):
        raise ValueError(f"{where} {value!r}: a section modulus above "
                         f"{MAX_SECTION_MODULUS_M3:g} m3 is not a ship's "
                         f"(units are m3; a 300 m ship has ~20-60 m3)")
    return np.array(vals * n if len(vals) == 1 else vals, float)


def stress_concentration(case, option=None) -> float:
    """The stress concentration factor on M / Z: ``--scf`` if given, else the case key
    ``[loads] scf`` (checked by the case loader), else 1."""
    where, value = "--scf", option
    if value is None:
        where = "[loads] scf"
        value = (getattr(case, "extra", None) or {}).get("loads", {}).get("scf", 1.0)
    value = float(value)
    if not (value > 0 and math.isfinite(value)):
        raise ValueError(f"{where} = {value} must be a finite number > 0 (stress "
                         f"concentration factor)")
    return value
