"""Structural models behind the structure FMUs: modal ("IRF") and finite-element ("TD").

The equation both solve and their common interface: :mod:`.base`.

- :class:`ModalStructure`: q = dry modal amplitudes (heave, pitch, elastic).
  The coupled system is diagonalised once ("wet modes", docs/conventions.md section 3) and
  every wet mode is stepped with the exact Duhamel recurrence (paper eq. 7).
  Elastic wet modes carry the modal damping ratio, rigid-like ones none.
  Section loads by force summation (the default, :func:`free_body_operators`): the
  free body aft of the section in equilibrium under the interface loads, the inertia
  and the restoring, integrated from the aft end; or by the mode-displacement
  (deformation) method M = EI w'', V = (EI w'')', which converges slowly on a
  non-uniform beam (docs/structure.md, "Section loads").
- :class:`~fmus.structure.fe_model.FEStructure` (:mod:`.fe_model`): q = Hermite nodal
  dofs, Newmark stepping (eqs. 12-14), Rayleigh-type damping.
- :func:`build_structure`: either, on a beam.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .base import StructureModel, free_body_quadrature, rigid_like
from .basis import InterfaceBasis
from .beam import Beam
from .fe_model import FEStructure
from .fem import FEModes
from .modes import AnalyticModes
from .steppers import DuhamelStepper

#: the modal model's section-load recoveries; the first is the default
SECTION_LOADS = ("force-summation", "mode-displacement")


class ModalStructure(StructureModel):
    """Modal superposition with exact per-wet-mode Duhamel stepping.

    Parameters
    ----------
    beam : Beam
    modes : callable
        Mode set (rigid + elastic), e.g. :class:`~fmus.structure.modes.AnalyticModes`.
    basis : InterfaceBasis
        ``modal`` (v = q') or ``stations`` (v_i = w'(x_i)).
    x_sections : array
        Output sections (m).
    damping_ratio : float
        Modal ratio of the elastic wet modes.
    added_mass_inf : (n_dof, n_dof), optional
        A_inf in the interface basis, put on the structure side.
    hydrostatics : bool
        Put C_h = int k_f W W dx on the structure side.
    section_loads : {"force-summation", "mode-displacement"}
        How M(x) and V(x) are recovered (module docstring; :data:`SECTION_LOADS`).
    weight_in_force : bool
        F holds the structure's weight (:meth:`~.base.StructureModel.set_weight_in_force`).
    """

    kind = "modal"

    def __init__(self, beam: Beam, modes, basis: InterfaceBasis, x_sections,
                 damping_ratio=0.01, added_mass_inf=None, hydrostatics=True,
                 section_loads="force-summation", weight_in_force=False):
        if not (0 <= damping_ratio < 1):
            raise ValueError(f"damping_ratio = {damping_ratio} must be in [0, 1)")
        if section_loads not in SECTION_LOADS:
            raise ValueError(f"section_loads = {section_loads!r}; allowed: "
                             f"{', '.join(map(repr, SECTION_LOADS))}")
        self.section_method = section_loads
        self.weight_in_force = bool(weight_in_force)
        self.beam, self.modes, self.basis = beam, modes, basis
        self.damping_ratio = float(damping_ratio)
        self.hydrostatics = bool(hydrostatics)
        n = modes.n_modes
        if basis.kind == "modal":
            if basis.n_dof != n:
                raise ValueError(f"modal interface basis has {basis.n_dof} dofs, the structure "
                                 f"{n} modes")
            self.T = np.eye(n)
        else:
            self.T = modes(basis.x_nodes).T            # v_i = sum_k W_k(x_i) q_k'
        self.added_mass_inf = self._check_matrix(added_mass_inf, "added_mass_inf")
        self.M_struct, self.K_struct, self.C_hydrostatic = beam.generalised_matrices(modes)
        self.M_total = self.M_struct + self.T.T @ self.added_mass_inf @ self.T
        self.K_total = self.K_struct + (self.C_hydrostatic if self.hydrostatics else 0.0)
        lam, psi = sla.eigh(self.K_total, self.M_total)
        self.wet_omega = np.sqrt(np.maximum(lam, 0.0))
        rigid_share = np.einsum("ij,ij->j", psi[:2], (self.M_total @ psi)[:2])
        rigid = rigid_like(psi, np.abs(rigid_share))
        self.wet_zeta = np.full(n, self.damping_ratio)
        self.wet_zeta[rigid] = 0.0
        self.wet_rigid = rigid
        self.psi = psi
        MP = self.M_total @ psi
        self.C = MP @ np.diag(2 * self.wet_zeta * self.wet_omega) @ MP.T
        self.stepper = DuhamelStepper(self.wet_omega, self.wet_zeta)
        self._ops = None
        self._F = np.zeros(self.n_dof)             # the interface load now acting
        self.set_sections(x_sections)
        self._slots = self.stepper.load_slots()    # where the step's loads p_n, p_n+1 go
        self._p = self._slots[1]                   # the load now acting (p_n+1 of a step)

    def set_sections(self, x_sections):
        """The section-load operators of the output sections.

        Force summation: M = MF F_all + Mq q + Ma q'' (V alike), F_all = F - A_inf T q''
        (:func:`free_body_operators`).  Mode displacement: M = EI W'' q,
        V = (EI W'')' q (``MF`` and ``Ma`` zero)."""
        xs = self._check_sections(x_sections)
        self.x_sections = xs
        n, ns = self.modes.n_modes, xs.size
        if self.section_method == "force-summation":
            ops = free_body_operators(self.beam, self.modes, self.basis, xs,
                                      self.hydrostatics)
        else:
            d = 1e-6 * self.beam.length
            ei = self.beam.EI(xs)
            dei = (self.beam.EI(np.minimum(xs + d, self.beam.x_fore))
                   - self.beam.EI(np.maximum(xs - d, self.beam.x_aft))) / (2 * d)
            W2, W3 = self.modes(xs, 2).T, self.modes(xs, 3).T
            zero_F, zero_q = np.zeros((ns, self.n_dof)), np.zeros((ns, n))
            ops = dict(MF=zero_F, VF=zero_F, Mq=ei[:, None] * W2,
                       Vq=ei[:, None] * W3 + dei[:, None] * W2, Ma=zero_q, Va=zero_q)
        self._loads = ops
        self.set_weight_in_force(self.weight_in_force)

    def load_operators(self):
        """(MF, VF): the section loads per unit interface load; None for the
        mode-displacement method (EI w'' sees the weight through the deflection only)."""
        if self.section_method != "force-summation":
            return None
        return self._loads["MF"], self._loads["VF"]

    def _fused(self):
        """The step's and the outputs' operators, built once (and after set_sections).

        ``PT`` (n_modes, n_dof) maps interface forces to wet-mode loads; ``O`` maps the
        stepper's [eta, eta', p_n, p_n+1] to all outputs [v, w, a, M, V, q] in one product,
        ``OF`` (or None) adds the part of the section loads that needs the interface load F
        itself: in the modal basis F = psi^-T p_n+1 is folded into ``O``; the stations
        basis has more dofs than modes, and the part of F the modes do not see still loads
        the girder."""
        if self._ops is None:
            n, d, ns = self.psi.shape[0], self.n_dof, self.x_sections.size
            psi, Tpsi = self.psi, self.T @ self.psi
            st = self.stepper
            L = self._loads
            # eta'' = -stiff eta - damp eta' + p_n+1: the acceleration's operator on x
            acc = np.zeros((n, 4 * n))
            acc[:, 0:n] = np.diag(-st._stiff)
            acc[:, n:2 * n] = np.diag(-st._damp)
            acc[:, 3 * n:] = np.eye(n)
            O = np.zeros((3 * d + 2 * ns + n, 4 * n))
            O[0:d, n:2 * n] = Tpsi                                   # v = T psi eta'
            O[d:2 * d, 0:n] = Tpsi                                   # w = T psi eta
            O[2 * d:3 * d] = Tpsi @ acc                              # a = T psi eta''
            OF = np.zeros((O.shape[0], d))
            Ainf_T = self.added_mass_inf @ self.T                    # F_all = F - Ainf_T q''
            for r, k in enumerate(("M", "V")):
                sec = slice(3 * d + r * ns, 3 * d + (r + 1) * ns)
                O[sec, 0:n] = L[k + "q"] @ psi
                O[sec] += (L[k + "a"] - L[k + "F"] @ Ainf_T) @ psi @ acc
                OF[sec] = L[k + "F"]
            O[3 * d + 2 * ns:, 0:n] = psi                            # q
            if self.basis.kind == "modal":                           # F = psi^-T p_n+1
                O[:, 3 * n:] += np.linalg.solve(psi, OF.T).T
                OF = None
            elif not np.any(OF):
                OF = None
            cuts = np.cumsum([0, d, d, d, ns, ns, n])
            names = ("v", "w", "a", "M", "V", "q")
            const = None
            if self.weight_offset is not None:
                const = np.zeros(O.shape[0])
                const[3 * d:3 * d + ns], const[3 * d + ns:3 * d + 2 * ns] = self.weight_offset
            self._ops = (np.ascontiguousarray(psi.T @ self.T.T), O,
                         [(k, slice(cuts[i], cuts[i + 1])) for i, k in enumerate(names)],
                         OF, np.zeros(O.shape[0]), const)
            self._output_buffer([(k, cuts[i + 1] - cuts[i]) for i, k in enumerate(names)])
        return self._ops

    def section_loads(self, q, qd=None, qdd=None, F_total=None):
        """M and V at the output sections from the dry-mode amplitudes q, their
        acceleration qdd and the interface load ``F_total`` acting on the structure (not
        counting A_inf and C_h when those are on the structure side); the
        mode-displacement method needs q only."""
        L = self._loads
        M, V = L["Mq"] @ q, L["Vq"] @ q
        if self.section_method == "force-summation":
            F_all = np.asarray(F_total) - self.added_mass_inf @ (self.T @ qdd)
            M = M + L["MF"] @ F_all + L["Ma"] @ qdd
            V = V + L["VF"] @ F_all + L["Va"] @ qdd
        return M, V

    @property
    def dry_elastic_frequencies(self):
        lam = np.diag(self.K_struct)[2:] / np.diag(self.M_struct)[2:]
        return np.sqrt(lam)

    # --- stepping ------------------------------------------------------------
    def reset(self):
        self.stepper.eta[:] = 0.0
        self.stepper.eta_dot[:] = 0.0
        self._p[:] = 0.0
        self._F[:] = 0.0

    def step(self, F, h, F_end=None):
        """Advance h; F held over the step (or ramped to F_end)."""
        F = self.check_force(F)
        self.advance(F, h, None if F_end is None else self.check_force(F_end))

    def advance(self, F, h, F_end=None):
        """:meth:`step` without the input checks (F, F_end: float (n_dof,) arrays)."""
        PT = self._fused()[0]
        p0, p1 = self._slots
        np.dot(PT, F, out=p0)
        if F_end is None:
            p1[:] = p0
            self._F[:] = F
        else:
            np.dot(PT, F_end, out=p1)
            self._F[:] = F_end
        self.stepper.advance(h)

    def set_force(self, F):
        """Load now acting (for the acceleration output before a step)."""
        F = self.check_force(F)
        np.dot(self._fused()[0], F, out=self._p)
        self._F[:] = F

    def state_vectors(self):
        s = self.stepper
        q = self.psi @ s.eta
        qd = self.psi @ s.eta_dot
        qdd = self.psi @ s.acceleration(self._p)
        return q, qd, qdd

    def set_initial(self, q0, qd0=None):
        """Start from internal displacement q0 (and velocity qd0)."""
        PM = self.psi.T @ self.M_total
        self.stepper.eta = PM @ np.asarray(q0, dtype=float)
        self.stepper.eta_dot = PM @ (np.zeros_like(q0) if qd0 is None else np.asarray(qd0))

    def rigid_motion(self, q):
        """(heave at x_G, pitch) from internal coordinates."""
        return q[:2]

    def set_initial_modal(self, q0, qd0=None):
        q = np.zeros(self.modes.n_modes)
        q[: len(q0)] = q0
        qd = None
        if qd0 is not None:
            qd = np.zeros_like(q)
            qd[: len(qd0)] = qd0
        self.set_initial(q, qd)

    def update_outputs(self) -> np.ndarray:
        """v, w, a, M, V, q now into ``y`` (``views``): one product of the fused operator
        on the state and load."""
        _, O, _, OF, work, const = self._fused()
        np.dot(O, self.stepper._x, out=self.y)
        if OF is not None:
            self.y += np.dot(OF, self._F, out=work)
        if const is not None:
            self.y += const
        return self.y

    def get_state(self):
        return (self.stepper.get_state(), self._p.copy(), self._F.copy())

    def set_state(self, state):
        self.stepper.set_state(state[0])
        self._p[:] = state[1]
        self._F[:] = state[2]


