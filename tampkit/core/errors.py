"""Errors that the command line maps to exit statuses (2: bad input, 1: no plan, 70: a bug)."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator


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


class PluginError(Exception):
    """An unexpected exception inside a plugin (a checker, a strategy), or a broken promise of one: its bug.

    Not a TampkitError: the command line reports it as an internal error (exit status 70), naming
    the plugin and the distribution that registered it; a wrapped exception is its __cause__.
    """

    def __init__(self, kind: str, name: str, distribution: str | None, problem: str):
        self.kind, self.name, self.distribution = kind, name, distribution
        where = f"{kind} {name!r}" + (f" (from {distribution})" if distribution else "")
        super().__init__(f"{where} {problem}")

    @classmethod
    def raised(cls, kind: str, name: str, distribution: str | None, exc: BaseException,
               during: str = "") -> "PluginError":
        """The error that names the plugin whose code raised exc (during: what it was doing)."""
        text = f"raised {type(exc).__name__}" + (f" while {during}" if during else "") + (f": {exc}" if str(exc) else "")
        return cls(kind, name, distribution, text)


@contextmanager
def blame(kind: str, name: str, distribution: str | None, during: str = "") -> Iterator[None]:
    """Run a plugin's code: an exception that is not one of tampkit's own becomes a PluginError naming it."""
    try:
        yield
    except (TampkitError, PluginError):
        raise
    except Exception as exc:
        raise PluginError.raised(kind, name, distribution, exc, during) from exc


def brief(value: object, limit: int = 80) -> str:
    """A repr of user data short enough for a message: bounded work and length, whatever the value's size.

    Messages quote what the user wrote; a value may be huge (a long list, or a YAML alias that
    stands for megabytes), and a plain repr would build all of it first.
    """
    import reprlib

    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 3, 8, 8, 6, 6
    r.maxstring, r.maxother, r.maxlong = limit, limit, 40
    text = r.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."
