"""The common part of the structural models behind the structure FMUs.

Both models (:mod:`.models`, modal; :mod:`.fe_model`, finite elements) solve, in
their own coordinates,

    (M + A_inf) q'' + C_s q' + (K + C_h) q = T^T F(t)

with the optional infinite-frequency added mass A_inf and hydrostatic
restoring C_h on the structure side (docs/conventions.md section 4), and exchange
v = T q', F with the hydrodynamics through an interface basis (T maps internal
coordinates to interface dofs).  A model steps by ``step`` (checked) or ``advance``
(unchecked), and computes all its outputs v, w, a, M, V, q into one array ``y``
(``update_outputs``; ``views`` names its slices), which the FMU adapters publish as
their output variables without copying.

Frequency responses use exp(-i omega t) like Capytaine: v = -i omega w.
"""
from __future__ import annotations

import math

import numpy as np


def free_body_quadrature(beam, x_s: float, n_intervals: int = 400, order: int = 8):
    """Gauss-Legendre nodes and weights on [x_aft, x_s]: the beam's quadrature intervals
    (and breakpoints) aft of x_s, the last one cut at x_s."""
    edges = np.unique(np.concatenate(
        [np.linspace(beam.x_aft, beam.x_fore, n_intervals + 1),
         [b for b in beam.breakpoints if beam.x_aft < b < beam.x_fore]]))
    edges = np.concatenate([edges[edges < x_s], [x_s]])
    if edges.size < 2:
        return np.zeros(0), np.zeros(0)
    gx, gw = np.polynomial.legendre.leggauss(order)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    return (mid[:, None] + half[:, None] * gx).ravel(), (half[:, None] * gw).ravel()


def rigid_like(psi, R_weighted_fraction, n_rigid=2):
    """Indices of the n_rigid wet modes with the largest rigid-body share."""
    order = np.argsort(-R_weighted_fraction)
    return np.sort(order[:n_rigid])