def build_structure(beam, kind: str, *, basis: str = "modal", n_elastic_modes: int = 6,
                    n_elements: int = 40, x_sections=(), damping_ratio=0.01,
                    added_mass_inf=None, hydrostatics=True, newmark_alpha=0.25,
                    newmark_delta=0.5, reference_beam=None,
                    section_loads="force-summation", weight_in_force=False):
    """Build a modal or FE structure on a beam.

    ``reference_beam`` (the unscaled beam) fixes the mode shapes of a
    non-uniform beam, so that runtime mass/stiffness scales do not change the
    interface basis a hydrodynamic database was computed for.  ``section_loads``:
    the modal model's recovery (:data:`SECTION_LOADS`; the FE model sums forces);
    ``weight_in_force``: F holds the structure's weight (nonlinear hydrostatics).
    """
    if kind == "fem":
        if basis != "stations":
            raise ValueError(f"the FE structure has a stations interface basis, not {basis!r}")
        if section_loads != "force-summation":
            raise ValueError(f"section_loads = {section_loads!r}: the FE structure recovers "
                             f"its section loads by force summation only")
        return FEStructure(beam, n_elements, x_sections, damping_ratio, added_mass_inf,
                           hydrostatics, newmark_alpha, newmark_delta, n_elastic_modes,
                           weight_in_force)
    if kind != "modal":
        raise ValueError(f"structure = {kind!r}; allowed: 'modal', 'fem'")
    if int(n_elastic_modes) != n_elastic_modes or n_elastic_modes < 1:
        raise ValueError(f"n_elastic_modes = {n_elastic_modes} must be an integer >= 1")
    ref = reference_beam or beam
    if ref.uniform:
        modes = AnalyticModes(ref.length, n_elastic_modes, ref.x_aft, ref.x_g())
    else:
        modes = FEModes.dry(ref, n_elastic_modes, max(n_elements, 80))
    if basis == "modal":
        b = InterfaceBasis("modal", beam.x_aft, beam.x_fore, modes=modes)
    elif basis == "stations":
        b = InterfaceBasis("stations", beam.x_aft, beam.x_fore,
                           x_nodes=np.linspace(beam.x_aft, beam.x_fore, n_elements + 1))
    else:
        raise ValueError(f"basis = {basis!r}; allowed: 'modal', 'stations'")
    return ModalStructure(beam, modes, b, x_sections, damping_ratio, added_mass_inf,
                          hydrostatics, section_loads, weight_in_force)


