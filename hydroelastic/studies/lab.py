r"""Coupling-scheme laboratory: added-mass stability, extrapolation, Aitken and IQN-ILS.

Two ways to look at one question -- which coupling of a structure FMU and the
Hydro FMU is stable and accurate, for which structure/fluid mass ratio and
step -- side by side:

* the *linear stability analysis* of the exact update the master runs
  (:func:`amplification_matrix`): the structure's own stepping code (modal
  Duhamel or FE Newmark, from :mod:`fmus.structure.models`), the Hydro FMU's
  instantaneous terms ``F = -A_inf a - C w`` (hydro-side variant; the
  radiation memory, a weak dissipative term, is left out), and the master's
  input rules (scheme order, extrapolation weights, input modes, the
  structure's ``force_interpolation``) make one step a linear map of the
  state; its spectral radius decides stability.  :func:`sdof_critical_ratio`
  is the same analysis for a single rigid dof (a point mass), the classical
  added-mass result (Causin, Gerbeau & Nobile 2005; Foerster, Wall & Ramm 2007);
* *co-simulations* of the real FMUs (:func:`run_cell`), regular head waves at
  lambda/L = 1 for a fixed simulated time, recording stable or diverged (with
  the time), the midship VBM error against the frequency-domain reference of
  the *same* (scaled) model, iterations and wall time, and a bisection for the
  measured stability threshold (:func:`measure_threshold`).

:func:`coupling_study` runs the grid scheme x variant x dt x mass-ratio scale
in parallel processes and writes ``study.csv``, ``thresholds.csv``, one heat
map per metric and ``verdict.txt``; ``hydroelastic coupling-study`` is its
command (registered by :func:`register`), ``hydroelastic coupling-run`` runs
one cell.  Results and the derivation: ``docs/coupling-lab.md``.

Mass ratio
----------
The ratio is swept with a factor on A_inf on the side that carries it (the
Hydro FMU's ``added_mass_scale`` for the hydro-side variant, the structure
FMU's for the structure side; ``ratio_by="added-mass"``, default), or with the
structure FMU's ``mass_scale`` (``ratio_by="mass"``).  The default keeps the
structure -- and so its dry natural frequencies, which decide a second kind
of instability, see the docs -- unchanged.  :func:`mass_ratios` reports the
ratios of the database's A_inf to the structure's generalised mass: heave
``A_33 / M_33``, first elastic mode, and the largest eigenvalue of
``M^-1 A_inf`` (the one that governs the added-mass instability).
"""
from __future__ import annotations

import csv
import logging
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from orchestrator.master import END_WEIGHTS, FMUError, MEAN_WEIGHTS, DivergenceError, MasterError
from orchestrator.system import Scheme

LOG = logging.getLogger(__name__)

#: the coupling schemes of the laboratory (names used on the command line)
LAB_SCHEMES = {
    "jacobi-linear": Scheme(kind="jacobi", order=["hydro", "structure"],
                            extrapolation="linear"),
    "gs-hold": Scheme(kind="gauss-seidel", order=["hydro", "structure"], extrapolation="hold"),
    "gs-linear": Scheme(kind="gauss-seidel", order=["hydro", "structure"],
                        extrapolation="linear"),
    "gs-quadratic": Scheme(kind="gauss-seidel", order=["hydro", "structure"],
                           extrapolation="quadratic"),
    # strong coupling: Gauss-Seidel iteration with the structure first, so that the
    # iterated (relaxed) values and the residual that decides convergence are the
    # interface forces (each against its own running magnitude)
    "constant": Scheme(kind="iterative", order=["structure", "hydro"], extrapolation="linear",
                       relaxation="constant", omega0=0.1, tolerance=1e-6, max_iterations=100,
                       iteration="gauss-seidel"),
    "aitken": Scheme(kind="iterative", order=["structure", "hydro"], extrapolation="linear",
                     relaxation="aitken", omega0=0.1, tolerance=1e-6, max_iterations=50,
                     iteration="gauss-seidel"),
    "iqn-ils": Scheme(kind="iterative", order=["structure", "hydro"], extrapolation="linear",
                      relaxation="iqn-ils", omega0=0.1, tolerance=1e-6, max_iterations=50,
                      iteration="gauss-seidel", reuse=8, filter_tolerance=1e-6),
}
VARIANTS = ("structure", "hydro")
RATIO_BY = ("added-mass", "mass")
#: default grid: every scheme x variant x dt x scale cell
DEFAULT_SCHEMES = ("gs-hold", "gs-linear", "gs-quadratic", "aitken", "iqn-ils")
DEFAULT_STEPS = (25, 50, 100, 300)
#: added-mass scales: paper_barge heave A_inf/M = 3.2 -> 0.096 ... 9.6
DEFAULT_SCALES = (0.03, 0.06, 0.15, 0.4, 1.0, 3.0)
#: simulated time of a cell, wave periods (3 of them the start ramp)
PERIODS = 8
RAMP_PERIODS = 3
#: |w| limit of the structure FMU in study runs (m): a diverging run stops there
DEFLECTION_LIMIT = 100.0
#: steps per period of the extra threshold measurement (all dry modes resolved)
FINE_STEPS = 600
#: steps per period of the threshold bisections (below T/300 the explicit hydro-side
#: coupling is unstable for every ratio, see the docs)
THRESHOLD_STEPS = (300, FINE_STEPS)
#: growth that counts as "diverged within a run" in the linear prediction
DETECTABLE_GROWTH = 1e8


def lab_scheme(name: str, **changes) -> Scheme:
    """A copy of ``LAB_SCHEMES[name]`` with fields changed."""
    if name not in LAB_SCHEMES:
        raise ValueError(f"scheme {name!r}; allowed: {', '.join(LAB_SCHEMES)}")
    s = LAB_SCHEMES[name]
    return replace(s, order=list(s.order), **changes)


# --------------------------------------------------------------------------
# mass ratios
# --------------------------------------------------------------------------
def _matrix(ds, name):
    return ds[name].transpose("influenced_dof", "radiating_dof").values


def _generalised(model, A):
    """(M_g, A_g) in the dry-mode coordinates of a structure model."""
    if model.kind == "fem":
        Phi = model._dry_modes()[0]
        TP = model.T @ Phi
        return Phi.T @ model.M_struct @ Phi, TP.T @ A @ TP, model.T.T @ A @ model.T
    TA = model.T.T @ A @ model.T
    return model.M_struct, TA, TA


def mass_ratios(case, structure: str, database, *, scale: float = 1.0,
                ratio_by: str = "added-mass") -> dict:
    """A_inf / M of the (scaled) model: heave, first elastic mode, largest eigenvalue.

    Returns ``{"heave", "elastic_1", "max"}``, with ``max`` the largest
    eigenvalue of ``M^-1 T^T A_inf T`` (structure coordinates).
    """
    import scipy.linalg as sla
    from hydroelastic.structure import structure_from_case
    if ratio_by not in RATIO_BY:
        raise ValueError(f"ratio_by = {ratio_by!r}; allowed: {', '.join(RATIO_BY)}")
    sa, ms = (scale, 1.0) if ratio_by == "added-mass" else (1.0, scale)
    model = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                mass_scale=ms)
    A = sa * _matrix(database, "added_mass_inf")
    Mg, Ag, TAT = _generalised(model, A)
    top = float(np.max(sla.eigh(TAT, model.M_struct, eigvals_only=True)))
    return {"heave": float(Ag[0, 0] / Mg[0, 0]), "elastic_1": float(Ag[2, 2] / Mg[2, 2]),
            "max": top}


