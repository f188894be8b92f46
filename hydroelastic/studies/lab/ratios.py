"""Mass ratios of a (scaled) model: A_inf against the structure's generalised mass.

The laboratory sweeps the structure/fluid mass ratio with a factor on A_inf
(``ratio_by="added-mass"``) or on the structure's mass (``ratio_by="mass"``);
:func:`mass_ratios` reports the resulting ratios -- heave ``A_33 / M_33``, the
first elastic mode, and the largest eigenvalue of ``M^-1 A_inf``, the one
that governs the added-mass instability.  See ``docs/coupling-lab.md``
(mass ratio).
"""
from __future__ import annotations

import numpy as np

from .settings import RATIO_BY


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