def free_body_operators(beam: Beam, modes, basis: InterfaceBasis, x_sections,
                        hydrostatics=True, n_intervals=400) -> dict:
    """Force-summation operators of the modal model (docs/structure.md, "Section loads").

    The free body aft of a section x_s is in equilibrium (docs/conventions.md section 3):

        V(x_s) = int_{x_aft}^{x_s} q dx,   M(x_s) = int_{x_aft}^{x_s} (x_s - x) q dx,
        q = f - m w_tt - k_f w,    w = sum_k W_k(x) q_k,

    (k_f only with the hydrostatics on the structure side; the modal damping is internal,
    like EI).  The interface load f is known by its generalised forces F_i = int f phi_i
    dx only; it is taken as the field f = rho(x) sum_j c_j phi_j(x) whose generalised
    forces are F: c = G^-1 F, G_ij = int rho phi_i phi_j dx, with the weight rho of
    :func:`load_weight`.  Inertia and restoring are integrated with the beam's own m(x),
    k_f(x) and the mode shapes, so a mass table with jumps loads the girder where its
    mass is.

    Returns
    -------
    dict of (n_sections, .) matrices: ``MF``, ``VF`` on the interface load F_all; ``Mq``,
    ``Vq`` on the dry-mode amplitudes q; ``Ma``, ``Va`` on their accelerations.
    """
    xs = np.asarray(x_sections, dtype=float)
    xq, wq = beam.quadrature(n_intervals)
    Phi = basis(xq)
    weight = load_weight(beam, basis)
    G = (Phi * (wq * weight(xq))) @ Phi.T           # int phi_i rho phi_j dx
    ns, nd, n = xs.size, basis.n_dof, modes.n_modes
    out = {k: np.zeros((ns, nd if k[1] == "F" else n))
           for k in ("MF", "VF", "Mq", "Vq", "Ma", "Va")}
    for s, x_s in enumerate(xs):
        x, w = free_body_quadrature(beam, x_s, n_intervals)
        if x.size == 0:
            continue
        arm = (x_s - x) * w
        Rx = np.linalg.solve(G, basis(x) * weight(x)).T      # f(x) = Rx @ F
        Wx = modes(x).T
        kfx = beam.k_f(x) if hydrostatics else np.zeros_like(x)
        mx = beam.m(x)
        out["VF"][s], out["MF"][s] = w @ Rx, arm @ Rx
        out["Vq"][s], out["Mq"][s] = -(w * kfx) @ Wx, -(arm * kfx) @ Wx
        out["Va"][s], out["Ma"][s] = -(w * mx) @ Wx, -(arm * mx) @ Wx
    return out


def load_weight(beam: Beam, basis: InterfaceBasis):
    """The weight rho(x) of the interface-load reconstruction (:func:`free_body_operators`).

    Modal basis: the waterline breadth b(x), floored at 5 % of its largest value (a
    pressure load per length grows with the breadth it acts on: on issc_6750teu's coarse
    databases the modal-vs-FE shear force differs by <= 3.4 % of its peak with this weight,
    <= 5.8 % without; the floor keeps G positive definite where b vanishes, as at a bulb
    or an overhang).  Stations basis: 1, the piecewise-linear field of the FE model
    (the hats are local: the weight would barely change it).
    """
    if basis.kind != "modal":
        return lambda x: np.ones_like(np.asarray(x, dtype=float))
    xq, _ = beam.quadrature()
    floor = 0.05 * float(np.max(beam.b(xq)))
    if not floor > 0:
        return lambda x: np.ones_like(np.asarray(x, dtype=float))
    return lambda x: np.maximum(beam.b(x), floor)