# --------------------------------------------------------------------------
# linear stability analysis of the exact master update
# --------------------------------------------------------------------------
def _flatten(state):
    if isinstance(state, (tuple, list)):
        parts = [_flatten(s) for s in state]
        return np.concatenate(parts) if parts else np.zeros(0)
    return np.atleast_1d(np.asarray(state, dtype=float)).ravel().copy()


def _unflatten(vector, template):
    """``vector`` in the shape of ``template`` (nested tuples of arrays); (value, used)."""
    if isinstance(template, (tuple, list)):
        out, k = [], 0
        for t in template:
            v, used = _unflatten(vector[k:], t)
            out.append(v)
            k += used
        return type(template)(out), k
    arr = np.asarray(template, dtype=float)
    n = arr.size
    return vector[:n].reshape(arr.shape).copy(), n


class PointMass:
    """A rigid single dof ``m x'' = F`` stepped exactly for a linear (or held) load.

    The structure FMUs' rigid modes do the same (exact Duhamel with omega = 0):
    this is the single-dof model of the added-mass analysis.  Interface to
    :func:`amplification_matrix`: ``n_dof``, ``step``, ``outputs``,
    ``get_state``, ``set_state``.
    """

    n_dof = 1

    def __init__(self, mass: float = 1.0):
        self.m = float(mass)
        self.x = np.zeros(1)
        self.v = np.zeros(1)
        self.p = np.zeros(1)

    def step(self, F, h, F_end=None):
        F0 = np.asarray(F, dtype=float)
        F1 = F0 if F_end is None else np.asarray(F_end, dtype=float)
        self.x = self.x + h * self.v + h * h * (F0 / 3 + F1 / 6) / self.m
        self.v = self.v + h * (F0 + F1) / (2 * self.m)
        self.p = F1.copy()

    def outputs(self):
        return dict(v=self.v.copy(), w=self.x.copy(), a=self.p / self.m)

    def get_state(self):
        return (self.x.copy(), self.v.copy(), self.p.copy())

    def set_state(self, state):
        self.x, self.v, self.p = (np.array(s, dtype=float) for s in state)


def memory_weights(database, h: float, memory_time: float) -> np.ndarray:
    """Weights ``W_j = int_{j h}^{(j+1) h} K`` (j = 0 .. m-1) of the Hydro FMU's radiation
    memory for a constant step, truncated at ``memory_time`` (K linear between its samples,
    as in :class:`fmus.hydro.radiation.RadiationMemory`)."""
    t = database["time"].values
    K = database["irf"].transpose("time", "influenced_dof", "radiating_dof").values
    T = min(float(memory_time), float(t[-1]))
    dt = t[1] - t[0]
    Kc = np.concatenate([np.zeros((1,) + K.shape[1:]),
                         np.cumsum(0.5 * dt * (K[1:] + K[:-1]), axis=0)])

    def kc(tau):
        tau = np.minimum(tau, T)
        k = np.clip((tau / dt).astype(int), 0, t.size - 2)
        s = (tau - t[k])[:, None, None]
        return Kc[k] + K[k] * s + (K[k + 1] - K[k]) * s ** 2 / (2 * dt)

    m = max(1, int(math.ceil(T / h - 1e-9)))
    return np.diff(kc(h * np.arange(m + 1)), axis=0)


