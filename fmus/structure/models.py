"""Structural models behind the structure FMUs: modal ("IRF") and finite-element ("TD").

The equation both solve and their common interface: :mod:`.base`.

- :class:`ModalStructure`: q = dry modal amplitudes (heave, pitch, elastic).
  The coupled system is diagonalised once ("wet modes", docs/conventions.md section 3) and
  every wet mode is stepped with the exact Duhamel recurrence (paper eq. 7).
  Elastic wet modes carry the modal damping ratio, rigid-like ones none.
  Section loads by the deformation method, M = EI w'', V = (EI w'')'.
- :class:`~fmus.structure.fe_model.FEStructure` (:mod:`.fe_model`): q = Hermite nodal
  dofs, Newmark stepping (eqs. 12-14), Rayleigh-type damping.
- :func:`build_structure`: either, on a beam.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .base import StructureModel, rigid_like
from .basis import InterfaceBasis
from .beam import Beam
from .fe_model import FEStructure
from .fem import FEModes
from .modes import AnalyticModes
from .steppers import DuhamelStepper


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
    """

    kind = "modal"

    def __init__(self, beam: Beam, modes, basis: InterfaceBasis, x_sections,
                 damping_ratio=0.01, added_mass_inf=None, hydrostatics=True):
        if not (0 <= damping_ratio < 1):
            raise ValueError(f"damping_ratio = {damping_ratio} must be in [0, 1)")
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
        self.set_sections(x_sections)
        self._slots = self.stepper.load_slots()    # where the step's loads p_n, p_n+1 go
        self._p = self._slots[1]                   # the load now acting (p_n+1 of a step)

    def set_sections(self, x_sections):
        xs = self._check_sections(x_sections)
        self.x_sections = xs
        d = 1e-6 * self.beam.length
        ei = self.beam.EI(xs)
        dei = (self.beam.EI(np.minimum(xs + d, self.beam.x_fore))
               - self.beam.EI(np.maximum(xs - d, self.beam.x_aft))) / (2 * d)
        self._Mq = (ei[:, None] * self.modes(xs, 2).T)
        self._Vq = ei[:, None] * self.modes(xs, 3).T + dei[:, None] * self.modes(xs, 2).T
        self._ops = None

    def _fused(self):
        """The step's and the outputs' operators, built once (and after set_sections).

        ``PT`` (n_modes, n_dof) maps interface forces to wet-mode loads; ``O`` maps the
        stepper's [eta, eta', p_n, p_n+1] to all outputs [v, w, a, M, V, q] in one product."""
        if self._ops is None:
            n, d, ns = self.psi.shape[0], self.n_dof, self.x_sections.size
            psi, Tpsi = self.psi, self.T @ self.psi
            st = self.stepper
            O = np.zeros((3 * d + 2 * ns + n, 4 * n))
            O[0:d, n:2 * n] = Tpsi                                   # v = T psi eta'
            O[d:2 * d, 0:n] = Tpsi                                   # w = T psi eta
            O[2 * d:3 * d, 0:n] = -Tpsi * st._stiff                  # a = T psi eta''
            O[2 * d:3 * d, n:2 * n] = -Tpsi * st._damp
            O[2 * d:3 * d, 3 * n:] = Tpsi
            O[3 * d:3 * d + ns, 0:n] = self._Mq @ psi                # M = EI w''
            O[3 * d + ns:3 * d + 2 * ns, 0:n] = self._Vq @ psi       # V
            O[3 * d + 2 * ns:, 0:n] = psi                            # q
            cuts = np.cumsum([0, d, d, d, ns, ns, n])
            names = ("v", "w", "a", "M", "V", "q")
            self._ops = (np.ascontiguousarray(psi.T @ self.T.T), O,
                         [(k, slice(cuts[i], cuts[i + 1])) for i, k in enumerate(names)])
            self._output_buffer([(k, cuts[i + 1] - cuts[i]) for i, k in enumerate(names)])
        return self._ops

    def section_loads(self, q, qd=None, qdd=None, F_total=None):
        """Deformation method: M = EI w'', V = EI w''' + EI' w''."""
        return self._Mq @ q, self._Vq @ q

    @property
    def dry_elastic_frequencies(self):
        lam = np.diag(self.K_struct)[2:] / np.diag(self.M_struct)[2:]
        return np.sqrt(lam)

    # --- stepping ------------------------------------------------------------
    def reset(self):
        self.stepper.eta[:] = 0.0
        self.stepper.eta_dot[:] = 0.0
        self._p[:] = 0.0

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
        else:
            np.dot(PT, F_end, out=p1)
        self.stepper.advance(h)

    def set_force(self, F):
        """Load now acting (for the acceleration output before a step)."""
        np.dot(self._fused()[0], self.check_force(F), out=self._p)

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
        O = self._fused()[1]
        return np.dot(O, self.stepper._x, out=self.y)

    def get_state(self):
        return (self.stepper.get_state(), self._p.copy())

    def set_state(self, state):
        self.stepper.set_state(state[0])
        self._p[:] = state[1]


def build_structure(beam, kind: str, *, basis: str = "modal", n_elastic_modes: int = 6,
                    n_elements: int = 40, x_sections=(), damping_ratio=0.01,
                    added_mass_inf=None, hydrostatics=True, newmark_alpha=0.25,
                    newmark_delta=0.5, reference_beam=None):
    """Build a modal or FE structure on a beam.

    ``reference_beam`` (the unscaled beam) fixes the mode shapes of a
    non-uniform beam, so that runtime mass/stiffness scales do not change the
    interface basis a hydrodynamic database was computed for.
    """
    if kind == "fem":
        if basis != "stations":
            raise ValueError(f"the FE structure has a stations interface basis, not {basis!r}")
        return FEStructure(beam, n_elements, x_sections, damping_ratio, added_mass_inf,
                           hydrostatics, newmark_alpha, newmark_delta, n_elastic_modes)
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
                          hydrostatics)
