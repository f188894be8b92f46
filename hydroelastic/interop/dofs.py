"""Source dofs (WAMIT modes, Capytaine dofs) and our generalised dofs: the transform T.

Our dofs are vertical displacement fields phi_k(x) (docs/conventions.md
section 4): heave phi = 1, pitch phi = x - x_G (bow **up**), elastic modes.
A rigid mode of WAMIT or Capytaine is a rotation or translation of the whole
body; its vertical field in the case frame is

- heave (WAMIT mode 3, Capytaine ``Heave``): W = 1;
- pitch (mode 5, ``Pitch``): a rotation about +y through x_r with x towards the
  bow, so W = -(x - x_r) (bow **down**); x_r is the origin of the WAMIT frame or
  Capytaine's ``rotation_center``;
- surge, sway, roll, yaw: no vertical field phi(x) (dropped on import).

A generalised mode (WAMIT 7+, a Capytaine dof of another name) is the basis
CSV column in its position.  Each source field is written on our basis,
W_m = sum_k T[m, k] phi_k (least squares on the basis stations; the residual
must vanish), and then, with F_src = T F, q = T^T q_src:

    A = T^-1 A_src T^-T,   X = T^-1 X_src,   C = T^-1 C_src T^-T,   K(t) likewise,

(and A_src = T A T^T, X_src = T X on export).  For pitch about x_r = x_G,
T = diag(1, -1, 1, ...): a sign; about another point it also mixes in heave.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .basis import InteropError

#: rigid modes: WAMIT index -> name (Capytaine's dof names, capitalised)
RIGID_MODES = {1: "surge", 2: "sway", 3: "heave", 4: "roll", 5: "pitch", 6: "yaw"}
#: the rigid modes that are vertical fields phi(x)
VERTICAL = ("heave", "pitch")
#: largest residual of a rigid field written on the basis (relative, rms)
FIT_TOL = 1e-6
#: largest condition number of T
COND_MAX = 1e10


def rigid_field(name: str, x, x_rot: float) -> np.ndarray:
    """Vertical field of a rigid mode (``heave`` or ``pitch`` about x_rot) at x (case frame)."""
    x = np.asarray(x, dtype=float)
    if name == "heave":
        return np.ones_like(x)
    if name == "pitch":
        return -(x - x_rot)
    raise InteropError(f"rigid mode {name!r} is not a vertical field phi(x); allowed: "
                       f"{', '.join(VERTICAL)}")


@dataclass
class DofMap:
    """T: source field m = sum_k T[m, k] phi_k (see the module docstring)."""

    labels: list
    T: np.ndarray

    @property
    def Ti(self) -> np.ndarray:
        return np.linalg.inv(self.T)

    def to_ours(self, M: np.ndarray) -> np.ndarray:
        """A, B, C, K: (..., n, n) source -> ours, T^-1 M T^-T."""
        Ti = self.Ti
        return Ti @ np.asarray(M) @ Ti.T

    def to_ours_vector(self, X: np.ndarray) -> np.ndarray:
        """Excitation (..., n) source -> ours, T^-1 X."""
        return np.asarray(X) @ self.Ti.T

    def from_ours(self, M: np.ndarray) -> np.ndarray:
        """(..., n, n) ours -> source, T M T^T."""
        return self.T @ np.asarray(M) @ self.T.T

    def from_ours_vector(self, X: np.ndarray) -> np.ndarray:
        """(..., n) ours -> source, T X."""
        return np.asarray(X) @ self.T.T


def dof_map(labels, rigid_fields: dict, x, phi, what: str) -> DofMap:
    """T for source dofs ``labels`` on basis fields ``phi`` (n, n_x) sampled at ``x``.

    ``rigid_fields[m]`` is the vertical field (n_x,) of source dof m if it is a
    rigid mode; every other source dof m is basis field m.  ``what`` names the
    basis in the messages (e.g. ``"basis CSV b.csv"``).
    """
    phi = np.asarray(phi, dtype=float)
    n = phi.shape[0]
    if len(labels) != n:
        raise InteropError(f"{what} has {n} dof column(s); the source has {len(labels)} dof(s) "
                           f"({', '.join(labels)}): give one column per source dof, in its order")
    T = np.eye(n)
    for m, field in rigid_fields.items():
        field = np.asarray(field, dtype=float)
        c, *_ = np.linalg.lstsq(phi.T, field, rcond=None)
        res = np.sqrt(np.mean((phi.T @ c - field) ** 2)) / max(np.sqrt(np.mean(field ** 2)),
                                                                1e-300)
        if res > FIT_TOL:
            raise InteropError(f"source dof {labels[m]} is not a combination of the {what} "
                               f"fields (residual {res:.2g}): give columns whose span holds it "
                               f"(heave: a constant; pitch: a constant and x)")
        c[np.abs(c) < 1e-12 * np.max(np.abs(c))] = 0.0
        T[m] = c
    cond = np.linalg.cond(T)
    if not np.isfinite(cond) or cond > COND_MAX:
        raise InteropError(f"the {what} columns do not match the source dofs "
                           f"({', '.join(labels)}): the rigid modes and the columns are not "
                           f"independent (condition number {cond:.2g}); give one column per "
                           f"source dof, in its order")
    return DofMap(list(labels), T)


def database_modes(ds) -> tuple[list[int], DofMap]:
    """The WAMIT modes of a database's dofs and their T (export; origin at midship).

    A dof named ``heave`` is mode 3, ``pitch`` mode 5 (rotation about the WAMIT
    origin, the database's ``phase_reference_x``), every other dof a generalised
    mode 7, 8, ... in the database's order.  Returns (modes, map) with
    ``map.labels`` "mode <m> (<dof name>)".
    """
    names = [str(n) for n in ds["radiating_dof"].values]
    x = np.asarray(ds["x_basis"].values, dtype=float)
    phi = ds["basis_shape"].sel(radiating_dof=names).transpose("radiating_dof", "x_basis").values
    x_o = float(ds.attrs["phase_reference_x"])
    index = {v: k for k, v in RIGID_MODES.items()}
    modes, rigid, nxt = [], {}, 7
    for k, name in enumerate(names):
        if name.lower() in VERTICAL:
            modes.append(index[name.lower()])
            rigid[k] = rigid_field(name.lower(), x, x_o)
        else:
            modes.append(nxt)
            nxt += 1
    if len(set(modes)) != len(modes):
        raise InteropError(f"database dofs {', '.join(names)}: two dofs named heave or pitch")
    labels = [f"mode {m} ({n})" for m, n in zip(modes, names)]
    return modes, dof_map(labels, rigid, x, phi, "database basis_shape")