def amplification_matrix(structure, A_inf, C, h: float, scheme: Scheme, *,
                         hydro_side: bool = True, force_interpolation: int = 1,
                         memory=None) -> np.ndarray:
    r"""One communication step of the coupled linear system as a matrix.

    The state is ``[structure state, F_previous, u_n, u_n-1, u_n-2]`` with the
    interface values ``u = [v, w, a, F]`` (the structure's outputs and the
    hydro force) and the step is the master's, for the asymptotic extrapolation
    order (the cold start is irrelevant to stability):

    * the hydro part is ``F = -A_inf a_in - C w_in`` (hydro-side variant; the
      radiation memory is left out) or ``F = 0`` (structure side: no
      instantaneous term at all);
    * inputs are set by the master's rules: an FMU that steps before its source
      gets the prediction (``END_WEIGHTS``; ``MEAN_WEIGHTS`` for a
      ``"mean"``-mode structure with ``force_interpolation = 0``); a
      Gauss-Seidel follower gets the new value (``"end"`` inputs, or hold) or
      the mean ``(u_n + u_n+1)/2``; the hydro FMU is in ``"end"`` mode for the
      hydro-side variant;
    * ``kind = "iterative"`` is its converged fixed point (the same for any
      relaxation and for the Jacobi or Gauss-Seidel iteration): ``"end"``
      inputs get ``u_n+1``, ``"mean"`` ones ``(u_n + u_n+1)/2``.

    Parameters
    ----------
    structure : StructureModel or PointMass
        With ``n_dof``, ``step(F, h, F_end=None)``, ``outputs()`` (``v``, ``w``,
        ``a``), ``get_state()``, ``set_state()``; it is used (and left) in
        some state.
    A_inf, C : (n, n) arrays
        Interface added mass and hydrostatic stiffness of the Hydro FMU.
    h : float
    scheme : Scheme
    hydro_side : bool
    force_interpolation : {0, 1}
        The structure FMU's parameter (1: ramp to the end value, ``"end"``
        input; 0: held, ``"mean"`` input).
    memory : (m, n, n) array, optional
        Radiation memory weights (:func:`memory_weights`, truncated): adds
        ``F_mem = -sum_j W_j v_in(n+1-j)`` and the last m - 1 velocity inputs
        to the state.

    Returns
    -------
    (N, N) array
    """
    n = structure.n_dof
    A_inf = np.asarray(A_inf, dtype=float).reshape(n, n)
    C = np.asarray(C, dtype=float).reshape(n, n)
    template = structure.get_state()
    ns = _flatten(template).size
    nU = 4 * n
    Wm = np.zeros((0, n, n)) if memory is None else np.asarray(memory, dtype=float)
    nm = max(0, Wm.shape[0] - 1) * n            # velocity history of the memory
    N = ns + n + 3 * nU + nm
    p = {"hold": 0, "linear": 1, "quadratic": 2}[scheme.extrapolation]
    s_end = force_interpolation == 1
    h_end = bool(hydro_side)
    V, W, Aa, F = (slice(k * n, (k + 1) * n) for k in range(4))

    def hydro(u, hist):                            # u: interface vector as input
        F_ = np.zeros(n)
        if Wm.shape[0]:
            F_ -= Wm[0] @ u[V]
            for j in range(1, Wm.shape[0]):
                F_ -= Wm[j] @ hist[(j - 1) * n:j * n]
            used_v[0] = u[V].copy()
        if hydro_side:
            F_ -= A_inf @ u[Aa] + C @ u[W]
        return F_

    used_v = [np.zeros(n)]

    def struct(xs, Fp, F_in):
        structure.set_state(_unflatten(xs, template)[0])
        if s_end:
            structure.step(Fp, h, F_end=F_in)
        else:
            structure.step(F_in, h)
        o = structure.outputs()
        used[0] = F_in            # the structure FMU keeps it as F_previous
        return _flatten(structure.get_state()), o["v"], o["w"], o["a"]

    used = [None]

    order = scheme.order or ["structure", "hydro"]

    def residual(xs, Fp, U0, hist, F1):
        """Fixed-point residual of the converged iteration, affine in F1."""
        y = np.zeros(nU)
        _, y[V], y[W], y[Aa] = struct(xs, Fp, F1 if s_end else 0.5 * (F1 + U0[F]))
        return hydro(y if h_end else 0.5 * (y + U0), hist) - F1

    if scheme.kind == "iterative":
        # its Jacobian in F1 does not depend on the state: from the zero state, exactly
        # (differences around a state with large forces would lose the digits)
        z = np.zeros(N)
        xs0, U00, hist0 = z[:ns], z[:nU], z[:nm]
        Jfix = np.column_stack([residual(xs0, z[:n], U00, hist0, e) for e in np.eye(n)])

    def step(X):
        xs = X[:ns]
        Fp = X[ns:ns + n]
        U = [X[ns + n + k * nU: ns + n + (k + 1) * nU] for k in range(3)]
        hist = X[ns + n + 3 * nU:]
        w_end = sum(c * u for c, u in zip(END_WEIGHTS[p], U))
        w_mean = sum(c * u for c, u in zip(MEAN_WEIGHTS[p], U))
        pred_s = w_end if s_end else w_mean          # what a leading structure gets
        pred_h = w_end if h_end else w_mean          # ... a leading hydro
        follow = lambda new, old: new if p == 0 else 0.5 * (new + old)
        Y = np.zeros(nU)
        if scheme.kind == "jacobi":
            F1 = hydro(pred_h, hist)
            xs1, Y[V], Y[W], Y[Aa] = struct(xs, Fp, pred_s[F])
        elif scheme.kind == "gauss-seidel" and order[0] == "hydro":
            F1 = hydro(pred_h, hist)
            xs1, Y[V], Y[W], Y[Aa] = struct(xs, Fp, F1 if s_end else follow(F1, U[0][F]))
        elif scheme.kind == "gauss-seidel":
            xs1, Y[V], Y[W], Y[Aa] = struct(xs, Fp, pred_s[F])
            u = Y.copy() if h_end else (Y if p == 0 else 0.5 * (Y + U[0]))
            F1 = hydro(u, hist)
        else:                                        # converged iteration
            b = residual(xs, Fp, U[0], hist, np.zeros(n))
            F1 = np.linalg.solve(Jfix, -b)
            xs1, Y[V], Y[W], Y[Aa] = struct(xs, Fp, F1 if s_end else 0.5 * (F1 + U[0][F]))
            u = Y if h_end else 0.5 * (Y + U[0])
            F1 = hydro(np.concatenate([u[:3 * n], F1]), hist)     # sets used_v
        Y[F] = F1
        hist1 = np.concatenate([used_v[0], hist[:-n]]) if nm else hist
        return np.concatenate([xs1, used[0], Y, U[0], U[1], hist1])

    return np.column_stack([step(e) for e in np.eye(N)])


def spectral_radius(M) -> float:
    """Largest |eigenvalue|."""
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def sdof_critical_ratio(scheme: Scheme, force_interpolation: int = 1, *, h: float = 1.0,
                        lo: float = 1e-3, hi: float = 100.0) -> float:
    """Critical m_a / m of a rigid single dof (point mass) with hydro-side added mass.

    The Hydro FMU returns ``F = -m_a a_in`` (no hydrostatics, h -> 0 limit);
    bisection on the spectral radius of :func:`amplification_matrix`.  For
    Gauss-Seidel hydro then structure with the ramp (``force_interpolation =
    1``) this is the root of the recurrence
    ``a_n+1 = -(m_a/m) sum_j END_WEIGHTS[p][j] a_n-j``: 1 (hold), 1/3
    (linear), 1/7 (quadratic).  Returns ``inf`` if stable up to ``hi``.
    """
    pm = PointMass(1.0)

    def unstable(r):
        M = amplification_matrix(pm, [[r]], [[0.0]], h, scheme,
                                 force_interpolation=force_interpolation)
        return spectral_radius(M) > 1 + 1e-6

    if not unstable(hi):
        return math.inf
    if unstable(lo):
        return 0.0
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
        if hi / lo < 1 + 1e-9:
            break
    return math.sqrt(lo * hi)


def _surrogate_model(case, structure, database, variant, scale, ratio_by):
    from hydroelastic.structure import structure_from_case
    sa, ms = (scale, 1.0) if ratio_by == "added-mass" else (1.0, scale)
    A = _matrix(database, "added_mass_inf")
    C = _matrix(database, "hydrostatic_stiffness")
    hydro = variant == "hydro"
    model = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                mass_scale=ms, added_mass_inf=None if hydro else sa * A,
                                hydrostatics=not hydro)
    return model, sa * A, C


def predicted_rho(case, structure, database, variant, scheme: Scheme, step_size, scale,
                  ratio_by="added-mass") -> float:
    """Spectral radius of the linear analysis for one study cell."""
    model, A, C = _surrogate_model(case, structure, database, variant, scale, ratio_by)
    return spectral_radius(amplification_matrix(model, A, C, step_size, scheme,
                                                hydro_side=variant == "hydro"))


def predicted_threshold(case, structure, database, scheme: Scheme, step_size, *,
                        n_steps: int, ratio_by="added-mass", lo=1e-3, hi=30.0) -> float:
    """Smallest scale at which the hydro-side linear analysis grows by
    ``DETECTABLE_GROWTH`` within ``n_steps`` (the run length): the prediction
    of what a run of that length sees as divergence.  0 if unstable at ``lo``
    (``lo`` for ratio_by="mass" is the largest mass scale), inf if stable at ``hi``.
    """
    margin = math.log(DETECTABLE_GROWTH) / n_steps

    def unstable(s):
        return predicted_rho(case, structure, database, "hydro", scheme, step_size, s,
                             ratio_by) > math.exp(margin)

    grows = (lambda s: unstable(s)) if ratio_by == "added-mass" else (lambda s: unstable(1 / s))
    if not grows(hi):
        return math.inf
    if grows(lo):
        return 0.0
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
        if hi / lo < 1.002:
            break
    s = math.sqrt(lo * hi)
    return s if ratio_by == "added-mass" else 1 / s


