"""The structure of a case: its beam, interface basis and structural model.

The runtime classes live in :mod:`fmus.structure` (they run inside the
structure FMUs, built from a plain dictionary); the functions here make them
from a :class:`~hydroelastic.case.Case`, with the hull geometry of a mesh hull
where one is given.
"""
from __future__ import annotations

import logging

import numpy as np

from fmus.structure.basis import KINDS, InterfaceBasis
from fmus.structure.beam import Beam, Table
from fmus.structure.fem import FEModes
from fmus.structure.models import build_structure
from fmus.structure.modes import AnalyticModes

LOG = logging.getLogger(__name__)


def beam_from_case(case, mass_scale: float = 1.0, stiffness_scale: float = 1.0) -> Beam:
    """The :class:`Beam` of a case (box barge or mesh hull).

    For a mesh hull the waterline breadth (and a "displacement" mass) come
    from the hull mesh, so the beam floats at the mesh's waterline; a mass
    table with ``balance_to_displacement`` is scaled so that weight equals
    buoyancy.
    """
    breakpoints = []
    for d in (case.mass, case.bending_stiffness):
        if isinstance(d, Table):
            breakpoints += list(d.breakpoints)
    if case.mesh_file is None:
        breadth = case.breadth
        area = case.breadth * case.draft
        volume = area * case.beam_length
        sectional_area = area
    else:
        from .hydrodynamics.hull_geometry import hull_sections
        sec = hull_sections(case)
        breadth, sectional_area, volume = sec.breadth, sec.area, sec.volume
    mass = case.mass
    if isinstance(mass, str) and mass == "displacement":
        mass = (case.rho * sectional_area if not callable(sectional_area)
                else (lambda x, f=sectional_area: case.rho * f(x)))
    elif isinstance(mass, Table) and case.mass_balance:
        tmp = Beam(case.x_aft, case.x_fore, mass, 1.0, 1.0, case.rho, case.g,
                   tuple(breakpoints))
        factor = case.rho * volume / tmp.total_mass()
        LOG.info("mass table scaled by %.5f so that weight equals buoyancy", factor)
        mass = Table(mass.x, tuple(v * factor for v in mass.value), mass.kind)
    uniform = not callable(mass) and not callable(case.bending_stiffness) and not callable(breadth)
    if isinstance(mass, Table) or isinstance(case.bending_stiffness, Table):
        uniform = False
    return Beam(case.x_aft, case.x_fore, mass, case.bending_stiffness, breadth,
                case.rho, case.g, tuple(breakpoints), uniform, mass_scale, stiffness_scale)


def fe_nodes(case) -> np.ndarray:
    """FE node positions of a case (uniform elements over the beam)."""
    return np.linspace(case.x_aft, case.x_fore, case.n_elements + 1)


def basis_from_case(case, kind: str, beam=None) -> InterfaceBasis:
    """The interface basis of a case: ``modal`` or ``stations``."""
    if kind not in KINDS:
        raise ValueError(f"basis = {kind!r}; allowed: {', '.join(KINDS)}")
    if kind == "stations":
        return InterfaceBasis("stations", case.x_aft, case.x_fore, x_nodes=fe_nodes(case))
    beam = beam or beam_from_case(case)
    if beam.uniform:
        modes = AnalyticModes(beam.length, case.n_elastic_modes, beam.x_aft, beam.x_g())
    else:
        modes = FEModes.dry(beam, case.n_elastic_modes, max(case.n_elements, 80))
    return InterfaceBasis("modal", case.x_aft, case.x_fore, modes=modes)


def structure_from_case(case, kind: str, basis: str | None = None, *, mass_scale=1.0,
                        stiffness_scale=1.0, **options):
    """Build the modal or FE structure of a case; keyword options override the case."""
    ref = beam_from_case(case)
    beam = ref if (mass_scale, stiffness_scale) == (1.0, 1.0) else ref.with_scales(
        mass_scale, stiffness_scale)
    kw = dict(n_elastic_modes=case.n_elastic_modes, n_elements=case.n_elements,
              x_sections=case.x_sections, damping_ratio=case.damping_ratio)
    if kind == "modal":
        kw["section_loads"] = case.section_loads
    kw.update({k: v for k, v in options.items() if v is not None})
    basis = basis or ("stations" if kind == "fem" else "modal")
    return build_structure(beam, kind, basis=basis, reference_beam=ref, **kw)


_WET: dict = {}


def wet_structure(case, structure: str, database):
    """The structure model of a case with its database's A_inf (its wet modes), built once
    per process and shared (read it, never change it): the sweeps' checks, the
    frequency-domain reference and the whipping split use the same one, and a sweep's
    forked workers inherit it from the parent."""
    key = (case.key(), structure, database.attrs.get("database_key"))
    if key not in _WET:
        A_inf = np.asarray(database["added_mass_inf"].transpose(
            "influenced_dof", "radiating_dof").values, float)
        _WET[key] = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                        added_mass_inf=A_inf)
    return _WET[key]
