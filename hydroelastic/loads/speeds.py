"""The ship's speed and heading in each sea state of the design loads (issue 25 section 4;
docs/forward-speed.md, "Design loads over headings and speeds").

**A speed per Hs** (reduced in heavy weather): ``[operation] speed_per_hs`` of a case, or
``--speed-per-hs FILE`` on ``sea-states``, ``long-term`` and ``fatigue``:

    speed_per_hs = { hs_m = [0.0, 5.0, 5.0], speed_knots = [20.0, 20.0, 5.0] }
    speed_per_hs = { hs_m = [0.0, 5.0, 5.0], froude_number = [0.2, 0.2, 0.05] }
    speed_per_hs = "speeds.csv"      # relative to the case file's folder

a CSV with the columns ``Hs [m]`` and ``speed [kn]`` (or ``froude_number [-]``; plain
``Hs``, ``speed_kn`` too, a UTF-8 byte-order mark and ``#`` comment lines ignored).  The
speed is linear in Hs between the points and constant outside them; a repeated Hs is a
step (the IACS Rec. 34 style "service speed below Hs_x, 5 kn above": the second speed
from Hs_x on).  Refused in one line: Hs decreasing, an Hs given three times, Hs < 0 or
above 30 m, a speed < 0 or not finite, Fn above 0.6, more than 100 points, columns of
different lengths.

Precedence, per cell (:func:`assign_speeds`): a command-line speed (``--froude-number``
or ``--speed-per-hs``, not both) > the scatter diagram's ``speed_kn`` column > the
case's ``operation.speed_per_hs`` > the case's own speed (``operation.froude_number`` /
``speed_knots``, the speed of ``rao``, ``run`` and ``reference``; 0 at rest).

**A heading distribution** (:func:`spread_headings`): a diagram row without a
``heading_deg`` is spread over the database's headings, with ``[operation]
heading_weights`` (one per ``hydro.headings_deg``, summing to 1) or by default with
equal probability over the directions they stand for (IACS Rec. 34's equal
probability): for the vertical loads of a port-starboard symmetric hull a heading beta
stands for beta and -beta, so it weighs 2 unless it is 0 or 180 deg (or its mirror is
itself a database heading).  A database of head seas alone keeps every cell in head
seas (as before).
"""
from __future__ import annotations

import logging
import math

import numpy as np

from ..operation import (CSV_COLUMNS, MAX_POINTS, SpeedPerHs,  # noqa: F401
                         case_table, checked_table, of_case, read_speed_csv)

LOG = logging.getLogger(__name__)

def cell_case(case, c):
    """The case a sea state (a scatter cell) sails: at its ``speed_kn`` (the case's own
    speed when it has none); Fn rounded to 12 digits, so that a speed from a table of
    Froude numbers has the key of the same Fn given elsewhere (its database, its FMUs)."""
    from ..operation import KNOT, with_speed
    if c.get("speed_kn") is None:
        return case
    return with_speed(case, round(c["speed_kn"] * KNOT / math.sqrt(case.g * case.length), 12))


def assign_speeds(cells, case, *, command_line: bool = False, table: SpeedPerHs | None = None,
                  what: str = "the scatter diagram") -> list:
    """The cells with their ``speed_kn`` after the precedence of the module docstring.

    ``command_line``: ``--froude-number`` was given (the case carries it: every cell
    sails it, a ``speed_kn`` column is overridden with a warning); ``table``: a
    ``--speed-per-hs`` table (overrides the column and the case's table), else the
    case's ``operation.speed_per_hs``.  A cell keeps ``speed_kn`` None where the case's
    own speed applies."""
    from ..operation import KNOT
    cli_table = table is not None
    table = table if cli_table else of_case(case)
    given = [c for c in cells if c.get("speed_kn") is not None]
    if (command_line or cli_table) and given:
        LOG.warning("%s: its speed_kn column (%d rows) is overridden by %s", what, len(given),
                    "--froude-number" if command_line else "--speed-per-hs")
    out = []
    for c in cells:
        c = dict(c)
        if command_line:
            c.pop("speed_kn", None)     # the case's (command-line) speed
        elif table is not None and (cli_table or c.get("speed_kn") is None):
            c["speed_kn"] = table(c["Hs"]) / KNOT
        out.append(c)
    return out


def heading_weights(case) -> np.ndarray:
    """The probability of each database heading (``case.headings``) for a diagram row
    without a heading: ``operation.heading_weights``, else equal probability over the
    directions they stand for (module docstring)."""
    w = case.extra.get("heading_weights")
    if w is not None:
        return np.asarray(w, float)
    deg = [round(math.degrees(h) % 360.0, 9) for h in case.headings]
    w = [1.0 if d in (0.0, 180.0) or round((360.0 - d) % 360.0, 9) in deg else 2.0
         for d in deg]
    return np.asarray(w) / sum(w)


def spread_headings(cells, case) -> list:
    """The cells with every row without a ``heading_deg`` (``heading_given`` False) split
    over the case's headings with :func:`heading_weights` (probability x weight; named
    ``<name>_h<deg>``); a single heading of 180 deg keeps the cells as they are."""
    deg = [math.degrees(h) % 360.0 for h in case.headings]
    if len(deg) == 1:
        return [dict(c, heading_deg=deg[0]) if not c.get("heading_given", True) else c
                for c in cells]
    w = heading_weights(case)
    out = []
    for c in cells:
        if c.get("heading_given", True):
            out.append(c)
            continue
        out += [dict(c, heading_deg=d, weight=c["weight"] * wk, p=c["p"] * wk,
                     name=f"{c['name']}_h{d:g}") for d, wk in zip(deg, w) if wk > 0]
    return out
