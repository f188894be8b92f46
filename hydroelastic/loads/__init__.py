"""Design loads from the co-simulations and the frequency-domain reference.

- :mod:`.spectral`: transfer functions, response spectra |H|^2 S, moments, bandwidth,
  Rayleigh MPM, the statistical uncertainty of a time-domain std;
- :mod:`.deflection`: the vertical deflection of the statistics (the hull girder's
  elastic deflection, or the total for a VLFS);
- :mod:`.short_term`: time-domain statistics of a record (hog / sag maxima, cycle
  peaks, Weibull fits, MPM, up-crossing rate, wave-frequency / springing split);
- :mod:`.long_term`: long-term exceedance over a scatter diagram, return values,
  contributions, the IACS UR S11 anchor;
- :mod:`.fatigue`: stress from a section modulus, S-N curves (DNVGL-RP-C203 data),
  rainflow (``rainflow`` package), narrow-band, range-counting and Dirlik damage;
- :mod:`.scatter`: scatter-diagram CSV files and the shipped stand-in diagram;
- :mod:`.report`: the per-sea-state tables and files; :mod:`.figures`: the figures.

Conventions: VBM positive sagging (docs/conventions.md section 1); the formulas,
columns and libraries are in docs/design-loads.md.
"""
