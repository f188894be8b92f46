"""Databases computed elsewhere, and ours for other tools (docs/interop.md).

Import (into our database layout, :mod:`hydroelastic.hydrodynamics.database`):

- :func:`hydroelastic.interop.wamit.import_wamit`: WAMIT numeric output
  ``PREFIX.1`` (added mass, damping), ``PREFIX.3`` (excitation) and
  ``PREFIX.hst`` (hydrostatics), generalised modes 7+ included;
- :func:`hydroelastic.interop.capytaine_import.import_capytaine`: a NetCDF
  file written by plain Capytaine (its dof names, its phase reference).

Both take the interface fields phi_i(x) from a basis CSV
(:func:`hydroelastic.interop.basis.read_basis_csv`: columns ``x`` and one per
dof) and return a database the Hydro FMU and the frequency-domain reference run on.

Export (:mod:`hydroelastic.interop.wamit`, :mod:`~hydroelastic.interop.bemio`,
:mod:`~hydroelastic.interop.hydrodyn`): WAMIT ``.1/.3/.hst`` files, a
BEMIO-style HDF5 file that WEC-Sim reads, and OpenFAST HydroDyn's state-space
``.ss`` file.  Rigid dofs and phases are converted between our conventions
(pitch bow up about x_G, exp(-i omega t), phase reference at midship) and
theirs (rigid modes 1-6 about the origin, WAMIT's exp(+i omega t), phase
reference at the origin): :mod:`hydroelastic.interop.dofs`.

Errors are :class:`InteropError` (a ``ValueError``): one line naming the file or
option, what is wrong and what is allowed.
"""
from .basis import InteropError

__all__ = ["InteropError"]
