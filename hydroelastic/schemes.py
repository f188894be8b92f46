"""The coupling schemes of the toolkit: one catalogue of named presets.

Every command that takes ``--scheme`` (``run``, ``convergence``,
``coupling-study``, ``coupling-run``) and every study reads its schemes from
:data:`SCHEMES`; :func:`scheme` returns a fresh copy with fields changed.  The
fields are those of :class:`orchestrator.system.Scheme` (see
``docs/coupling.md`` for what each scheme does and measured errors).

Two families:

- the *run* presets (``gauss-seidel`` is the default of every run):
  ``jacobi``, ``gauss-seidel``, ``gauss-seidel-reverse`` with linear
  extrapolation, and ``iterative`` (Gauss-Seidel iteration hydro first, Aitken
  relaxation, tolerance 1e-8, at most 30 iterations: tight enough that the
  iteration error stays below the O(dt^2) error at T/160);
- the *laboratory* presets of the added-mass study: ``jacobi-linear``,
  ``gs-hold``, ``gs-linear``, ``gs-quadratic`` and the strong-coupling
  ``constant``, ``aitken``, ``iqn-ils`` (structure first, so that the relaxed
  values and the residual are the interface forces; tolerance 1e-6).
"""
from __future__ import annotations

from dataclasses import replace

from orchestrator.system import Scheme

HYDRO_FIRST = ("hydro", "structure")
STRUCTURE_FIRST = ("structure", "hydro")


def _gs(order=HYDRO_FIRST, extrapolation="linear"):
    return Scheme(kind="gauss-seidel", order=list(order), extrapolation=extrapolation)


def _strong(relaxation, max_iterations, **kw):
    return Scheme(kind="iterative", order=list(STRUCTURE_FIRST), extrapolation="linear",
                  relaxation=relaxation, omega0=0.1, tolerance=1e-6,
                  max_iterations=max_iterations, iteration="gauss-seidel", **kw)


#: name -> (Scheme, one-line description)
SCHEMES = {
    "jacobi": (Scheme(kind="jacobi", order=list(HYDRO_FIRST), extrapolation="linear"),
               "both FMUs from the previous step's values, linear extrapolation"),
    "gauss-seidel": (_gs(), "hydro then structure, linear extrapolation (the default)"),
    "gauss-seidel-reverse": (_gs(STRUCTURE_FIRST), "structure then hydro, linear "
                                                   "extrapolation"),
    "iterative": (Scheme(kind="iterative", order=list(HYDRO_FIRST), extrapolation="linear",
                         relaxation="aitken", iteration="gauss-seidel", tolerance=1e-8,
                         max_iterations=30),
                  "Gauss-Seidel iterations with Aitken relaxation to 1e-8, at most 30"),
    "jacobi-linear": (Scheme(kind="jacobi", order=list(HYDRO_FIRST), extrapolation="linear"),
                      "laboratory: Jacobi, linear extrapolation"),
    "gs-hold": (_gs(extrapolation="hold"), "laboratory: Gauss-Seidel, held inputs"),
    "gs-linear": (_gs(), "laboratory: Gauss-Seidel, linear extrapolation"),
    "gs-quadratic": (_gs(extrapolation="quadratic"),
                     "laboratory: Gauss-Seidel, quadratic extrapolation"),
    "constant": (_strong("constant", 100), "laboratory: iterations with constant "
                                            "under-relaxation 0.1, tolerance 1e-6"),
    "aitken": (_strong("aitken", 50), "laboratory: iterations with Aitken relaxation, "
                                       "tolerance 1e-6"),
    "iqn-ils": (_strong("iqn-ils", 50, reuse=8, filter_tolerance=1e-6),
                "laboratory: interface quasi-Newton (IQN-ILS), tolerance 1e-6"),
}
#: the presets offered by ``run`` and ``convergence``
RUN_SCHEMES = ("jacobi", "gauss-seidel", "gauss-seidel-reverse", "iterative")
DEFAULT_SCHEME = "gauss-seidel"


def scheme(name: str | Scheme | None = None, **changes) -> Scheme:
    """A fresh copy of the preset ``name`` (default :data:`DEFAULT_SCHEME`) with fields
    changed; a :class:`Scheme` is passed through (copied when changed)."""
    if isinstance(name, Scheme):
        return replace(name, order=list(name.order), **changes) if changes else name
    name = DEFAULT_SCHEME if name is None else name
    if name not in SCHEMES:
        raise ValueError(f"scheme {name!r}; allowed: {', '.join(SCHEMES)}")
    s = SCHEMES[name][0]
    return replace(s, order=list(s.order), **{k: v for k, v in changes.items()
                                               if v is not None})


def scheme_name(s: Scheme) -> str:
    """The preset name of a scheme, or a description of its fields."""
    for name, (preset, _) in SCHEMES.items():
        if preset == s:
            return name
    if s.kind == "iterative":
        return f"iterative-{s.relaxation}"
    return f"{s.kind}-{s.extrapolation}"
