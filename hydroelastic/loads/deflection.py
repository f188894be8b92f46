"""The vertical deflection of the design-load statistics, at every output section.

The displacement of the beam axis at the sections, w(x) = sum_i phi_i(x) w_i, comes
from the interface dofs through the basis (:func:`hydroelastic.results.deflection`, the
one place that maps dofs to w(x): :func:`hydroelastic.results.recorded_deflection` of
a co-simulation record, the frequency-domain amplitudes of
:func:`hydroelastic.frequency_domain.response` alike).  The statistics then use, after
the case key ``[loads] deflection``:

- ``elastic`` (the default, for a ship): the hull girder's own deflection

      w_el(x) = w(x) - heave - pitch (x - x_G),

  the displacement minus the rigid-body line of the mass-orthogonal rigid motion
  (heave at the centre of gravity x_G and pitch, bow up +: the structures' outputs
  ``q[1]``, ``q[2]`` and the response's ``heave``, ``pitch``).  In the modal basis it
  is exactly the sum of the elastic modes.  Positive up: a positive midship value is
  a hogging deflection (midship up against the ends), a negative one sagging.  The
  deflection relative to the chord through the ends (the classical hog/sag
  deflection) is w_el(x) minus the straight line through w_el(x_aft), w_el(x_fore);
  it is not output;
- ``total``: w(x) itself, rigid motion included (a VLFS, whose rigid and elastic
  motion are one response: the vertical motion that matters is the total).

Units m (per m of wave amplitude in the transfer functions).
"""
from __future__ import annotations

import logging

import numpy as np

from ..case_checks import DEFLECTIONS

LOG = logging.getLogger(__name__)

_RIGID: dict = {}


def deflection_kind(case) -> str:
    """``elastic`` or ``total``: the case key ``[loads] deflection`` (default elastic)."""
    kind = (getattr(case, "extra", None) or {}).get("loads", {}).get("deflection", "elastic")
    if kind not in DEFLECTIONS:
        raise ValueError(f"[loads] deflection = {kind!r}; allowed: {', '.join(DEFLECTIONS)}")
    return kind


def quantity_label(q: str, kind: str = "elastic") -> str:
    """The name of a quantity in the design-load tables (``short_term.csv`` column
    ``quantity``): ``M``, ``V`` as they are, the deflection named after its kind,
    ``w_elastic`` (the girder's) or ``w_total`` (rigid motion included, what the run and
    RAO files call ``deflection``), so that the two are never confused."""
    return f"w_{kind}" if q == "w" else q


def rigid_line(case, x=None) -> np.ndarray:
    """The rigid-body fields at the points x (m, default the output sections), (2, n_x):
    1 (heave) and x - x_G (pitch), x_G the centre of gravity of the case's beam (cached
    per case)."""
    key = case.key()
    if key not in _RIGID:
        from ..structure import beam_from_case
        _RIGID[key] = beam_from_case(case).x_g()
    xs = np.asarray(case.x_sections if x is None else np.ravel(x), float)
    return np.vstack([np.ones_like(xs), xs - _RIGID[key]])


def girder_deflection(w_sections, heave, pitch, case, kind: str = "elastic",
                      x=None) -> np.ndarray:
    """The deflection of the statistics at the output sections.

    Parameters
    ----------
    w_sections : array (..., n_sections)
        Vertical displacement of the beam axis at the output sections (m), rigid motion
        included: :func:`hydroelastic.results.recorded_deflection` of a record (real,
        (n_t, n_sections)) or :func:`hydroelastic.results.deflection` of
        frequency-domain amplitudes (complex, (n_omega, n_sections)).
    heave, pitch : array (...)
        Heave at x_G (m) and pitch (rad) of the same samples or frequencies.
    kind : {"elastic", "total"}
        See the module docstring.
    x : sequence of float, optional
        The points (m) of ``w_sections`` when they are not the output sections.

    Returns
    -------
    ndarray (..., n_sections)
        m.
    """
    if kind not in DEFLECTIONS:
        raise ValueError(f"deflection = {kind!r}; allowed: {', '.join(DEFLECTIONS)}")
    w = np.asarray(w_sections)
    if kind == "total":
        return w
    R = rigid_line(case, x)
    return w - np.asarray(heave)[..., None] * R[0] - np.asarray(pitch)[..., None] * R[1]
