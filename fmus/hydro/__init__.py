"""Hydro FMU runtime: the Cummins equation stepped in time (numpy and scipy only).

- :mod:`.coefficients`: the arrays a Hydro model runs on (what ``data.npz`` holds);
- :mod:`.waves`: regular and irregular waves, the excitation force in time;
- :mod:`.radiation`: the memory convolution and :class:`~.radiation.HydroModel`;
- :mod:`.state_space`: state-space realisation of the IRF and its exact stepper;
- :mod:`.quadrature`: exact cos/sin integrals of piecewise-linear functions;
- :mod:`.fmu`: the FMI adapter (the Hydro FMU).

The coefficients come from a Capytaine database made offline by
:mod:`hydroelastic.hydrodynamics`; nothing here imports Capytaine or xarray.
"""
