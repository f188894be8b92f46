"""Interface bases: the vertical displacement fields phi_i(x) shared by structure and hydro.

docs/conventions.md section 4: the structure and the hydrodynamics exchange generalised
velocities v_i and forces F_i on a set of n fields phi_i(x):

- ``modal``: rigid heave (1), rigid pitch (x - x_G) and the elastic dry modes
  of the case's beam (analytic for a uniform beam, from the FE eigenproblem
  otherwise). F_i = int f phi_i dx is a generalised force.
- ``stations``: linear hat functions on the FE nodes; F_i = int f hat_i dx is
  the consistent nodal force and v_i the vertical velocity of node i.

A basis is what a hydrodynamic database is computed for and what a
structure FMU must match; ``signature()`` identifies it.
"""
from __future__ import annotations

import hashlib
import json

import numpy as np

KINDS = ("modal", "stations")


class InterfaceBasis:
    """A set of vertical displacement fields along the hull.

    Parameters
    ----------
    kind : {"modal", "stations"}
    x_aft, x_fore : float
        Beam extent (m).
    modes : callable, optional
        For ``modal``: ``modes(x, deriv=0) -> (n, len(x))``.
    x_nodes : array, optional
        For ``stations``: node positions (m), strictly increasing, spanning the beam.
    names : list of str
    """

    def __init__(self, kind, x_aft, x_fore, modes=None, x_nodes=None, names=None,
                 description=None):
        if kind not in KINDS:
            raise ValueError(f"basis = {kind!r}; allowed: {', '.join(KINDS)}")
        self.kind = kind
        self.x_aft, self.x_fore = float(x_aft), float(x_fore)
        self.modes = modes
        self.x_nodes = None if x_nodes is None else np.asarray(x_nodes, dtype=float)
        if kind == "stations":
            if self.x_nodes is None or len(self.x_nodes) < 2:
                raise ValueError("a stations basis needs at least 2 nodes")
            if np.any(np.diff(self.x_nodes) <= 0):
                raise ValueError("stations basis: node x must be strictly increasing")
            self.names = names or [f"node_{i + 1}" for i in range(len(self.x_nodes))]
        else:
            if modes is None:
                raise ValueError("a modal basis needs its mode shapes")
            self.names = list(names or modes.names)
        self.description = description or {}

    @property
    def n_dof(self) -> int:
        return len(self.names)

    def __call__(self, x, deriv: int = 0) -> np.ndarray:
        """Displacement fields (or their x-derivatives) at x, shape (n_dof, len(x))."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if self.kind == "modal":
            return self.modes(x, deriv)
        return hat_functions(self.x_nodes, x, deriv)

    def signature(self) -> str:
        """A short hash of the fields sampled on a fine grid (matches across processes)."""
        x = np.linspace(self.x_aft, self.x_fore, 257)
        vals = np.round(self(x), 9)
        h = hashlib.sha256(json.dumps([self.kind, self.names]).encode())
        h.update(np.ascontiguousarray(vals).tobytes())
        return h.hexdigest()[:16]


def hat_functions(x_nodes, x, deriv: int = 0) -> np.ndarray:
    """Linear hat functions on ``x_nodes`` evaluated at x, shape (n_nodes, len(x))."""
    xn = np.asarray(x_nodes, dtype=float)
    x = np.clip(np.atleast_1d(np.asarray(x, dtype=float)), xn[0], xn[-1])
    n = len(xn)
    out = np.zeros((n, x.size))
    e = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, n - 2)
    h = xn[e + 1] - xn[e]
    t = (x - xn[e]) / h
    cols = np.arange(x.size)
    if deriv == 0:
        out[e, cols] = 1 - t
        out[e + 1, cols] += t
    elif deriv == 1:
        out[e, cols] = -1 / h
        out[e + 1, cols] += 1 / h
    return out


def dof_units(kind: str, n_dof: int) -> tuple[list, list]:
    """Units of the interface dofs of a basis and of their generalised forces.

    ``modal``: heave (m, N), pitch (rad, N.m), then the elastic modes (m, N:
    unit-amplitude mode shapes); ``stations``: nodal deflections (m, N).
    """
    if kind not in KINDS:
        raise ValueError(f"basis = {kind!r}; allowed: {', '.join(KINDS)}")
    if kind == "modal":
        return (["m", "rad"] + ["m"] * (n_dof - 2), ["N", "N.m"] + ["N"] * (n_dof - 2))
    return ["m"] * n_dof, ["N"] * n_dof
