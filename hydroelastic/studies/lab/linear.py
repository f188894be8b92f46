r"""Linear stability analysis of the exact update the coupling master runs.

The structure's own stepping code (modal Duhamel or FE Newmark, from
:mod:`fmus.structure.models`), the Hydro FMU's instantaneous terms
``F = -A_inf a - C w`` (hydro-side variant; the radiation memory, a weak
dissipative term, is left out unless given) and the master's input rules
(scheme order, extrapolation weights, input modes, the structure's
``force_interpolation``; ``docs/conventions.md`` section 8, coupling and input
semantics) make one communication step a linear map of the state
(:func:`amplification_matrix`); its spectral radius decides stability.

* :func:`sdof_critical_ratio` is the same analysis for a single rigid dof
  (:class:`PointMass`), the classical added-mass result (Causin, Gerbeau &
  Nobile 2005; Foerster, Wall & Ramm 2007);
* :func:`predicted_rho` and :func:`predicted_threshold` apply it to the
  surrogate model of one study cell (the scaled structure model with A_inf
  and C on the side of the variant).

The derivation and the comparison with the co-simulations are in
``docs/coupling-lab.md``.
"""
from __future__ import annotations

import math

import numpy as np

from orchestrator.master import END_WEIGHTS, MEAN_WEIGHTS
from orchestrator.system import Scheme

from .ratios import _matrix
from .settings import DETECTABLE_GROWTH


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
    # One function on purpose (~100 lines of body): the closures hydro, struct, residual
    # and step share the state layout (slices, template, the used / used_v cells that
    # carry what the FMUs keep between steps) and mirror the master's update for every
    # scheme kind side by side; split up they would pass that layout around and hide
    # the one-to-one correspondence with orchestrator.master that makes the analysis exact.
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
