"""Running one function in a forked child: isolated from this process's state, and stoppable.

Two kinds of work use it: a sweep's run, so that every run starts from the same heap, and reading
a large scene file, whose C parser neither a time-limit check nor the alarm can reach. The child
shares this process's memory copy-on-write, so it costs milliseconds; its answer comes back
through a pipe. The child ends at SIGTERM or SIGINT (it writes nothing), from the moment it exists;
the parent, which holds what must be kept, turns its own signals and such an end of the child into
an interrupt, and kills the child on the way out. A parent
that is killed outright (SIGKILL) takes the child with it: the kernel ends the child then.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from typing import Any, Callable

from tampkit.core.errors import InputError, TampkitError
from tampkit.core.limits import LimitReached, TimeLimitOverrun


_PR_SET_PDEATHSIG = 1          # linux/prctl.h
_STOP = {signal.SIGINT, signal.SIGTERM}


def _die_with(parent: int) -> None:
    """End this (forked) process when its parent ends, however it ends: a SIGKILLed sweep must not
    leave its run working on until that run's own time limit, holding the run folder's lock."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:     # the parent died before the request was made
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass

    def watch() -> None:                       # elsewhere: the parent is polled
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="tampkit-parent-watch", daemon=True).start()


class ChildFailed(RuntimeError):
    """A bug in the child's work: its message, and the child's traceback as remote_traceback."""

    def __init__(self, message: str, remote_traceback: str = ""):
        super().__init__(message)
        self.remote_traceback = remote_traceback


def can_fork() -> bool:
    """Whether this platform can fork (not Windows)."""
    return "fork" in mp.get_all_start_methods()


def run_forked(fn: Callable[[], Any], timeout: float | None = None, what: str = "a child process") -> Any:
    """fn() run in a forked child: its value, or its tampkit error / KeyboardInterrupt raised again here.

    timeout: seconds to wait; past them the child is killed and TimeoutError raised. A limit the
    child reached comes back as LimitReached, a child killed from outside as a TampkitError, and a
    crash (a bug) as a RuntimeError naming what (the child's work).
    """
    ctx = mp.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    parent = os.getpid()

    def child() -> None:
        # SIGINT and SIGTERM are blocked from before the fork until here: one that came earlier (in
        # multiprocessing's start-up, or in an at-fork hook, where Python ignores exceptions) would
        # have ended the child with a traceback or been lost. Now both end it at once, also inside
        # C code, and the parent, which sees how it ended, raises the interrupt.
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        _die_with(parent)
        try:
            send.send(("ok", fn()))
        except InputError as exc:
            send.send(("input", (exc.detail, exc.source, exc.line, exc.column)))
        except (LimitReached, TimeLimitOverrun) as exc:
            send.send(("limit", str(exc)))
        except TampkitError as exc:
            send.send(("tampkit", str(exc)))
        except KeyboardInterrupt:
            send.send(("interrupt", None))
        except BaseException as exc:     # noqa: BLE001 - reported to the parent, which raises
            import traceback

            send.send(("crash", (f"{type(exc).__name__}: {exc}", traceback.format_exc())))

    proc = ctx.Process(target=child, daemon=True)
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP)
    try:
        proc.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    send.close()
    try:
        if timeout is not None and not receive.poll(max(timeout, 0.0)):
            raise TimeoutError(f"{what} did not finish within {timeout:g} s")
        try:
            kind, value = receive.recv()
        except EOFError:
            proc.join()
            if proc.exitcode in (-signal.SIGINT, -signal.SIGTERM):
                raise KeyboardInterrupt from None      # killed like this process: an interrupt
            # killed from outside (the kernel's out-of-memory killer, a kill -9): no answer to report
            raise TampkitError(f"{what} died (exit status {proc.exitcode}; out of memory?)") from None
    finally:
        # an interrupt, a timeout or a crash while the child works: it is abandoned. A child busy
        # inside z3 or OMPL may not see a signal until that call returns, so it is killed.
        if proc.is_alive():
            proc.kill()
        proc.join()
        receive.close()
    if kind == "input":
        message, source, line, column = value
        raise InputError(message, source=source, line=line, column=column)
    if kind == "limit":
        raise LimitReached(value)
    if kind == "tampkit":
        raise TampkitError(value)
    if kind == "interrupt":
        raise KeyboardInterrupt
    if kind == "crash":
        raise ChildFailed(f"{what} failed: {value[0]}", value[1])
    return value