class StructureModel:
    """Common interface of the structural models (see module docstring)."""

    kind = "structure"

    def _check_sections(self, x_sections):
        xs = np.atleast_1d(np.asarray(x_sections, dtype=float))
        for j, x in enumerate(xs):
            if not np.isfinite(x) or not (self.beam.x_aft <= x <= self.beam.x_fore):
                raise ValueError(f"x_section[{j + 1}] = {x} m lies outside the hull "
                                 f"[{self.beam.x_aft}, {self.beam.x_fore}] m")
        return xs

    def _check_matrix(self, A, name):
        if A is None:
            return np.zeros((self.n_dof, self.n_dof))
        A = np.asarray(A, dtype=float)
        if A.shape != (self.n_dof, self.n_dof):
            raise ValueError(f"{name} has shape {A.shape}; the {self.basis.kind} interface "
                             f"basis of this structure has {self.n_dof} dofs")
        if not np.all(np.isfinite(A)):
            raise ValueError(f"{name} holds NaN or inf")
        return A

    @property
    def n_dof(self) -> int:
        return self.basis.n_dof

    def set_weight_in_force(self, on: bool) -> None:
        """Tell the model that its interface load F holds its own weight W_i = -g int m
        phi_i dx (the Hydro FMU's nonlinear hydrostatics carry it, docs/nonlinear-loads.md).

        The motion does not change (the equation sees T' F either way); the section loads
        then put the weight where the mass is: the reconstruction of the interface load
        (:meth:`set_sections`: ``MF``, ``VF``) would spread W like a fluid load, so its
        part is replaced by the exact -g int_{x_aft}^{x_s} m (x_s - x) dx (M) and
        -g int m dx (V), a constant ``weight_offset`` of the outputs M and V."""
        self.weight_in_force = bool(on)
        self._ops = None
        self.weight_offset = None
        ops = self.load_operators()
        if not on or ops is None:
            return
        beam = self.beam
        xq, wq = beam.quadrature()
        W = -beam.g * self.basis(xq) @ (wq * beam.m(xq))
        M_exact, V_exact = np.zeros(self.x_sections.size), np.zeros(self.x_sections.size)
        for s, x_s in enumerate(self.x_sections):
            x, w = free_body_quadrature(beam, x_s)
            M_exact[s] = -beam.g * np.sum(w * (x_s - x) * beam.m(x))
            V_exact[s] = -beam.g * np.sum(w * beam.m(x))
        MF, VF = ops
        self.weight_offset = (M_exact - MF @ W, V_exact - VF @ W)

    def _output_buffer(self, sizes):
        """``y``: all outputs in one array, and ``views``: name -> its slice of y."""
        self.y = np.zeros(sum(n for _, n in sizes))
        self.views, start = {}, 0
        for name, n in sizes:
            self.views[name] = self.y[start:start + n]
            start += n

    def outputs(self) -> dict:
        """v, w, a, M, V, q now (views of one new array; :meth:`update_outputs` computes
        them into the model's own ``y``)."""
        self._fused()
        y = self.update_outputs().copy()
        out, start = {}, 0
        for name, view in self.views.items():
            out[name] = y[start:start + view.size]
            start += view.size
        return out

    # --- time domain ---------------------------------------------------------
    def check_force(self, F):
        if not (type(F) is np.ndarray and F.dtype == np.float64):
            F = np.asarray(F, dtype=float)
        if F.ndim != 1 or F.shape[0] != self.n_dof:
            raise ValueError(f"force vector has shape {F.shape}, expected ({self.n_dof},)")
        # one sum: non-finite if an entry is (the entries are looked at only then)
        if not math.isfinite(np.add.reduce(F)) and not np.all(np.isfinite(F)):
            i = int(np.argmax(~np.isfinite(F)))
            raise ValueError(f"input F[{i + 1}] = {F[i]} is not finite")
        return F

    def frequency_response(self, omega, F_hat, added_mass=None, damping=None):
        """Steady harmonic response to interface forces F_hat e^{-i omega t}.

        Parameters
        ----------
        omega : float
            rad/s.
        F_hat : (n_dof,) complex
            Interface force amplitudes (e.g. wave excitation A X).
        added_mass, damping : (n_dof, n_dof), optional
            Extra frequency-dependent interface matrices (e.g. A(omega) - A_inf
            when A_inf is on the structure side, and B(omega)); their force
            -A a - B v is part of the interface load for the section loads.

        Returns
        -------
        dict with complex amplitudes: q (internal), v, w, a (interface), M, V.
        """
        T = self.T
        A = np.zeros((self.n_dof,) * 2) if added_mass is None else np.asarray(added_mass)
        B = np.zeros((self.n_dof,) * 2) if damping is None else np.asarray(damping)
        Z = (-omega**2 * (self.M_total + T.T @ A @ T) - 1j * omega * (self.C + T.T @ B @ T)
             + self.K_total)
        q = np.linalg.solve(Z, T.T @ np.asarray(F_hat, dtype=complex))
        qd, qdd = -1j * omega * q, -omega**2 * q
        w, v, a = T @ q, T @ qd, T @ qdd
        F_tot = np.asarray(F_hat, dtype=complex) - A @ a - B @ v
        M, V = self.section_loads(q, qd, qdd, F_tot)
        return dict(q=q, v=v, w=w, a=a, M=M, V=V)

    def balance_force(self) -> np.ndarray:
        """The interface load that holds the present displacement q in static balance,
        T' F = (K + C_h) q (least squares where the interface dofs cannot load every
        internal coordinate; the FE model first condenses its rotations, which no
        interface load acts on, :meth:`~.fe_model.FEStructure.balance_force`)."""
        q = self.state_vectors()[0]
        return np.linalg.lstsq(self.T.T, self.K_total @ q, rcond=None)[0]

    def static_response(self, F):
        """Static deflection under interface forces (needs hydrostatics on the structure);
        with :meth:`set_weight_in_force` F holds the weight, placed where the mass is."""
        q = np.linalg.solve(self.K_total, self.T.T @ np.asarray(F, dtype=float))
        z = np.zeros_like(q)
        M, V = self.section_loads(q, z, z, np.asarray(F, dtype=float))
        if self.weight_offset is not None:
            M, V = M + self.weight_offset[0], V + self.weight_offset[1]
        return dict(q=q, w=self.T @ q, M=M, V=V)
