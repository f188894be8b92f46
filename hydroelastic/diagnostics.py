"""The numbers behind the diagnostic figures, computed once for the figure and its test.

- :func:`case_modes`: the first dry modes of a case, analytic (paper eq. 5) and FE,
  and their mass orthogonality (:func:`mass_gram`);
- :func:`irf_check`: the database's radiation IRF against an independent inverse
  transform of its damping, K(t) = (2/pi) int B(omega) cos(omega t) d omega;
- :func:`irf_beyond_memory`: what the convolution leaves out beyond the memory time;
- :func:`state_space_check`: the state-space realisation against the IRF, in the
  frequency domain (the measure the realisation is built to) and in time.

Every error is relative per entry (i, j), divided by sqrt(max|X_ii| max|X_jj|): the
measure of the Ogilvie check and of the realisation (docs/hydro.md).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from fmus.hydro.quadrature import trig_weights
from fmus.structure.beam import Beam
from fmus.structure.fem import FEModes
from fmus.structure.modes import AnalyticModes, dry_frequency

LOG = logging.getLogger(__name__)

#: fine-grid step of the independent inverse transform: pi / (FINE * t_resolved)
FINE = 80
#: at most this many IRF times are compared
MAX_TIMES = 400


def _pair(ds, name, *lead):
    return ds[name].transpose(*lead, "influenced_dof", "radiating_dof").values


def entry_scale(X) -> np.ndarray:
    """sqrt(max|X_ii| max|X_jj|) of an array (..., n, n) of matrices: (n, n), zeros -> inf."""
    d = np.sqrt(np.abs(np.diagonal(np.asarray(X), axis1=-2, axis2=-1)).reshape(
        -1, np.shape(X)[-1]).max(axis=0))
    s = np.outer(d, d)
    return np.where(s > 0, s, np.inf)


# --- modes ---------------------------------------------------------------------

def mass_gram(beam: Beam, modes) -> np.ndarray:
    """Normalised mass Gram matrix int m W_i W_j dx / sqrt(int m W_i^2 dx int m W_j^2 dx).

    The beam's composite Gauss quadrature (split at the breakpoints of m(x)); the
    identity for modes orthogonal with respect to the mass.

    Parameters
    ----------
    beam : fmus.structure.beam.Beam
    modes : callable
        ``modes(x) -> (n, len(x))`` (AnalyticModes, FEModes, an InterfaceBasis).

    Returns
    -------
    numpy.ndarray (n, n)
    """
    x, w = beam.quadrature()
    W = modes(x)
    M = (W * (w * beam.m(x))) @ W.T
    d = np.sqrt(np.diag(M))
    return M / np.outer(d, d)


def max_off_diagonal(G) -> float:
    """max |G_ij|, i != j."""
    G = np.asarray(G, float)
    return float(np.max(np.abs(G - np.diag(np.diag(G)))))


@dataclass
class CaseModes:
    """The dry modes of a case, analytic and FE (rigid heave, pitch, then elastic).

    ``analytic`` are the modes of ``uniform_beam`` (the case's beam itself when it is
    uniform, else the uniform beam of the same length, mass and mean EI); ``fe`` those
    of the case's beam with ``n_elements`` Hermite elements (the FE structure's).
    Orthogonality: :func:`max_off_diagonal` of :func:`mass_gram` (int m W_i W_j dx with
    the beam's own m(x)); for the FE modes also with the FE mass matrix (V^T M V), whose
    total mass differs from int m dx by ``fe_mass_error`` (relative) when the element
    quadrature straddles jumps of m(x).
    """

    beam: Beam
    uniform_beam: Beam
    analytic: AnalyticModes
    fe: FEModes
    omega_analytic: np.ndarray
    omega_fe: np.ndarray
    orthogonality_analytic: float
    orthogonality_fe: float
    orthogonality_fe_matrix: float
    fe_mass_error: float
    n_elements: int

    @property
    def case_is_uniform(self) -> bool:
        return self.uniform_beam is self.beam


def uniform_equivalent(beam: Beam) -> Beam:
    """The beam itself if uniform, else a uniform beam with its length, mass and mean EI."""
    if beam.uniform:
        return beam
    x, w = beam.quadrature()
    L = beam.length
    return Beam(beam.x_aft, beam.x_fore, float(np.sum(w * beam.m(x)) / L),
                float(np.sum(w * beam.EI(x)) / L), float(np.sum(w * beam.b(x)) / L),
                beam.rho, beam.g, (), True)


def case_modes(case, n_elastic: int | None = None) -> CaseModes:
    """Analytic and FE dry modes of a case and their mass orthogonality.

    Parameters
    ----------
    case : hydroelastic.case.Case
    n_elastic : int, optional
        Elastic modes (default ``case.n_elastic_modes``).
    """
    from .structure import beam_from_case
    n = n_elastic or case.n_elastic_modes
    beam = beam_from_case(case)
    ub = uniform_equivalent(beam)
    m, EI = ub.uniform_values()
    analytic = AnalyticModes(ub.length, n, ub.x_aft, ub.x_g())
    fe = FEModes.dry(beam, n, case.n_elements)
    w_an = np.array([dry_frequency(k, EI, m, ub.length) for k in range(1, n + 1)])
    V = fe.vectors
    G = V.T @ fe.fe.M @ V
    d = np.sqrt(np.diag(G))
    out = CaseModes(beam, ub, analytic, fe, w_an, np.asarray(fe.omega, float),
                    max_off_diagonal(mass_gram(ub, analytic)),
                    max_off_diagonal(mass_gram(beam, fe)),
                    max_off_diagonal(G / np.outer(d, d)),
                    float(G[0, 0] / beam.total_mass() - 1), case.n_elements)
    LOG.info("%s: mass orthogonality of the modes, analytic %.2e, FE %.2e", case.name,
             out.orthogonality_analytic, out.orthogonality_fe)
    return out


# --- IRF against the damping ------------------------------------------------------

@dataclass
class IrfCheck:
    """The stored IRF against (2/pi) int B cos on the database grid (:func:`irf_check`)."""

    time: np.ndarray           # times compared (s)
    transform: np.ndarray      # the independent transform at those times (n_t, n, n)
    stored: np.ndarray         # the database's K at those times
    error: float               # max over times and entries, relative per entry
    tolerance: float           # the database's Ogilvie damping error
    t_resolved: float          # pi / (median step of the frequency grid), <= the IRF length
    tail_share: np.ndarray     # (n,): the high-frequency tail's part of K_ii(0) / max|K_ii|

    @property
    def ok(self) -> bool:
        return self.error <= self.tolerance


def power_tail_integral(omega_n: float, n: int, t: float) -> float:
    """int_{omega_n}^inf (omega_n / omega)^n cos(omega t) d omega by quadrature (QAWF)."""
    if t == 0:
        return omega_n / (n - 1)
    f = lambda w: (omega_n / w) ** n
    return float(quad(f, omega_n, np.inf, weight="cos", wvar=float(t), limlst=200)[0])


def _grid_transform(omega, B, t, t_resolved):
    """(2/pi) int_0^omega_N B cos(omega t): B piecewise linear (B(0) = 0) on a fine
    trapezoidal grid that keeps the database frequencies."""
    w = np.concatenate([[0.0], omega])
    Bz = np.concatenate([np.zeros((1,) + B.shape[1:]), B]).reshape(len(w), -1)
    h = math.pi / (FINE * t_resolved)
    pieces = [np.linspace(a, b, max(2, int(math.ceil((b - a) / h)) + 1))[:-1]
              for a, b in zip(w[:-1], w[1:])]
    wf = np.concatenate(pieces + [w[-1:]])
    Bf = np.column_stack([np.interp(wf, w, Bz[:, k]) for k in range(Bz.shape[1])])
    weights = np.zeros(wf.size)
    dw = np.diff(wf)
    weights[:-1] += dw / 2
    weights[1:] += dw / 2
    K = (np.cos(np.outer(t, wf)) * weights) @ Bf
    return 2 / np.pi * K.reshape((t.size,) + B.shape[1:])


def irf_check(ds) -> IrfCheck:
    """The database's IRF against an independent inverse transform of its damping.

    K(t) = (2/pi) int_0^inf B(omega) cos(omega t) d omega with B as the database gives
    it: piecewise linear between its frequencies, B(0) = 0, on a trapezoidal grid
    pi / (80 t_resolved) fine, plus the database's tail beyond the last frequency
    (``irf_tail``, ``irf_tail_exponent``: B(omega_N) (omega_N / omega)^n) integrated by
    QUADPACK's Fourier rule.  Compared over the resolved part t <= t_resolved =
    pi / (median frequency step), where the grid resolves cos(omega t); the tolerance
    is the database's own K-B consistency, its stored Ogilvie damping error.

    Parameters
    ----------
    ds : xarray.Dataset
        A database (:func:`hydroelastic.hydrodynamics.database.load_database`).

    Returns
    -------
    IrfCheck
    """
    omega = ds["omega"].values
    B = _pair(ds, "radiation_damping", "omega")
    K = _pair(ds, "irf", "time")
    t_all = ds["time"].values
    t_res = float(min(t_all[-1], math.pi / np.median(np.diff(omega))))
    sel = np.nonzero(t_all <= t_res + 1e-9)[0]
    sel = sel[::max(1, int(math.ceil(sel.size / MAX_TIMES)))]
    t = t_all[sel]
    Kt = _grid_transform(omega, B, t, t_res)
    tail0 = np.zeros(B.shape[1:])
    if str(ds.attrs.get("irf_tail", "none")) == "power":
        n = int(ds.attrs["irf_tail_exponent"])
        I = np.array([power_tail_integral(float(omega[-1]), n, ti) for ti in t])
        Kt = Kt + 2 / np.pi * I[:, None, None] * B[-1][None]
        tail0 = 2 / np.pi * power_tail_integral(float(omega[-1]), n, 0.0) * B[-1]
    scale = entry_scale(K)
    err = float(np.max(np.abs(Kt - K[sel]) / scale))
    share = np.diag(tail0) / np.diag(scale)
    out = IrfCheck(t, Kt, K[sel], err, float(ds.attrs.get("ogilvie_error_damping", np.nan)),
                   t_res, share)
    LOG.info("IRF vs 2/pi int B cos up to %.4g s: error %.3e (tolerance %.3e)", t_res, err,
             out.tolerance)
    return out


def irf_beyond_memory(ds, factor: float = 1.25):
    """K(t) continued past the memory time (the stored IRF's length) to ``factor`` times it.

    The same transform as the stored IRF (:func:`hydroelastic.hydrodynamics.irf.impulse_response`
    with the stored tail); returns ``(t, K, cut)``, ``cut`` the largest |K_ij(t)| beyond the
    memory time over sqrt(max|K_ii| max|K_jj|): what the convolution leaves out.

    Parameters
    ----------
    ds : xarray.Dataset
        A database with its IRF.
    factor : float
        End of the continuation, in memory times.

    Returns
    -------
    t : numpy.ndarray (n_t,)
        From the memory time on (s).
    K : numpy.ndarray (n_t, n, n)
    cut : float
    """
    from .hydrodynamics.irf import impulse_response
    T = float(ds["time"].values[-1])
    dt = float(ds["time"].values[1] - ds["time"].values[0])
    t = np.arange(T, factor * T + dt / 2, dt)
    tail = str(ds.attrs.get("irf_tail", "power"))
    n = int(ds.attrs.get("irf_tail_exponent", -1))
    K, _ = impulse_response(ds["omega"].values, _pair(ds, "radiation_damping", "omega"), t,
                            tail=tail, tail_exponent=n if n > 0 else None)
    cut = float(np.max(np.abs(K[1:]) / entry_scale(_pair(ds, "irf", "time"))))
    return t, K, cut


# --- state space against the IRF ----------------------------------------------------

@dataclass
class StateSpaceCheck:
    """The state-space realisation of a database against its IRF (:func:`state_space_check`)."""

    omega: np.ndarray          # check band (rad/s)
    irf_response: np.ndarray   # K^(omega) = int_0^T K e^{i omega t} dt of the IRF (n_w, n, n)
    ss_response: np.ndarray    # -C (A + i omega)^-1 B
    time: np.ndarray
    irf: np.ndarray            # K(t) (n_t, n, n)
    ss_impulse: np.ndarray     # C exp(A t) B
    error_frequency: float     # max over omega and entries, relative per entry
    error_time: float
    tolerance: float           # the database's ss_tolerance
    order: int

    @property
    def ok(self) -> bool:
        return self.error_frequency <= self.tolerance

    def error_by_frequency(self) -> np.ndarray:
        """max over entries of the relative error at each check frequency."""
        e = np.abs(self.ss_response - self.irf_response) / entry_scale(self.irf_response)
        return e.reshape(self.omega.size, -1).max(axis=1)


def state_space_check(ds, cache_dir=None, n_omega: int = 200) -> StateSpaceCheck:
    """The state-space realisation of a database (stored, cached or computed and cached
    by :func:`hydroelastic.hydrodynamics.state_space.ensure_state_space`) against its IRF.

    Frequency domain: K^(omega) of the truncated, piecewise-linear IRF (what the
    convolution applies) on ``n_omega`` frequencies from 2 pi / T to the realisation's
    cutoff, the band and the measure the realisation was fitted to; time domain: the
    impulse response C exp(A t) B on the IRF's times.

    Parameters
    ----------
    ds : xarray.Dataset
        A database with its IRF; a realisation is added to it (in place) if it has none.
    cache_dir : path or False, optional
        Cache folder of the realisation (default: the user's; False: none).
    n_omega : int
        Frequencies of the check band.

    Returns
    -------
    StateSpaceCheck
    """
    from .hydrodynamics.state_space import ensure_state_space, realisation_from_database
    ensure_state_space(ds, cache_dir=cache_dir)
    real = realisation_from_database(ds)
    t = ds["time"].values
    K = _pair(ds, "irf", "time")
    w_top = float(ds.attrs.get("ss_omega_cutoff", ds["omega"].values.max()))
    omega = np.linspace(2 * math.pi / t[-1], w_top, n_omega)
    Kf = K.reshape(t.size, -1)
    Kw = (trig_weights(t, omega, "cos") @ Kf + 1j * (trig_weights(t, omega, "sin") @ Kf))
    Kw = Kw.reshape((omega.size,) + K.shape[1:])
    Kss_w = real.frequency_response(omega)
    Kss_t = real.impulse_response(t)
    out = StateSpaceCheck(omega, Kw, Kss_w, t, K, Kss_t,
                          float(np.max(np.abs(Kss_w - Kw) / entry_scale(Kw))),
                          float(np.max(np.abs(Kss_t - K) / entry_scale(K))),
                          float(ds.attrs.get("ss_tolerance", np.nan)), int(real.order))
    LOG.info("state space (order %d) vs IRF: frequency error %.3e (tolerance %.3e), time "
             "error %.3e", out.order, out.error_frequency, out.tolerance, out.error_time)
    return out
