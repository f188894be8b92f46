"""Structure FMU runtime: beam, modes, finite elements, steppers, models, FMI adapters.

- :mod:`.beam`: m(x), EI(x), b(x) of a beam and its quadrature;
- :mod:`.modes`: analytic free-free Euler-Bernoulli modes (rigid + elastic);
- :mod:`.fem`: Hermite-cubic beam elements and FE modes;
- :mod:`.basis`: the interface basis (modal or stations) shared with the Hydro FMU;
- :mod:`.steppers`: exact Duhamel and Newmark time stepping;
- :mod:`.base`: the equation and the common interface of the structural models;
- :mod:`.models`: the modal structural model (section loads) and ``build_structure``;
- :mod:`.fe_model`: the finite-element structural model;
- :mod:`.fmu`: the FMI adapters (StructureModal, StructureFEM).
"""
