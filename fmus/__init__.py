"""The FMU runtime of the hydroelastic toolkit, and its builder.

Everything in this package but :mod:`fmus.build` runs inside an FMU and is
vendored into it: the beam and radiation cores (:mod:`fmus.structure`,
:mod:`fmus.hydro`), the FMI adapters and their variable tables
(:mod:`fmus.fmu_support`, :mod:`fmus.exchange`, :mod:`fmus.variables`).  It depends
on numpy, scipy and pythonfmu only; it imports nothing of the application
(:mod:`hydroelastic`) or of the master (:mod:`orchestrator`).  :mod:`fmus.build` packs the runtime and an FMU's data
into an ``.fmu``.
"""
