"""Frequency-domain short-term statistics: transfer functions, response spectra, moments.

For a sea state with wave spectrum S(omega) (one-sided, m2 s/rad) and the exact
frequency-domain transfer function H(omega) of a section load per unit wave
amplitude (:func:`hydroelastic.frequency_domain.response`, docs/conventions.md
section 5), the response of the linear model is a zero-mean Gaussian process with

    S_R(omega) = |H(omega)|^2 S(omega),        m_n = int omega^n S_R(omega) d omega

(Newland, *Random vibrations*, ch. 7; Ochi, *Ocean waves*, 1998, ch. 3), and

    std = sqrt(m0),   nu0 = sqrt(m2 / m0) / (2 pi)  (mean zero up-crossing rate, Hz),
    nu_p = sqrt(m4 / m2) / (2 pi)  (rate of maxima),   alpha2 = m2 / sqrt(m0 m4),
    eps = sqrt(1 - alpha2^2)       (Cartwright-Longuet-Higgins bandwidth),

    MPM(T) = sqrt(2 m0 ln(nu0 T))  (most probable largest of the nu0 T Rayleigh cycle
                                    maxima in the duration T, Ochi 1998 sec. 8.2).

The integrals run over the frequencies the Hydro FMU puts its wave components on,
[0.5, 3] omega_p (:data:`COMPONENT_RANGE`), so that the
spectral values are those of the very model the co-simulation runs.

The uncertainty of a time-domain std from one record of length T: for a Gaussian
process Var(s^2) = (2 pi / T) int S_R^2 d omega (Bendat & Piersol, *Random data*,
sec. 8.2), so the relative standard error of s is 0.5 sqrt(Var(s^2)) / m0.  The
co-simulation's waves are random-phase sums with deterministic amplitudes
(:func:`fmus.hydro.waves.irregular_wave`), whose records scatter less; the spread of
that very estimator is obtained by :func:`random_phase_spread` from records
synthesised in the frequency domain with the same components.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from fmus.hydro.waves import irregular_wave, jonswap, pierson_moskowitz

LOG = logging.getLogger(__name__)

#: the Hydro FMU's wave components lie in [0.5, 3] omega_p (fmus.hydro.waves.irregular_wave)
COMPONENT_RANGE = (0.5, 3.0)
#: the units of a transfer function's quantities, per m of wave amplitude: VBM (N.m), VSF
#: (N) and the vertical deflection w (m; the hull girder's elastic deflection or the total,
#: :mod:`hydroelastic.loads.deflection`)
UNITS = {"M": "N m", "V": "N", "w": "m"}

_CACHE: dict = {}


@dataclass
class Transfer:
    """Transfer functions of the section loads per unit wave amplitude on a frequency grid.

    Attributes
    ----------
    omega : ndarray (n,)
        rad/s, the grid the frequency-domain reference was evaluated on.
    H : dict
        ``H["M"]``, ``H["V"]``, ``H["w"]``: complex (n, n_sections), N m/m, N/m and m/m.
    x_sections : ndarray
        m.
    two_node_omega : float
        First elastic wet natural frequency (rad/s) of the structure (with A_inf).
    deflection : str
        What ``H["w"]`` is: ``elastic`` or ``total``
        (:func:`hydroelastic.loads.deflection.deflection_kind`).
    """

    omega: np.ndarray
    H: dict
    x_sections: np.ndarray
    two_node_omega: float
    structure: str = ""
    heading: float = math.pi
    deflection: str = "elastic"
    _splines: dict = field(default_factory=dict, repr=False)
    forward_speed: float = 0.0          # m/s: H is met at the encounter frequency
    g: float = 9.81

    def encounter(self, omega) -> np.ndarray:
        """omega_e = omega - omega^2 U cos(heading) / g of the wave frequencies (deep water,
        the only water at speed; omega itself at rest): the frequency of the response to
        the wave omega (docs/forward-speed.md)."""
        om = np.asarray(omega, float)
        if not self.forward_speed:
            return om
        return om - om ** 2 / self.g * self.forward_speed * math.cos(self.heading)

    def wave_top(self) -> float:
        """The highest wave frequency (rad/s) met inside the grid: omega[-1] at rest, at
        speed the omega whose encounter frequency is omega[-1] (head to beam seas)."""
        a = -self.forward_speed * math.cos(self.heading) / self.g   # omega_e = omega + a w^2
        top = float(self.omega[-1])
        if a <= 1e-15:
            return top
        return (math.sqrt(1 + 4 * a * top) - 1) / (2 * a)

    def jacobian(self, omega) -> np.ndarray:
        """|d omega_e / d omega| = |1 - 2 omega U cos(heading) / g|: S_e = S / jacobian."""
        om = np.asarray(omega, float)
        return np.abs(1 - 2 * om / self.g * self.forward_speed * math.cos(self.heading))

    def at(self, quantity: str, omega) -> np.ndarray:
        """H(omega) (complex, (len(omega), n_sections)) by cubic splines of the real and
        imaginary parts through the grid (refined around the wet resonances)."""
        if quantity not in self.H:
            raise ValueError(f"quantity = {quantity!r}; allowed: {', '.join(self.H)}")
        om = np.asarray(omega, float)
        if om.size and (om.min() < self.omega[0] - 1e-9 or om.max() > self.omega[-1] + 1e-9):
            raise ValueError(f"frequencies {om.min():.4g}-{om.max():.4g} rad/s outside the "
                             f"transfer-function grid {self.omega[0]:.4g}-"
                             f"{self.omega[-1]:.4g} rad/s (the database range)")
        if quantity not in self._splines:
            h = self.H[quantity]
            # imported here: a sweep's workers (split_frequency) skip scipy.interpolate
            from scipy.interpolate import CubicSpline
            self._splines[quantity] = (CubicSpline(self.omega, h.real, axis=0),
                                       CubicSpline(self.omega, h.imag, axis=0))
        re, im = self._splines[quantity]
        om = np.clip(om, self.omega[0], self.omega[-1])
        return re(om) + 1j * im(om)


def two_node_frequency(model) -> float:
    """First elastic wet natural frequency (rad/s) of a structure model."""
    if getattr(model, "rayleigh_modes", None) is not None:
        return float(np.min(model.rayleigh_modes))
    omega = np.asarray(model.wet_omega, float)
    rigid = set(np.atleast_1d(getattr(model, "wet_rigid", [])).tolist())
    elastic = [w for k, w in enumerate(omega) if k not in rigid]
    return float(min(elastic))


def split_frequency(case, structure: str, database, fraction: float | None = None) -> float:
    """omega (rad/s) of the wave-frequency / high-frequency split of the section loads:
    ``fraction`` (default :data:`~hydroelastic.loads.short_term.SPLIT_FRACTION`) x the
    wet 2-node frequency of the structure with the database's A_inf (cached)."""
    from .short_term import SPLIT_FRACTION
    frac = SPLIT_FRACTION if fraction is None else float(fraction)
    key = ("split", case.key(), structure, database.attrs.get("database_key"))
    if key not in _CACHE:
        from ..structure import wet_structure
        _CACHE[key] = two_node_frequency(wet_structure(case, structure, database))
    return frac * _CACHE[key]