# --------------------------------------------------------------------------
# co-simulation cells
# --------------------------------------------------------------------------
def reference_vbm(case, structure, database, omega, variant, scale, ratio_by="added-mass"):
    """Frequency-domain midship VBM amplitude of the same scaled model (N m)."""
    from hydroelastic.frequency_domain import response
    from hydroelastic.structure import structure_from_case
    sa, ms = (scale, 1.0) if ratio_by == "added-mass" else (1.0, scale)
    db = database
    if sa != 1.0:
        db = database.copy()
        db["added_mass_inf"] = database["added_mass_inf"] * sa
    on_structure = variant == "structure"
    A = _matrix(db, "added_mass_inf")
    model = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                mass_scale=ms, added_mass_inf=A if on_structure else None)
    fd = response(case, structure, db, [omega], structure_model=model,
                  added_mass_on_structure=on_structure)
    j = case.midship_section
    return float(abs(fd["bending_moment"].values[0, j]))


def cell_parameters(variant, scale, ratio_by):
    """(structure parameters, hydro parameters) that set the variant's ratio."""
    sp = {"deflection_limit": DEFLECTION_LIMIT}
    hp = {}
    if ratio_by == "added-mass":
        (hp if variant == "hydro" else sp)["added_mass_scale"] = float(scale)
    else:
        sp["mass_scale"] = float(scale)
    return sp, hp


def _row(variant, scheme, steps_per_period, dt, scale, ratio_by, n_steps, **changes):
    row = dict(variant=variant, scheme=scheme, steps_per_period=steps_per_period, dt=dt,
               scale=scale, ratio_by=ratio_by, n_steps=n_steps, status="stable",
               t_diverged=math.nan, failure="", vbm=math.nan, vbm_reference=math.nan,
               vbm_error=math.nan, settled=False, mean_iterations=1.0, max_iterations=1,
               wall_time=math.nan)
    row.update(changes)
    return row


