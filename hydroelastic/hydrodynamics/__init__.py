"""Offline hydrodynamic pre-processing: case -> BEM database (Capytaine lives only here).

One module per pipeline stage (see ``docs/hydro.md``):

- :mod:`.hull_geometry`: waterline breadth b(x), sectional area A(x), volume of a hull;
- :mod:`.mesh`: immersed BEM panel mesh of a case, with an interior lid;
- :mod:`.bem`: generalised dofs of an interface basis and the Capytaine solve;
- :mod:`.irf`: radiation impulse response K(t), Ogilvie's relations;
- :mod:`.state_space`: the state-space realisation of the IRF kept with a database;
- :mod:`.database`: build / store / load the NetCDF database of a case and basis, and
  the :class:`~fmus.hydro.coefficients.HydroCoefficients` a Hydro FMU carries.

Capytaine is imported only to build databases; reading one needs xarray and netCDF4.
The time-domain models that run on a database live in the FMU runtime
(:mod:`fmus.hydro`).
"""
