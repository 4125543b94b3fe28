"""Errors that the command line maps to exit statuses (2: bad input, 1: no plan)."""

from __future__ import annotations


class TampkitError(Exception):
    """Base class of tampkit's own errors."""


class InputError(TampkitError):
    """Bad input (PDDL, scene, override, checkpoint, dataset, plan document): exit status 2.

    The message names the file (and line) or the key, and what is wrong with it.
    """

    def __init__(self, message: str, *, source: str | None = None, line: int | None = None,
                 column: int | None = None):
        self.source = source
        self.line = line
        self.column = column
        where = ""
        if source is not None:
            where = str(source)
            if line is not None:
                where += f":{line}"
                if column is not None:
                    where += f":{column}"
            where += ": "
        super().__init__(where + message)
        self.detail = message


class UnsupportedFeature(InputError):
    """The problem uses a PDDL feature that no part of the front end supports."""