def run_cell(structure_fmu, hydro_fmu, case, *, variant: str, scheme: str | Scheme,
             steps_per_period: int, scale: float, ratio_by: str = "added-mass",
             periods: int = PERIODS, lambda_over_L: float = 1.0, reference=None,
             out_dir=None) -> dict:
    """One co-simulation of the laboratory; a diverged run is a result, not an error.

    Returns a row: ``status`` ("stable", "diverged" or "failed"), ``t_diverged``
    (s), ``failure``, ``vbm`` and ``vbm_error`` (against ``reference`` when
    given), ``mean_iterations``, ``max_iterations``, ``wall_time`` (s),
    ``n_steps``, ``settled``.
    """
    from hydroelastic.case import resolve
    from hydroelastic.coupling import coupled_system
    from orchestrator.fit import steady_amplitude
    from orchestrator.master import run as run_master
    case = resolve(case)
    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r}; allowed: {', '.join(VARIANTS)}")
    sch = lab_scheme(scheme) if isinstance(scheme, str) else scheme
    name = scheme if isinstance(scheme, str) else (
        f"iterative-{sch.relaxation}" if sch.kind == "iterative"
        else f"{sch.kind}-{sch.extrapolation}")
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    h = T / steps_per_period
    n_steps = int(round(periods * steps_per_period))
    sp, hp = cell_parameters(variant, scale, ratio_by)
    hp.update(wave_frequency=omega, wave_amplitude=case.wave_amplitude,
              ramp_time=RAMP_PERIODS * T)
    j = case.midship_section
    system = coupled_system(structure_fmu, hydro_fmu, step_size=h, stop_time=n_steps * h,
                            scheme=sch, hydro_side=variant == "hydro",
                            structure_parameters=sp, hydro_parameters=hp,
                            record=[f"structure.M[{j + 1}]"],
                            name=f"{case.name}_{variant}_{name}")
    row = _row(variant, name, steps_per_period, h, scale, ratio_by, n_steps)
    t0 = time.perf_counter()
    try:
        ds = run_master(system, out_dir=out_dir, stem=system.name)
    except DivergenceError as err:
        ds = err.results
        row.update(status="diverged", t_diverged=err.time,
                   failure=f"{err.signal} = {err.value:.3g}")
    except FMUError as err:
        ds = err.results
        text = str(err)
        diverged = "deflection" in text or "non-finite" in text
        row.update(status="diverged" if diverged else "failed",
                   t_diverged=err.time + h if diverged else math.nan,
                   failure=(f"structure deflection_limit {DEFLECTION_LIMIT:g} m" if
                            "deflection" in text else text.splitlines()[0])[:200])
    except MasterError as err:          # pragma: no cover - other master failures
        ds = err.results
        row.update(status="failed", failure=str(err).splitlines()[0][:200])
    row["wall_time"] = time.perf_counter() - t0
    if ds is not None and "iterations" in ds and ds.sizes.get("time", 0) > 1:
        it = ds["iterations"].values[1:]
        it = it[it > 0]
        if it.size:
            row["mean_iterations"] = float(np.mean(it))
            row["max_iterations"] = int(np.max(it))
    if row["status"] == "stable":
        t = ds["time"].values
        sig = ds[f"structure.M[{j + 1}]"].values
        fit = steady_amplitude(t, sig, omega, window_periods=max(1, min(4, periods // 2)))
        row["vbm"], row["settled"] = fit.amplitude, fit.settled
        if reference is not None:
            row["vbm_reference"] = float(reference)
            row["vbm_error"] = fit.amplitude / reference - 1
    return row


def measure_threshold(structure_fmu, hydro_fmu, case, *, scheme: str | Scheme,
                      steps_per_period: int, guess: float, ratio_by: str = "added-mass",
                      periods: int = PERIODS, rel: float = 0.03, span: float = 1.3,
                      max_runs: int = 12) -> dict:
    """Bisection (in log scale) for the scale above which the hydro-side run diverges.

    Starts from ``[guess / span, guess * span]`` (widened if needed).  For
    ``ratio_by = "mass"`` the ratio falls as the scale grows, so the bracket is
    on ``1 / mass_scale``.  Returns ``{"threshold", "stable", "diverged",
    "runs"}`` with the largest stable and the smallest diverged scale found
    (``threshold`` their geometric mean; nan if no bracket).
    """
    to_scale = (lambda x: x) if ratio_by == "added-mass" else (lambda x: 1 / x)
    runs = []

    def diverges(x):
        r = run_cell(structure_fmu, hydro_fmu, case, variant="hydro", scheme=scheme,
                     steps_per_period=steps_per_period, scale=to_scale(x), ratio_by=ratio_by,
                     periods=periods)
        runs.append((to_scale(x), r["status"], r["t_diverged"]))
        return r["status"] != "stable"

    x = guess if ratio_by == "added-mass" else 1 / guess
    lo, hi = x / span, x * span
    while diverges(lo) and len(runs) < max_runs:
        hi, lo = lo, lo / span
    if runs[-1][1] != "stable":
        return dict(threshold=math.nan, stable=math.nan, diverged=to_scale(hi), runs=runs)
    while not diverges(hi) and len(runs) < max_runs:
        lo, hi = hi, hi * span
    if runs[-1][1] == "stable":
        return dict(threshold=math.nan, stable=to_scale(lo), diverged=math.nan, runs=runs)
    while hi / lo > 1 + rel and len(runs) < max_runs:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if diverges(mid) else (mid, hi)
    return dict(threshold=to_scale(math.sqrt(lo * hi)), stable=to_scale(lo),
                diverged=to_scale(hi), runs=runs)


# --------------------------------------------------------------------------
# the study
# --------------------------------------------------------------------------
_WORKER = {}


def _worker_context(case, structure, build_dir):
    key = (case.name, structure, str(build_dir))
    if key not in _WORKER:
        from .runs import prepare
        _WORKER[key] = prepare(case, structure, build_dir)
    return _WORKER[key]


def _cell_job(job):
    p = _worker_context(job["case"], job["structure"], job["build_dir"])
    try:
        row = run_cell(p["structure_fmu"], p["hydro_fmu"], p["case"], variant=job["variant"],
                       scheme=job["scheme"], steps_per_period=job["steps"], scale=job["scale"],
                       ratio_by=job["ratio_by"], periods=job["periods"],
                       reference=job["reference"])
    except Exception as exc:          # a broken cell must not stop the study
        LOG.exception("cell %s failed", job)
        T = 2 * math.pi / p["case"].wave_frequency(1.0)
        row = _row(job["variant"], job["scheme"], job["steps"], T / job["steps"], job["scale"],
                   job["ratio_by"], job["steps"] * job["periods"], status="failed",
                   failure=f"{type(exc).__name__}: {exc}"[:200], mean_iterations=math.nan,
                   max_iterations=0)
    try:
        T = 2 * math.pi / p["case"].wave_frequency(1.0)
        row["rho_linear"] = predicted_rho(p["case"], job["structure"], p["database"],
                                          job["variant"], lab_scheme(job["scheme"]),
                                          T / job["steps"], job["scale"], job["ratio_by"])
    except Exception as exc:          # pragma: no cover
        LOG.warning("linear analysis of %s failed: %s", job, exc)
        row["rho_linear"] = math.nan
    return row


def _threshold_job(job):
    p = _worker_context(job["case"], job["structure"], job["build_dir"])
    T = 2 * math.pi / p["case"].wave_frequency(1.0)
    n_steps = int(job["periods"] * job["steps"])
    sch = lab_scheme(job["scheme"])
    pred = predicted_threshold(p["case"], job["structure"], p["database"], sch,
                               T / job["steps"], n_steps=n_steps, ratio_by=job["ratio_by"])
    guess = pred if 0 < pred < math.inf else job["sdof_scale"]
    m = measure_threshold(p["structure_fmu"], p["hydro_fmu"], p["case"], scheme=sch,
                          steps_per_period=job["steps"], guess=guess, ratio_by=job["ratio_by"],
                          periods=job["periods"])
    return dict(scheme=job["scheme"], steps_per_period=job["steps"], dt=T / job["steps"],
                sdof_ratio=job["sdof_ratio"], sdof_scale=job["sdof_scale"],
                linear_scale=pred, measured_scale=m["threshold"],
                measured_stable=m["stable"], measured_diverged=m["diverged"],
                runs=len(m["runs"]))


def _job(job):
    return _cell_job(job) if job["kind"] == "cell" else _threshold_job(job)


def _cost(job):
    """Rough cost (doStep passes) to start the longest jobs first."""
    if job["kind"] == "threshold":
        return job["steps"] * job["periods"] * 6
    it = {"aitken": 10, "constant": 25, "iqn-ils": 3}.get(job["scheme"], 1)
    return job["steps"] * job["periods"] * it * (1.5 if job["variant"] == "hydro" else 1.0)


_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _map(fn, jobs, processes, progress=None):
    total = len(jobs)
    done0 = 0
    out = [None] * len(jobs)
    order = sorted(range(len(jobs)), key=lambda i: -_cost(jobs[i]))
    if processes > 1 and len(jobs) > 1:
        # fresh interpreters with single-threaded BLAS: two processes with OpenBLAS
        # threads on two cores run each cell twice as slowly as one process alone
        import multiprocessing
        import os
        from concurrent.futures import as_completed
        saved = {k: os.environ.get(k) for k in _THREAD_VARS}
        os.environ.update({k: "1" for k in _THREAD_VARS})
        try:
            with ProcessPoolExecutor(max_workers=processes,
                                     mp_context=multiprocessing.get_context("spawn")) as ex:
                futures = {ex.submit(fn, jobs[i]): i for i in order}
                for k, f in enumerate(as_completed(futures)):
                    out[futures[f]] = f.result()
                    if progress:
                        progress((done0 + k + 1) / total)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    else:
        for k, i in enumerate(order):
            out[i] = fn(jobs[i])
            if progress:
                progress((done0 + k + 1) / total)
    return out


def coupling_study(case, structure="modal", out_dir=None, *, schemes=DEFAULT_SCHEMES,
                   variants=VARIANTS, steps=DEFAULT_STEPS, scales=DEFAULT_SCALES,
                   ratio_by="added-mass", periods=PERIODS, processes=2, build_dir=None,
                   thresholds=True, threshold_schemes=("gs-hold", "gs-linear", "gs-quadratic"),
                   threshold_steps=None, progress=None) -> dict:
    """The grid scheme x variant x dt x scale, the stability thresholds, files.

    Returns ``{"rows", "thresholds", "ratios", "orders", "files", "wall_time",
    "verdict"}``; with ``out_dir`` writes ``study.csv``, ``thresholds.csv``,
    ``heatmap_<metric>.png`` and ``verdict.txt`` there.
    """
    from hydroelastic.case import resolve
    from .runs import prepare
    t_start = time.perf_counter()
    case = resolve(case)
    for name in schemes:
        lab_scheme(name)
    if ratio_by not in RATIO_BY:
        raise ValueError(f"ratio_by = {ratio_by!r}; allowed: {', '.join(RATIO_BY)}")
    p = prepare(case, structure, build_dir)
    build_dir = str(Path(p["structure_fmu"]).parent)
    db = p["database"]
    omega = case.wave_frequency(1.0)
    ratios = {s: mass_ratios(case, structure, db, scale=s, ratio_by=ratio_by) for s in scales}
    refs = {(v, s): reference_vbm(case, structure, db, omega, v, s, ratio_by)
            for v in variants for s in scales}
    jobs = [dict(case=case, structure=structure, build_dir=build_dir, variant=v, scheme=sc, steps=n,
                 scale=s, ratio_by=ratio_by, periods=periods, reference=refs[(v, s)])
            for v in variants for sc in schemes for n in steps for s in scales]
    tjobs = []
    if thresholds and "hydro" in variants:
        base = mass_ratios(case, structure, db, scale=1.0, ratio_by=ratio_by)["max"]
        tsteps = tuple(threshold_steps) if threshold_steps else THRESHOLD_STEPS
        for sc in threshold_schemes:
            r_c = sdof_critical_ratio(lab_scheme(sc))
            s_c = r_c / base if ratio_by == "added-mass" else base / r_c
            for n in tsteps:
                tjobs.append(dict(case=case, structure=structure, build_dir=build_dir, scheme=sc,
                                  steps=n, ratio_by=ratio_by, periods=periods,
                                  sdof_ratio=r_c, sdof_scale=s_c))
    done = _map(_job, [dict(job, kind="cell") for job in jobs]
                + [dict(job, kind="threshold") for job in tjobs], processes, progress)
    rows, trows = done[:len(jobs)], done[len(jobs):]
    for r in rows:
        rr = ratios[r["scale"]]
        r["heave_ratio"], r["elastic1_ratio"], r["max_ratio"] = (
            rr["heave"], rr["elastic_1"], rr["max"])
    for t in trows:
        for key in ("linear", "measured"):
            s = t[f"{key}_scale"]
            t[f"{key}_ratio"] = (mass_ratios(case, structure, db, scale=s, ratio_by=ratio_by)
                                 ["max"] if s and math.isfinite(s) else math.nan)
        t["measured_vs_sdof"] = t["measured_ratio"] / t["sdof_ratio"] - 1
        t["measured_vs_linear"] = t["measured_ratio"] / t["linear_ratio"] - 1 \
            if t["linear_ratio"] and math.isfinite(t["linear_ratio"]) else math.nan
    orders = observed_orders(rows)
    wall = time.perf_counter() - t_start
    result = dict(rows=rows, thresholds=trows, ratios=ratios, orders=orders, wall_time=wall,
                  files=[], case=case.name, structure=structure, ratio_by=ratio_by,
                  periods=periods, processes=processes)
    result["verdict"] = verdict(result)
    if out_dir is not None:
        result["files"] = write_study(result, out_dir)
    return result


def observed_orders(rows, variant="structure", scale=1.0,
                    schemes=("gs-hold", "gs-linear", "gs-quadratic")) -> list[dict]:
    """Observed order of the midship VBM error in dt per scheme (stable cells, one scale).

    ``order`` is the least-squares slope of log|error| against log dt over the
    stable steps; ``pairwise`` the slopes between neighbouring steps.
    """
    out = []
    for sc in schemes:
        cells = sorted((r for r in rows if r["variant"] == variant and r["scheme"] == sc
                        and r.get("scale") == scale and r.get("status") == "stable"
                        and math.isfinite(r.get("vbm_error", math.nan))),
                       key=lambda r: r["dt"])
        if len(cells) < 2:
            continue
        dt = np.array([r["dt"] for r in cells])
        e = np.abs(np.array([r["vbm_error"] for r in cells]))
        slope = float(np.polyfit(np.log(dt), np.log(e), 1)[0])
        pair = [float(np.log(e[k + 1] / e[k]) / np.log(dt[k + 1] / dt[k]))
                for k in range(len(dt) - 1)]
        out.append(dict(variant=variant, scheme=sc, scale=scale,
                        steps_per_period=[r["steps_per_period"] for r in cells],
                        errors=e.tolist(), order=slope, pairwise=pair))
    return out


def stable_limits(rows) -> dict:
    """(variant, scheme, steps) -> largest scale below which every cell is stable."""
    out = {}
    keys = sorted({(r["variant"], r["scheme"], r["steps_per_period"]) for r in rows},
                  key=lambda k: (k[0], k[1], k[2]))
    for key in keys:
        cells = sorted((r for r in rows if (r["variant"], r["scheme"], r["steps_per_period"])
                        == key), key=lambda r: r.get("max_ratio", r["scale"]))
        last = None
        for r in cells:
            if r["status"] != "stable":
                break
            last = r
        out[key] = (last, all(r["status"] == "stable" for r in cells), cells)
    return out


def verdict(result) -> str:
    """The short text report (also ``verdict.txt``)."""
    rows = result["rows"]
    lines = [f"coupling study: {result['case']}, {result['structure']} structure, "
             f"lambda/L = 1, {result['periods']} wave periods per cell, ratio swept by "
             f"{result['ratio_by']}; {len(rows)} cells in {result['wall_time']:.0f} s "
             f"on {result['processes']} processes"]
    scales = sorted(result["ratios"])
    lines.append("mass ratios A_inf/M (heave / elastic_1 / largest eigenvalue of M^-1 A_inf) "
                 "per scale:")
    for s in scales:
        r = result["ratios"][s]
        lines.append(f"  scale {s:g}: {r['heave']:.3g} / {r['elastic_1']:.3g} / {r['max']:.3g}")
    steps = sorted({r["steps_per_period"] for r in rows})
    lines.append("")
    lines.append("stable up to heave ratio (all cells at or below it stable; 'all' = whole "
                 "grid, '-' = none):")
    lines.append(f"{'variant':>9} {'scheme':>13} " + " ".join(f"{'T/' + str(n):>9}"
                                                              for n in steps))
    lim = stable_limits(rows)
    for v in VARIANTS:
        for sc in dict.fromkeys(r["scheme"] for r in rows):
            cells = []
            for n in steps:
                if (v, sc, n) not in lim:
                    cells.append(f"{'':>9}")
                    continue
                last, every, _ = lim[(v, sc, n)]
                cells.append(f"{'all' if every else ('-' if last is None else format(last['heave_ratio'], '.3g')):>9}")
            if any(c.strip() for c in cells):
                lines.append(f"{v:>9} {sc:>13} " + " ".join(cells))
    # VBM accuracy and iterations at the highest ratio
    top = max(scales, key=lambda s: result["ratios"][s]["max"])
    lines.append("")
    lines.append(f"at the highest ratio (scale {top:g}, heave ratio "
                 f"{result['ratios'][top]['heave']:.3g}), hydro side:")
    for r in sorted((r for r in rows if r["scale"] == top and r["variant"] == "hydro"),
                    key=lambda r: (r["scheme"], r["steps_per_period"])):
        if r["status"] == "stable":
            lines.append(f"  {r['scheme']:>13} T/{r['steps_per_period']:<4d} stable, VBM error "
                         f"{r['vbm_error']:+.2e}, iterations mean {r['mean_iterations']:.2f} "
                         f"max {r['max_iterations']}, {r['wall_time']:.1f} s")
        else:
            lines.append(f"  {r['scheme']:>13} T/{r['steps_per_period']:<4d} {r['status']} at "
                         f"t = {r.get('t_diverged', math.nan):.1f} s "
                         f"(rho_linear {r.get('rho_linear', math.nan):.3f})")
    if result["orders"]:
        lines.append("")
        lines.append("observed order of the midship VBM error in dt (structure side, scale 1):")
        for o in result["orders"]:
            lines.append(f"  {o['scheme']:>13}: {o['order']:.2f} (pairwise "
                         + ", ".join(f"{x:.2f}" for x in o["pairwise"]) + "; errors "
                         + ", ".join(f"{e:.2e}" for e in o["errors"]) + " at T/"
                         + ", T/".join(str(n) for n in o["steps_per_period"]) + ")")
    if result["thresholds"]:
        lines.append("")
        lines.append("hydro-side explicit stability threshold, as largest eigenvalue of "
                     "M^-1 A_inf (critical m_a/m):")
        lines.append(f"{'scheme':>13} {'T/dt':>6} {'single dof':>10} {'linear':>8} "
                     f"{'measured':>9} {'vs sdof':>8} {'vs linear':>9}")
        for t in result["thresholds"]:
            lines.append(f"{t['scheme']:>13} {t['steps_per_period']:>6} {t['sdof_ratio']:10.4f} "
                         f"{t['linear_ratio']:8.4f} {t['measured_ratio']:9.4f} "
                         f"{t['measured_vs_sdof']:+8.1%} {t['measured_vs_linear']:+9.1%}")
    return "\n".join(lines)


# --------------------------------------------------------------------------
# files: CSV and heat maps
# --------------------------------------------------------------------------
CSV_FIELDS = ["variant", "scheme", "steps_per_period", "dt", "ratio_by", "scale", "heave_ratio",
              "elastic1_ratio", "max_ratio", "status", "t_diverged", "failure", "rho_linear",
              "vbm", "vbm_reference", "vbm_error", "settled", "mean_iterations",
              "max_iterations", "wall_time", "n_steps"]
THRESHOLD_FIELDS = ["scheme", "steps_per_period", "dt", "sdof_ratio", "linear_ratio",
                    "measured_ratio", "measured_vs_sdof", "measured_vs_linear", "sdof_scale",
                    "linear_scale", "measured_scale", "measured_stable", "measured_diverged",
                    "runs"]

#: metric -> (title, colour-bar label, log colour scale)
METRICS = {
    "stability": ("stable or diverged (colour: time of divergence)", "time of divergence (s)",
                  False),
    "vbm_error": ("midship VBM error against the frequency domain",
                  "|VBM / VBM_FD - 1| (%)", True),
    "mean_iterations": ("mean iterations per step", "doStep passes per step", False),
    "max_iterations": ("max iterations per step", "doStep passes per step", False),
    "wall_time": ("wall time of the cell", "wall time (s)", True),
}


def _write_csv(path, rows, fields):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return path


def write_study(result, out_dir) -> list:
    """study.csv, thresholds.csv, verdict.txt and the heat maps."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [_write_csv(out / "study.csv", result["rows"], CSV_FIELDS)]
    if result["thresholds"]:
        files.append(_write_csv(out / "thresholds.csv", result["thresholds"], THRESHOLD_FIELDS))
    (out / "verdict.txt").write_text(result["verdict"] + "\n")
    files.append(out / "verdict.txt")
    for metric in METRICS:
        files.append(heatmap(result, metric, out / f"heatmap_{metric}.png"))
    return files


def heatmap(result, metric, path):
    """One figure: a panel per (variant, dt), schemes x mass ratio, coloured by metric."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize
    rows = result["rows"]
    title, label, log = METRICS[metric]
    variants = [v for v in VARIANTS if any(r["variant"] == v for r in rows)]
    steps = sorted({r["steps_per_period"] for r in rows})
    schemes = list(dict.fromkeys(r["scheme"] for r in rows))
    scales = sorted(result["ratios"], key=lambda s: result["ratios"][s]["max"])
    cell = {(r["variant"], r["steps_per_period"], r["scheme"], r["scale"]): r for r in rows}

    def value(r):
        if r is None:
            return math.nan
        if metric == "stability":
            return r["t_diverged"] if r["status"] != "stable" else math.nan
        if r["status"] != "stable" and metric != "wall_time":
            return math.nan
        if metric in ("mean_iterations", "max_iterations") and not _iterative(r):
            return math.nan
        v = r.get(metric, math.nan)
        if metric == "vbm_error":
            v = 100 * abs(v)
        return float(v) if v is not None else math.nan

    vals = [value(cell.get((v, n, sc, s))) for v in variants for n in steps
            for sc in schemes for s in scales]
    finite = [x for x in vals if math.isfinite(x) and (x > 0 or not log)]
    vmin, vmax = (min(finite), max(finite)) if finite else (1e-3, 1.0)
    if log and vmin == vmax:
        vmin, vmax = vmin / 2, vmax * 2
    norm = LogNorm(vmin, vmax) if log else Normalize(vmin, vmax if vmax > vmin else vmin + 1)
    cmap = plt.get_cmap("viridis" if metric != "stability" else "autumn").copy()
    fig, axes = plt.subplots(len(variants), len(steps), squeeze=False,
                             figsize=(2.0 + 2.3 * len(steps) * max(1, len(scales)) / 5,
                                      1.2 + 0.42 * len(schemes) * len(variants) + 0.9))
    im = None
    for i, v in enumerate(variants):
        for k, n in enumerate(steps):
            ax = axes[i][k]
            Z = np.array([[value(cell.get((v, n, sc, s))) for s in scales] for sc in schemes])
            masked = np.ma.masked_invalid(Z if not log else np.where(Z > 0, Z, np.nan))
            im = ax.imshow(masked, cmap=cmap, norm=norm, aspect="auto")
            for a, sc in enumerate(schemes):
                for b, s in enumerate(scales):
                    r = cell.get((v, n, sc, s))
                    txt, colour = _cell_text(metric, r, Z[a, b])
                    ink = "black"
                    if r is not None and not math.isfinite(Z[a, b]):
                        ax.add_patch(plt.Rectangle((b - 0.5, a - 0.5), 1, 1, color=colour,
                                                   zorder=0))
                    elif math.isfinite(Z[a, b]) and (Z[a, b] > 0 or not log):
                        rgb = cmap(norm(Z[a, b]))[:3]
                        if 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2] < 0.45:
                            ink = "white"
                    ax.text(b, a, txt, ha="center", va="center", fontsize=6.5, color=ink)
            ax.set_xticks(range(len(scales)))
            ax.set_xticklabels([f"{result['ratios'][s]['heave']:.2g}" for s in scales],
                               fontsize=7)
            ax.set_yticks(range(len(schemes)))
            ax.set_yticklabels(schemes if k == 0 else [], fontsize=7)
            ax.set_title(f"{'A_inf on ' + v}, dt = T/{n}", fontsize=8)
            if i == len(variants) - 1:
                ax.set_xlabel("heave A_inf / M", fontsize=7)
            ax.set_facecolor("white")
    legend = {"stability": "green 'ok' = stable to the end; coloured 'div' = diverged, with "
                           "the time (s) of divergence",
              "vbm_error": "value in %; grey 'div' = diverged (no amplitude)",
              "mean_iterations": "grey 'div' = diverged; '-' = explicit scheme (1 pass)",
              "max_iterations": "grey 'div' = diverged; '-' = explicit scheme (1 pass)",
              "wall_time": "seconds per cell (2 processes in parallel); diverged cells stop "
                           "early"}[metric]
    fig.suptitle(f"{result['case']} ({result['structure']} structure), lambda/L = 1, "
                 f"{result['periods']} wave periods per cell: {title}\n{legend}", fontsize=8.5)
    if im is not None:
        cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.9, pad=0.02)
        cb.set_label(label, fontsize=8)
        cb.ax.tick_params(labelsize=7)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def _iterative(row) -> bool:
    sch = LAB_SCHEMES.get(row["scheme"])
    return sch.kind == "iterative" if sch is not None else row.get("mean_iterations", 1) > 1


def _cell_text(metric, r, z):
    """(text, background colour when the cell has no colour value)."""
    if r is None:
        return "", "white"
    div = r["status"] != "stable"
    if metric == "stability":
        if div:
            return f"div\n{r['t_diverged']:.0f} s" if math.isfinite(r["t_diverged"]) else \
                "fail", "#dddddd"
        return "ok", "#c8e6c9"
    if div and metric != "wall_time":
        return "div", "#dddddd"
    if metric in ("mean_iterations", "max_iterations") and not _iterative(r):
        return "-", "white"
    if not math.isfinite(z):
        return "", "white"
    if metric == "vbm_error":
        return f"{z:.2g}", "white"
    if metric == "mean_iterations":
        return f"{z:.1f}", "white"
    if metric == "max_iterations":
        return f"{z:.0f}", "white"
    return f"{z:.2g}", "white"


# --------------------------------------------------------------------------
# command line (registered from hydroelastic.cli)
# --------------------------------------------------------------------------
def _floats(text):
    return tuple(float(v) for v in text.split(","))


def _ints(text):
    return tuple(int(v) for v in text.split(","))


def cmd_coupling_study(args) -> int:
    """hydroelastic coupling-study: the grid, CSV, heat maps, verdict."""
    import sys
    t0 = time.perf_counter()
    bar = None
    try:
        from tqdm import tqdm
        bar = tqdm(total=1000, desc="coupling study", leave=False, file=sys.stderr,
                   bar_format="{l_bar}{bar}| {elapsed}<{remaining}")
        progress = lambda f: bar.update(int(1000 * f) - bar.n)
    except ImportError:            # pragma: no cover
        progress = None
    try:
        res = coupling_study(args.case, args.structure, args.out,
                             schemes=tuple(args.schemes.split(",")),
                             variants=tuple(args.variants.split(",")),
                             steps=_ints(args.steps), scales=_floats(args.scales),
                             ratio_by=args.ratio_by, periods=args.periods,
                             processes=args.processes, build_dir=args.build_dir,
                             thresholds=not args.no_thresholds, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    print(res["verdict"])
    print(f"\nwrote {args.out}/ ({', '.join(Path(f).name for f in res['files'])}) in "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


def cmd_coupling_run(args) -> int:
    """hydroelastic coupling-run: one cell of the laboratory."""
    from hydroelastic.case import resolve
    from .runs import prepare
    case = resolve(args.case)
    p = prepare(case, args.structure, args.build_dir)
    changes = {}
    for key in ("relaxation", "extrapolation", "omega0", "tolerance", "reuse",
                "max_iterations"):
        value = getattr(args, key)
        if value is not None:
            changes[key] = value
    sch = lab_scheme(args.scheme, **changes)
    omega = case.wave_frequency(1.0)
    ref = reference_vbm(case, args.structure, p["database"], omega, args.variant, args.scale,
                        args.ratio_by)
    r = run_cell(p["structure_fmu"], p["hydro_fmu"], case, variant=args.variant, scheme=sch,
                 steps_per_period=args.steps, scale=args.scale, ratio_by=args.ratio_by,
                 periods=args.periods, reference=ref, out_dir=args.out)
    ratios = mass_ratios(case, args.structure, p["database"], scale=args.scale,
                         ratio_by=args.ratio_by)
    rho = predicted_rho(case, args.structure, p["database"], args.variant, sch, r["dt"],
                        args.scale, args.ratio_by)
    print(f"{case.name} {args.structure}, A_inf on the {args.variant} side, scheme "
          f"{args.scheme} ({sch.kind}, {sch.extrapolation}"
          f"{', ' + sch.relaxation if sch.kind == 'iterative' else ''}), dt = T/{args.steps} = "
          f"{r['dt']:.4g} s, {args.ratio_by} scale {args.scale:g}")
    print(f"mass ratios A_inf/M: heave {ratios['heave']:.3g}, elastic_1 "
          f"{ratios['elastic_1']:.3g}, largest eigenvalue {ratios['max']:.3g}; linear "
          f"analysis: spectral radius {rho:.4f} ({'stable' if rho <= 1 + 1e-6 else 'unstable'})")
    if r["status"] == "stable":
        print(f"stable: midship VBM {r['vbm']:.5e} N m, FD {r['vbm_reference']:.5e}, error "
              f"{r['vbm_error']:+.2e}; iterations mean {r['mean_iterations']:.2f} max "
              f"{r['max_iterations']}; {r['wall_time']:.1f} s")
    else:
        print(f"{r['status']} at t = {r['t_diverged']:.4g} s ({r['failure']}); "
              f"{r['wall_time']:.1f} s")
    return 0


def register(sub) -> None:
    """Add ``coupling-study`` and ``coupling-run`` to the ``hydroelastic`` parser."""
    def common(s):
        s.add_argument("--case", default="paper_barge",
                       help="built-in case (paper_barge, issc_6750teu) or a case TOML file")
        s.add_argument("--structure", choices=["modal", "fem"], default="modal")
        s.add_argument("--ratio-by", choices=list(RATIO_BY), default="added-mass",
                       help="sweep the mass ratio with added_mass_scale (on the side that "
                            "carries A_inf) or with the structure's mass_scale")
        s.add_argument("--periods", type=int, default=PERIODS,
                       help="simulated wave periods per run (3 of them the ramp)")
        s.add_argument("--build-dir", default=None, help="FMU folder (default build/<case>)")

    s = sub.add_parser("coupling-study", help="coupling-scheme laboratory: scheme x variant x "
                                              "dt x mass ratio, heat maps, verdict")
    common(s)
    s.add_argument("--out", default="results/coupling-study")
    s.add_argument("--schemes", default=",".join(DEFAULT_SCHEMES),
                   help="comma list of: " + ", ".join(LAB_SCHEMES))
    s.add_argument("--variants", default=",".join(VARIANTS),
                   help="where A_inf and C sit: structure, hydro")
    s.add_argument("--steps", default=",".join(map(str, DEFAULT_STEPS)),
                   help="steps per wave period")
    s.add_argument("--scales", default=",".join(map(str, DEFAULT_SCALES)),
                   help="added-mass (or mass) scales")
    s.add_argument("--processes", type=int, default=2)
    s.add_argument("--no-thresholds", action="store_true",
                   help="skip the threshold bisections")
    s.set_defaults(func=cmd_coupling_study)

    s = sub.add_parser("coupling-run", help="one run of the coupling laboratory")
    common(s)
    s.add_argument("--variant", choices=list(VARIANTS), default="hydro",
                   help="A_inf and C on the structure or on the hydro side")
    s.add_argument("--scheme", choices=list(LAB_SCHEMES), default="iqn-ils")
    s.add_argument("--relaxation", choices=["constant", "aitken", "iqn-ils"], default=None)
    s.add_argument("--extrapolation", choices=["hold", "linear", "quadratic"], default=None)
    s.add_argument("--omega0", type=float, default=None)
    s.add_argument("--tolerance", type=float, default=None)
    s.add_argument("--reuse", type=int, default=None, help="IQN-ILS: past steps reused")
    s.add_argument("--max-iterations", type=int, default=None)
    s.add_argument("--steps", type=int, default=300, help="steps per wave period")
    s.add_argument("--scale", type=float, default=1.0)
    s.add_argument("--out", default=None, help="folder for the NetCDF/CSV time series")
    s.set_defaults(func=cmd_coupling_run)
