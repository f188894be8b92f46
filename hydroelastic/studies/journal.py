"""The journal of a study: every finished point on disk as soon as it finishes.

A sweep (RAO points, sea states, coupling-study cells, convergence rows)
appends one JSON line per finished point to ``<out>/<name>.jsonl`` and
flushes it to disk, so an interrupted study keeps every finished point.
``--resume`` on the same ``--out`` reads the journal back and runs only the
points that are not in it; the final files are then the same as those of an
uninterrupted run (JSON keeps floats to the last digit).

Each line is ``{"key": <the point's parameters>, "row": <its result>}``.  The
key holds everything the point depends on (the case's key, the structure, the
wave, the step, the scheme...), so a journal of another study in the same
folder is never mistaken for this one: its points simply do not match.  A line
cut short by a kill is ignored.
"""
from __future__ import annotations

import json
import logging
import os
from pathlib import Path

LOG = logging.getLogger(__name__)


def point_key(**parameters) -> str:
    """The canonical text of a point's parameters."""
    return json.dumps(parameters, sort_keys=True, default=str)


class Journal:
    """Append-only record of the finished points of one study.

    Parameters
    ----------
    path : path
        The ``.jsonl`` file.
    resume : bool
        Read the points already there; without it an existing journal is
        replaced (a fresh study).
    """

    def __init__(self, path, resume: bool = False):
        self.path = Path(path)
        self.done: dict = {}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.path.is_file():
            self.done = self._read()
            LOG.info("resume: %d finished point(s) in %s", len(self.done), self.path)
        elif self.path.exists():
            self.path.unlink()

    def _read(self) -> dict:
        done = {}
        with self.path.open(encoding="utf-8") as fh:
            for n, line in enumerate(fh, 1):
                try:
                    item = json.loads(line)
                    done[item["key"]] = item["row"]
                except (ValueError, KeyError, TypeError):
                    LOG.warning("%s line %d is incomplete (an interrupted write): ignored",
                                self.path, n)
        return done

    def get(self, key: str):
        return self.done.get(key)

    def append(self, key: str, row: dict) -> None:
        """Add a finished point and force it to disk."""
        line = json.dumps({"key": key, "row": row}, default=_plain) + "\n"
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
        self.done[key] = row


def _plain(value):
    """numpy scalars and arrays in a JSON line."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to a study journal")
