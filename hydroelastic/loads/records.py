"""The names and seeds of the sea-state records (``sea-states``; their files
``vbm_<name>.nc``, ``loads_<name>.csv``, ...): what a name may be, and a scatter row of
``n_seeds`` records as its records.  Used by :mod:`hydroelastic.studies.sea_states` and
by the screen that writes sea-states files (:mod:`hydroelastic.loads.screening`)."""
from __future__ import annotations

import re
import unicodedata

#: what a sea-state name (a file stem: vbm_<name>.nc, loads_<name>.csv, ...) may be
NAME_PATTERN = re.compile(r"[^\W_][\w.+-]*")
#: at most this many characters in a sea-state name
MAX_NAME = 100


def check_names(states) -> None:
    """Every record name is a safe file stem, and no two are one file: a ValueError
    names the row of the first that is not (a path such as ``../x`` or ``a/b``, a
    character other than letters, digits and ``_ . + -``, or a name that equals another
    when upper and lower case are not told apart, as on macOS and Windows)."""
    seen = {}
    for k, s in enumerate(states):
        name = s.get("name")
        row = s.get("row", f"entry {k + 1}")
        at = f"sea state {name!r} ({row})"
        if not isinstance(name, str) or len(name) > MAX_NAME \
                or not NAME_PATTERN.fullmatch(name):
            raise ValueError(f"{at}: the name is not allowed: it names the output files "
                             f"(vbm_<name>.nc, ...), so give 1-{MAX_NAME} letters, digits, "
                             f"'_', '.', '+' or '-', starting with a letter or a digit")
        fold = unicodedata.normalize("NFC", name).casefold()
        if fold in seen:
            other, other_row = seen[fold]
            same = "" if other == name else f" as {other!r} (one file where case is not " \
                                              f"told apart)"
            raise ValueError(f"{at}: the name collides with {other_row}{same}; give each "
                             f"sea state its own name (it names its output files)")
        seen[fold] = (name, row)


#: at most this many seeds per scatter row
MAX_SEEDS = 50
#: the largest seed: the Hydro FMU's seed is an FMI Integer (32 bits)
MAX_SEED = 2 ** 31 - 1


def expand_seeds(states) -> list[dict]:
    """One record per seed: a row with ``n_seeds`` > 1 becomes ``<name>_s<k>`` with seed
    ``seed + k``; every record carries its ``group`` (the row's name)."""
    out = []
    for s in states:
        n = int(s.get("n_seeds", 1))
        if n <= 1:
            out.append(dict(s, group=s.get("group", s["name"])))
            continue
        for j in range(n):
            out.append(dict(s, name=f"{s['name']}_s{j}", seed=int(s["seed"]) + j,
                            group=s["name"], n_seeds=1))
    return out
