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
    from .. import __version__
    p = argparse.ArgumentParser(prog="hydroelastic", description=(
        "Time-domain hydroelastic analysis of ships as FMI co-simulation units."))
    p.add_argument("-v", "--verbose", action="store_true",
                   help="log progress details (and show the traceback of an internal error)")
    p.add_argument("--version", action="version", version=f"hydroelastic {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


def main(argv=None) -> int:
    """Run one command.  Exit status: 0 done, 1 a run failed (an FMU error, a diverged
    co-simulation, an internal error), 2 a usage error (a bad case, option or file),
    130 interrupted by Ctrl-C, 143 by SIGTERM; the message is one line on stderr."""
    args = make_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    from orchestrator import interrupt
    from orchestrator.master import MasterError

    from ..case import CaseError
    try:
        with interrupt.handled():
            return args.func(args)
    except KeyboardInterrupt as err:
        term = isinstance(err, interrupt.Terminated)
        kind = "terminated (SIGTERM)" if term else "interrupted"
        print(f"{kind}: the finished points and a partial record of the running one are "
              f"kept in --out; rerun with --resume to finish a sweep", file=sys.stderr)
        return 143 if term else 130
    except MasterError as err:
        print(f"error: {str(err).splitlines()[0]}", file=sys.stderr)
        return 1
    except (CaseError, ValueError, FileNotFoundError, NotADirectoryError,
            IsADirectoryError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except Exception as err:      # a bug: one line, the traceback with -v
        if args.verbose:
            raise
        print(f"internal error: {type(err).__name__}: {err} (run with -v for the "
              f"traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
