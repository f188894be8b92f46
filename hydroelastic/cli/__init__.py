"""The ``hydroelastic`` command line (``python -m hydroelastic``).  Only this package prints.

One module per command group, each with a ``register(subparsers)``:

- :mod:`.case`: ``modes``, ``build``, ``database``;
- :mod:`.runs`: ``demo``, ``run``, ``convergence``, ``reference``;
- :mod:`.sweeps`: ``rao``, ``sea-states``, ``bench``;
- :mod:`.lab`: ``coupling-study``, ``coupling-run``;
- :mod:`.export`: ``export-system``, ``cosim``, ``cross-check``, ``fmu-table``.

Every command takes ``--case NAME`` (built-in) or ``--case path/to/case.toml``.
A usage error (a bad case, value or file) prints one ``error:`` line and exits 2.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys

#: the command modules, in the order their commands appear in ``--help``
COMMAND_MODULES = ("hydroelastic.cli.case", "hydroelastic.cli.runs", "hydroelastic.cli.sweeps",
                   "hydroelastic.cli.lab", "hydroelastic.cli.export")


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hydroelastic", description=(
        "Time-domain hydroelastic analysis of ships as FMI co-simulation units."))
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    from orchestrator.master import MasterError

    from ..case import CaseError
    try:
        return args.func(args)
    except (CaseError, ValueError, FileNotFoundError, MasterError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
