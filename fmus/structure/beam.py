"""Beam properties along the hull: m(x), EI(x), waterline breadth b(x), k_f = rho g b.

The structural model of docs/conventions.md section 3 (paper eq. 1):

    d2/dx2 (EI w'') + m(x) d2w/dt2 + k_f(x) w = f(x, t),   k_f = rho g b(x).

A :class:`Beam` is built from a case (:func:`beam_from_case`) or directly,
and supplies a composite Gauss-Legendre quadrature that respects the
breakpoints of tabulated distributions, used for every generalised matrix.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class Table:
    """A distribution along the hull: values at stations ``x`` (m).

    ``kind = "linear"`` interpolates linearly between the points;
    ``kind = "step"`` holds ``value[i]`` on ``[x[i], x[i+1])`` (len(value) =
    len(x) - 1), as a segmented model's mass table does.
    """

    x: tuple
    value: tuple
    kind: str = "linear"

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        xs, vs = np.asarray(self.x), np.asarray(self.value)
        if self.kind == "linear":
            return np.interp(x, xs, vs)
        idx = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(vs) - 1)
        return vs[idx]

    @property
    def breakpoints(self):
        return np.asarray(self.x, dtype=float)


def _as_function(value, name):
    if callable(value):
        return value
    v = float(value)
    return lambda x: np.full_like(np.asarray(x, dtype=float), v)


@dataclass
class Beam:
    """A free-free Euler-Bernoulli beam on an elastic (hydrostatic) foundation.

    Parameters
    ----------
    x_aft, x_fore : float
        Ends of the beam (m).
    mass : float or callable
        Mass per unit length m(x) (kg/m).
    bending_stiffness : float or callable
        EI(x) (N m2).
    breadth : float or callable
        Waterline breadth b(x) (m), giving k_f = rho g b.
    rho, g : float
        Water density (kg/m3) and gravity (m/s2).
    breakpoints : sequence of float
        x where a distribution has a kink or a jump (quadrature splits there).
    """

    x_aft: float
    x_fore: float
    mass: object
    bending_stiffness: object
    breadth: object
    rho: float = 1025.0
    g: float = 9.81
    breakpoints: tuple = ()
    uniform: bool = False
    mass_scale: float = 1.0
    stiffness_scale: float = 1.0
    _quad: tuple = field(default=None, repr=False)

    def __post_init__(self):
        for name, val in (("x_aft", self.x_aft), ("x_fore", self.x_fore)):
            if not math.isfinite(val):
                raise ValueError(f"{name} = {val} must be finite")
        if not self.x_fore > self.x_aft:
            raise ValueError(f"beam length L = x_fore - x_aft = {self.x_fore - self.x_aft} m "
                             f"must be > 0")
        if not (self.mass_scale >= 0 and math.isfinite(self.mass_scale)):
            raise ValueError(f"mass_scale = {self.mass_scale} must be >= 0 (negative mass)")
        if not (self.stiffness_scale > 0 and math.isfinite(self.stiffness_scale)):
            raise ValueError(f"stiffness_scale = {self.stiffness_scale} must be > 0 (EI <= 0)")
        self._m = _as_function(self.mass, "mass")
        self._ei = _as_function(self.bending_stiffness, "EI")
        self._b = _as_function(self.breadth, "breadth")
        xq, _ = self.quadrature()
        for name, f, strict in (("mass per length m(x)", self.m, False),
                                ("bending stiffness EI(x)", self.EI, True),
                                ("waterline breadth b(x)", self.b, False)):
            v = f(xq)
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} is not finite somewhere on the beam")
            bad = v <= 0 if strict else v < 0
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ValueError(f"{name} = {v[i]:.6g} at x = {xq[i]:.6g} m; it must be "
                                 f"{'> 0' if strict else '>= 0'}")

    # --- distributions -------------------------------------------------------
    @property
    def length(self) -> float:
        return self.x_fore - self.x_aft

    def m(self, x):
        return self.mass_scale * self._m(x)

    def EI(self, x):
        return self.stiffness_scale * self._ei(x)

    def b(self, x):
        return self._b(x)

    def k_f(self, x):
        return self.rho * self.g * self._b(x)

    def quadrature(self, n_intervals: int = 400, order: int = 8):
        """Composite Gauss-Legendre nodes and weights on [x_aft, x_fore]."""
        if self._quad is not None and self._quad[0] == (n_intervals, order):
            return self._quad[1], self._quad[2]
        edges = np.linspace(self.x_aft, self.x_fore, n_intervals + 1)
        extra = [b for b in self.breakpoints if self.x_aft < b < self.x_fore]
        edges = np.unique(np.concatenate([edges, extra]))
        gx, gw = np.polynomial.legendre.leggauss(order)
        mid = 0.5 * (edges[1:] + edges[:-1])
        half = 0.5 * np.diff(edges)
        x = (mid[:, None] + half[:, None] * gx[None, :]).ravel()
        w = (half[:, None] * gw[None, :]).ravel()
        self._quad = ((n_intervals, order), x, w)
        return x, w

    def total_mass(self) -> float:
        x, w = self.quadrature()
        return float(np.sum(w * self.m(x)))

    def x_g(self) -> float:
        """Longitudinal centre of gravity (m)."""
        x, w = self.quadrature()
        mw = w * self.m(x)
        return float(np.sum(mw * x) / np.sum(mw))

    def with_scales(self, mass_scale: float = 1.0, stiffness_scale: float = 1.0) -> "Beam":
        return Beam(self.x_aft, self.x_fore, self.mass, self.bending_stiffness, self.breadth,
                    self.rho, self.g, self.breakpoints, self.uniform,
                    mass_scale, stiffness_scale)

    def uniform_values(self):
        """(m, EI) if the beam is uniform, else None."""
        if not self.uniform:
            return None
        x = np.array([0.5 * (self.x_aft + self.x_fore)])
        return float(self.m(x)[0]), float(self.EI(x)[0])

    # --- generalised matrices ------------------------------------------------
    def generalised_matrices(self, modes):
        """Generalised mass, stiffness and hydrostatic matrices of a mode set.

        M_mn = int m W_m W_n dx, K_mn = int EI W_m'' W_n'' dx,
        C_mn = int k_f W_m W_n dx (docs/conventions.md section 3).
        """
        x, w = self.quadrature()
        W = modes(x)
        W2 = modes(x, 2)
        M = (W * (w * self.m(x))) @ W.T
        K = (W2 * (w * self.EI(x))) @ W2.T
        C = (W * (w * self.k_f(x))) @ W.T
        return M, K, C


def _dist_to_json(value, beam, name):
    if isinstance(value, Table):
        return dict(x=list(value.x), value=list(value.value), kind=value.kind)
    if callable(value):   # e.g. a mesh-derived breadth: sample it finely
        x = np.linspace(beam.x_aft, beam.x_fore, 1201)
        return dict(x=x.tolist(), value=np.asarray(value(x), float).tolist(), kind="linear")
    return float(value)


def beam_to_dict(beam: Beam) -> dict:
    """A JSON-able description of a beam (what the FMUs carry in their resources)."""
    return dict(x_aft=beam.x_aft, x_fore=beam.x_fore,
                mass=_dist_to_json(beam.mass, beam, "mass"),
                bending_stiffness=_dist_to_json(beam.bending_stiffness, beam, "EI"),
                breadth=_dist_to_json(beam.breadth, beam, "breadth"),
                rho=beam.rho, g=beam.g, breakpoints=list(beam.breakpoints),
                uniform=beam.uniform)


def beam_from_dict(d: dict, mass_scale: float = 1.0, stiffness_scale: float = 1.0) -> Beam:
    conv = lambda v: Table(tuple(v["x"]), tuple(v["value"]), v["kind"]) if isinstance(v, dict) else v
    return Beam(d["x_aft"], d["x_fore"], conv(d["mass"]), conv(d["bending_stiffness"]),
                conv(d["breadth"]), d["rho"], d["g"], tuple(d["breakpoints"]), d["uniform"],
                mass_scale, stiffness_scale)
