"""``python -m hydroelastic``: the command line (:mod:`hydroelastic.cli`)."""
import sys

from hydroelastic.cli import main

if __name__ == "__main__":
    sys.exit(main())
