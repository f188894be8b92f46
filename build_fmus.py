#!/usr/bin/env python
"""Build all FMUs of a case: ``python build_fmus.py [--case NAME|FILE] [--out DIR] [--force]``.

Thin wrapper around :func:`hydroelastic.build.build_all` (also ``hydroelastic build``).
"""
import argparse
import logging
import sys


def main(argv=None):
    from hydroelastic.build import build_all
    from hydroelastic.case import structures
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="paper_barge", help="built-in case name or TOML file")
    p.add_argument("--out", default=None, help="build folder (default results/fmus/<case>)")
    p.add_argument("--structure", choices=["modal", "fem", "both"], default="both")
    p.add_argument("--no-hydro", action="store_true", help="structure FMUs only")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    built = build_all(a.case, a.out, structures(a.structure), with_hydro=not a.no_hydro,
                      force=a.force)
    for name, path in built.items():
        print(f"{name:18s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