def frequency_grid(om_lo: float, om_hi: float, resonances=(), step: float = 0.02,
                   refine_step: float = 0.004, refine_width: float = 0.12) -> np.ndarray:
    """A grid over [om_lo, om_hi] with spacing ``step``, refined to ``refine_step`` within
    +- ``refine_width`` of each resonance inside the range."""
    n = max(8, int(math.ceil((om_hi - om_lo) / step)) + 1)
    parts = [np.linspace(om_lo, om_hi, n)]
    for w in resonances:
        if om_lo < w < om_hi:
            a, b = max(om_lo, w - refine_width), min(om_hi, w + refine_width)
            parts.append(np.linspace(a, b, int(math.ceil((b - a) / refine_step)) + 1))
    g = np.unique(np.round(np.concatenate(parts), 12))
    return g


def transfer_functions(case, structure: str, database, heading: float = math.pi,
                       omegas=None, omega_range=None) -> Transfer:
    """The section-load and deflection transfer functions of a case and structure (cached
    per process).

    Evaluated with :func:`hydroelastic.frequency_domain.response` (unit amplitude) on
    :func:`frequency_grid` over the database's frequency range (or ``omega_range``
    within it: the sea states' component ranges), refined around the wet elastic
    natural frequencies, unless ``omegas`` is given.  ``H["w"]``: the response's
    interface displacement through the basis (:func:`hydroelastic.results.deflection`),
    elastic or total after the case's ``[loads] deflection``
    (:mod:`hydroelastic.loads.deflection`).
    """
    from ..frequency_domain import response
    from ..results import deflection as dof_deflection
    from ..structure import structure_from_case
    from .deflection import deflection_kind, girder_deflection
    om_db = database["omega"].values
    lo, hi = float(om_db.min()), float(om_db.max())
    if omega_range is not None:
        lo, hi = max(lo, float(omega_range[0])), min(hi, float(omega_range[1]))
        if not hi > lo:
            raise ValueError(f"omega_range {omega_range} rad/s lies outside the database's "
                             f"{om_db.min():.4g}-{om_db.max():.4g} rad/s")
    kind = deflection_kind(case)
    key = (case.key(), structure, round(float(heading), 9),
           None if omegas is None else tuple(np.round(omegas, 9)), round(lo, 9), round(hi, 9),
           kind)
    if key in _CACHE:
        return _CACHE[key]
    A_inf = database["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    model = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                added_mass_inf=A_inf)
    w2 = two_node_frequency(model)
    if omegas is None:
        wet = [w for w in np.atleast_1d(model.wet_omega) if w > 0.9 * w2]
        omegas = frequency_grid(lo, hi, wet if not case.forward_speed else ())
        a = -case.forward_speed * math.cos(heading) / case.g      # omega_e = omega + a w^2
        if a > 0:       # at speed the wet resonances are met at omega_e: refine around the
            for we in wet:          # waves met there, on the same steps of omega_e
                w = (math.sqrt(1 + 4 * a * we) - 1) / (2 * a)
                J = 1 + 2 * a * w                                  # d omega_e / d omega
                omegas = np.union1d(omegas, frequency_grid(
                    lo, hi, [w], refine_step=0.004 / J, refine_width=0.12 / J))
    r = response(case, structure, database, omegas, heading=heading, amplitude=1.0,
                 structure_model=model)
    w = girder_deflection(dof_deflection(r["w"].values, case, model.basis.kind),
                          r["heave"].values, r["pitch"].values, case, kind)
    tr = Transfer(omega=np.asarray(omegas, float),
                  H={"M": r["bending_moment"].values, "V": r["shear_force"].values, "w": w},
                  x_sections=r["x_section"].values, two_node_omega=w2, structure=structure,
                  heading=float(heading), deflection=kind,
                  forward_speed=float(case.forward_speed), g=float(case.g))
    LOG.info("transfer functions of %s/%s on %d frequencies; 2-node wet frequency %.4g rad/s",
             case.name, structure, len(omegas), w2)
    _CACHE[key] = tr
    return tr


def check_springing_range(database, transfer, split_fraction: float) -> bool:
    """Warn (once per call) when the database stops below the wet 2-node frequency: the
    frequency-domain springing (the HF part above ``split_fraction`` x omega_2) then
    misses the resonance, and the WF/HF split of the records is not checked against it.
    Returns True when the range reaches omega_2."""
    top = float(np.max(database["omega"].values))
    w2 = float(transfer.two_node_omega)
    if top >= w2:
        return True
    LOG.warning("the database stops at %.4g rad/s, below the wet 2-node frequency %.4g "
                "rad/s: the spectral springing (HF above the split at %.4g rad/s) misses "
                "the resonance; build a database to at least %.3g rad/s (hydro.omega_max)",
                top, w2, split_fraction * w2, 1.2 * w2)
    return False


def wave_spectrum(state: dict):
    """S(omega) of a sea state (``spectrum`` jonswap or pm, ``Hs``, ``Tp``, ``gamma``)."""
    if state.get("spectrum", "jonswap") == "pm":
        return lambda w: pierson_moskowitz(w, state["Hs"], state["Tp"])
    return lambda w: jonswap(w, state["Hs"], state["Tp"], state.get("gamma", 3.3))


def component_range(tp: float) -> tuple:
    """[0.5, 3] omega_p (rad/s): where the Hydro FMU puts the wave components."""
    wp = 2 * math.pi / tp
    return COMPONENT_RANGE[0] * wp, COMPONENT_RANGE[1] * wp


def moments(omega, S, orders=(0, 1, 2, 4), omega_e=None) -> dict:
    """Spectral moments m_n = int omega^n S d omega (trapezoid); ``S`` (n,) or (n, k).
    ``omega_e``: the encounter frequencies of ``omega`` at forward speed: the moments of
    the response the ship meets, m_n = int omega_e^n S_e d omega_e = int omega_e(omega)^n
    S(omega) d omega (S_e = S / |d omega_e / d omega|, head to beam seas)."""
    om = np.asarray(omega, float)
    S = np.asarray(S, float)
    w = (om if omega_e is None else np.asarray(omega_e, float)).reshape(
        (-1,) + (1,) * (S.ndim - 1))
    return {n: np.trapezoid(w ** n * S, om, axis=0) for n in orders}


def statistics(m: dict, duration: float | None = None) -> dict:
    """std, rates, bandwidths and the Rayleigh MPM of a duration from moments m0 m1 m2 m4."""
    m0, m2, m4 = m[0], m[2], m[4]
    with np.errstate(divide="ignore", invalid="ignore"):
        nu0 = np.sqrt(m2 / m0) / (2 * math.pi)
        nup = np.sqrt(m4 / m2) / (2 * math.pi)
        alpha2 = m2 / np.sqrt(m0 * m4)
        out = dict(m0=m0, m1=m.get(1), m2=m2, m4=m4, std=np.sqrt(m0), nu0=nu0, nu_p=nup,
                   alpha2=alpha2, eps=np.sqrt(np.clip(1 - alpha2 ** 2, 0, None)))
        if duration is not None:
            n = np.maximum(nu0 * duration, 1.0 + 1e-12)
            out["mpm"] = np.sqrt(2 * m0 * np.log(n))
    return out


def rayleigh_mpm(m0: float, nu0: float, duration: float) -> float:
    """sqrt(2 m0 ln(nu0 T)): the most probable largest cycle maximum in T (Ochi 1998)."""
    return math.sqrt(2 * m0 * math.log(max(nu0 * duration, 1.0 + 1e-12)))


def std_relative_se_gaussian(omega, S_R, duration: float) -> np.ndarray:
    """Relative standard error of the std of one record of a Gaussian process:
    0.5 sqrt((2 pi / T) int S_R^2 d omega) / m0 (Bendat & Piersol sec. 8.2)."""
    om = np.asarray(omega, float)
    S_R = np.asarray(S_R, float)
    m0 = np.trapezoid(S_R, om, axis=0)
    var = 2 * math.pi / duration * np.trapezoid(S_R ** 2, om, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 0.5 * np.sqrt(var) / m0


@dataclass
class StateSpectra:
    """Wave and response spectra of one sea state, on a fine grid over its component range."""

    omega: np.ndarray            # rad/s
    S_wave: np.ndarray           # m2 s/rad
    S: dict                      # quantity -> (n, n_sections) response spectra
    stats: dict                  # quantity -> statistics() of the whole spectrum
    wf: dict                     # quantity -> statistics() below the split frequency
    hf: dict                     # quantity -> statistics() above it
    split_omega: float
    se_gauss: dict               # quantity -> relative SE of a record's std
    x_sections: np.ndarray = None
    two_node_omega: float = math.nan


def state_spectra(transfer: Transfer, state: dict, duration: float, split_omega: float,
                  n: int = 4001) -> StateSpectra:
    """Response spectra and their statistics for one sea state.

    ``duration`` is the statistics window of the time-domain record (for the MPM and
    the standard error); ``split_omega`` separates wave-frequency (WF) and
    high-frequency (HF, springing) parts, both integrated with the same sharp cut as
    the time-domain split (:func:`hydroelastic.loads.short_term.split_wf_hf`).
    """
    lo, hi = component_range(state["Tp"])
    lo, hi = max(lo, transfer.omega[0]), min(hi, transfer.omega[-1])
    om = np.linspace(lo, hi, n)
    Sw = wave_spectrum(state)(om)
    # at speed the spectra of the encounter frequency (S_e = S / |d omega_e / d omega|, the
    # Jacobian; the split and the moments in omega_e): the record's own frequencies
    ome, J = transfer.encounter(om), transfer.jacobian(om)[:, None]
    S, st, wf, hf, se = {}, {}, {}, {}, {}
    for q in transfer.H:
        Sq = np.abs(transfer.at(q, om)) ** 2 * Sw[:, None]
        st[q] = statistics(moments(om, Sq, omega_e=ome), duration)
        low = ome <= split_omega
        wf[q] = statistics(moments(om, np.where(low[:, None], Sq, 0.0), omega_e=ome), duration)
        hf[q] = statistics(moments(om, np.where(low[:, None], 0.0, Sq), omega_e=ome), duration)
        S[q] = Sq / J
        se[q] = std_relative_se_gaussian(ome, S[q], duration)
    return StateSpectra(ome, Sw / J[:, 0], S, st, wf, hf, float(split_omega), se,
                        transfer.x_sections, transfer.two_node_omega)


def wave_components(state: dict, wave_duration: float, ramp_time: float):
    """The very wave field the Hydro FMU builds for a sea state (same seed, same
    components): :func:`fmus.hydro.waves.irregular_wave`."""
    return irregular_wave(state["Hs"], state["Tp"], duration=wave_duration,
                          seed=int(state["seed"]), spectrum=state.get("spectrum", "jonswap"),
                          gamma=state.get("gamma", 3.3),
                          heading=math.radians(state.get("heading_deg", 180.0)),
                          ramp_time=ramp_time)


def synthesize(transfer: Transfer, wave, t, quantity: str = "M", sections=None) -> np.ndarray:
    """Steady-state response of the frequency-domain model to a wave field's components:
    R(t) = Re sum_k a_k H(omega_k) exp(-i (omega_ek t + phase_k)) (docs/conventions.md
    section 2; omega_ek the encounter frequency, omega_k at rest), shape (len(t),
    n_sections); no start ramp."""
    H = transfer.at(quantity, wave.omegas)
    if sections is not None:
        H = H[:, sections]
    coef = wave.amplitudes[:, None] * H
    t = np.asarray(t, float)
    out = np.empty((t.size, coef.shape[1]))
    chunk = max(1, int(2e6 // max(1, wave.n_components)))
    om_t = transfer.encounter(wave.omegas)         # at speed: each at its encounter frequency
    for s in range(0, t.size, chunk):
        e = np.exp(-1j * (np.outer(t[s:s + chunk], om_t) + wave.phases))
        out[s:s + chunk] = np.real(e @ coef)
    return out


def random_phase_spread(transfer: Transfer, state: dict, wave_duration: float, t_start: float,
                        dt: float, section: int, quantity: str = "M", seeds=range(100),
                        sample_dt: float | None = None) -> dict:
    """Mean and spread of the time-domain std estimator of the co-simulation's waves
    (random phases, deterministic amplitudes, stratified frequencies), from records of
    the same length synthesised in the frequency domain for ``seeds``.

    Returns ``mean``, ``std`` (of the per-record std) and ``n``.  ``sample_dt``
    (default ``dt``) thins the time samples (the std of a record barely depends on it).
    """
    h = dt if sample_dt is None else max(dt, sample_dt)
    t = np.arange(t_start, wave_duration + 1e-9, h)
    vals = []
    for seed in seeds:
        wave = wave_components(dict(state, seed=int(seed)), wave_duration, 0.0)
        vals.append(float(np.std(synthesize(transfer, wave, t, quantity, [section])[:, 0])))
    vals = np.array(vals)
    return dict(mean=float(vals.mean()), std=float(vals.std(ddof=1)), n=len(vals),
                values=vals)
