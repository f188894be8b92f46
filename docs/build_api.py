"""Build the API reference from the docstrings: ``python docs/build_api.py [OUT]``.

Every module of the three packages (``hydroelastic``, ``orchestrator``, ``fmus``) with
pdoc; a warning of pdoc (a broken reference, an unreadable docstring) is an error.
The default output folder is ``docs/api/`` (not committed; tests build it in a
temporary folder).
"""
import pkgutil
import sys
import warnings
from pathlib import Path

PACKAGES = ("hydroelastic", "orchestrator", "fmus")


def modules() -> list[str]:
    import importlib
    names = []
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names.append(pkg)
        names += [m.name for m in pkgutil.walk_packages(mod.__path__, prefix=pkg + ".")
                  if not m.name.endswith("__main__")]
    return names


def build(out) -> list[str]:
    import pdoc
    import pdoc.render
    out = Path(out)
    pdoc.render.configure(docformat="numpy", show_source=False,
                          footer_text="hydroelastic toolkit")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # a package listed beside its submodules (its __all__ hides them from pdoc's own
        # walk): the same module named twice is not a documentation problem
        warnings.filterwarnings("ignore", message="The module specification")
        pdoc.pdoc(*modules(), output_directory=out)
    return sorted(str(p.relative_to(out)) for p in out.rglob("*.html"))


if __name__ == "__main__":
    pages = build(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent / "api")
    print(f"{len(pages)} pages")
