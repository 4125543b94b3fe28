"""The limits of one solve: the time limit, one object that every phase consults, and size limits.

`time_limit` bounds the whole solve, not only the search: parsing, discretising, grounding, the
mutex pass, loading the scene into each checker, the task planner and every motion query. A
`Deadline` is the `time.perf_counter()` value to stop at. It is a float, so the strategy interface
(`strategy.solve(problem, pipeline, deadline)`) compares it with the clock as before, and it carries
`check(phase)`, which raises `TimeLimitReached` once the time is up.

Code deep in a phase (the grounder, the discretiser, the scene loader) takes no deadline argument:
`solving(deadline)` makes it the current one for the call's duration and `check(phase)` consults
it. Long loops call `check` once per outer step, so a phase overruns the limit by one step at most.
A phase that never calls `check` (a library's long loop) is interrupted all the same: in the main
thread, `solving` also sets an alarm a little after the deadline (`OVERRUN_GRACE`) that raises
`TimeLimitOverrun`, a BaseException like KeyboardInterrupt, so that no `except Exception` on the
way can mistake it for an answer. The solve turns both into "no plan within the limits" (exit
status 1), naming the phase that was cut short.

Size limits (`max_locations`, `max_ground_actions`) refuse an input before its memory is spent:
placements are counted before they are made, ground actions as they are made, and the message
says how many, the limit and the setting to raise (`SizeLimitReached`, also exit status 1).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from contextlib import contextmanager
from contextvars import ContextVar, Token
from dataclasses import dataclass
from typing import Iterator

from tampkit.core.errors import TampkitError


class LimitReached(TampkitError):
    """A limit of the settings cut the solve short: no plan within the limits (exit status 1)."""


class TimeLimitReached(LimitReached):
    """time_limit passed during a phase (parsing, grounding, ...): no plan within the limits."""

    def __init__(self, phase: str, limit: float):
        self.phase, self.limit = phase, limit
        super().__init__(f"time limit ({limit:g} s) reached while {phase}")


class TimeLimitOverrun(BaseException):
    """The alarm after the deadline: a phase ran on without calling check() (see the module docstring)."""

    def __init__(self, phase: str, limit: float):
        self.phase, self.limit = phase, limit
        super().__init__(f"time limit ({limit:g} s) reached while {phase}")


# seconds after the deadline before the alarm interrupts a phase that has not checked it: the
# cooperative checks come first; the alarm is the backstop that bounds wall time regardless
OVERRUN_GRACE = 0.5


class SizeLimitReached(LimitReached):
    """An input would grow past a size limit (placements, ground actions): no plan within the limits.

    Refused before the memory is spent; the message says how big, the limit and the setting to raise.
    """


class Deadline(float):
    """A time.perf_counter() value to stop at, with the limit it came from (seconds)."""

    limit: float

    def __new__(cls, limit: float, start: float | None = None) -> "Deadline":
        start = time.perf_counter() if start is None else start
        self = super().__new__(cls, start + limit if math.isfinite(limit) else math.inf)
        self.limit = float(limit)
        return self

    def remaining(self) -> float:
        """Seconds left (negative once passed)."""
        return float(self) - time.perf_counter()

    def check(self, phase: str) -> None:
        """Raise TimeLimitReached(phase) once the time is up."""
        _PHASE[0] = phase
        if time.perf_counter() >= float(self):
            raise TimeLimitReached(phase, self.limit)


_CURRENT: ContextVar[Deadline | None] = ContextVar("tampkit_deadline", default=None)
_SIZES: ContextVar["SizeLimits | None"] = ContextVar("tampkit_sizes", default=None)


@contextmanager
def solving(deadline: Deadline, size_limits: "SizeLimits | None" = None) -> Iterator[Deadline]:
    """Make deadline (and size_limits) the current ones (what check(), remaining(), sizes() consult).

    In the main thread, an alarm OVERRUN_GRACE seconds after the deadline interrupts whatever
    still runs (TimeLimitOverrun). Nested calls keep the outer alarm.
    """
    token = _CURRENT.set(deadline)
    stoken = _SIZES.set(size_limits)
    alarm = token.old_value in (None, Token.MISSING) and _can_alarm(deadline)
    if alarm:
        previous = signal.signal(signal.SIGALRM, _overrun)
        _ARMED[0] = True
        signal.setitimer(signal.ITIMER_REAL, max(deadline.remaining(), 0.0) + OVERRUN_GRACE)
    try:
        yield deadline
    finally:
        try:
            if alarm:
                # disarmed before anything else: an alarm arriving now is ignored, not raised
                # inside this cleanup (which would skip the resets below)
                _ARMED[0] = False
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)
        finally:
            _SIZES.reset(stoken)
            _CURRENT.reset(token)


# seconds: a deadline further away needs no alarm (and setitimer cannot take 1e300 s)
_LONGEST_ALARM = 1e8


def _can_alarm(deadline: Deadline) -> bool:
    return (math.isfinite(float(deadline)) and deadline.remaining() < _LONGEST_ALARM and hasattr(signal, "setitimer")
            and threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, signal.SIG_IGN, None))


def _overrun(signum, frame) -> None:
    if not _ARMED[0]:
        return
    _ARMED[0] = False           # one alarm, one interrupt: the cleanup it starts runs undisturbed
    d = _CURRENT.get()
    raise TimeLimitOverrun(_PHASE[0], d.limit if d is not None else math.nan)


_PHASE = ["starting"]       # the last phase that called check(): what an alarm names
_ARMED = [False]            # whether the alarm may still raise (main thread only: one at a time)


def current() -> Deadline | None:
    """The current deadline, or None outside a solve."""
    return _CURRENT.get()


def check(phase: str) -> None:
    """Raise TimeLimitReached(phase) if the current deadline has passed (no-op outside a solve)."""
    d = _CURRENT.get()
    if d is None:
        _PHASE[0] = phase
    else:
        d.check(phase)


def sizes() -> "SizeLimits":
    """The current size limits (the defaults outside a solve)."""
    return _SIZES.get() or SizeLimits()


def mark(phase: str) -> None:
    """Record the phase now running (what the alarm names) without checking the time."""
    _PHASE[0] = phase


def remaining(default: float = math.inf) -> float:
    """Seconds left before the current deadline (default outside a solve)."""
    d = _CURRENT.get()
    return default if d is None else float(d) - time.perf_counter()


@dataclass(frozen=True)
class SizeLimits:
    """How large a problem may grow before it is refused (the settings max_locations, max_ground_actions)."""

    locations: int = 100_000
    ground_actions: int = 1_000_000

    def refuse_locations(self, count: float, why: str) -> None:
        """Raise SizeLimitReached if count placements exceed the limit (why: what makes so many)."""
        if count > self.locations:
            many = f"{count:,.0f}" if math.isfinite(count) else "infinitely many"
            raise SizeLimitReached(f"{why} makes {many} locations, more than max_locations={self.locations:,} "
                                   "(each becomes a PDDL object with its facts and ground actions); "
                                   "coarsen the resolution or raise max_locations")

    def refuse_ground_actions(self, count: int) -> None:
        """Raise SizeLimitReached once grounding has made more than the limit's ground actions."""
        if count > self.ground_actions:
            raise SizeLimitReached(f"grounding made more than max_ground_actions={self.ground_actions:,} ground "
                                   "actions (about 1 kB of memory each while grounding, more once encoded) and was stopped; "
                                   "raise max_ground_actions, or shrink the problem (objects, locations)")
