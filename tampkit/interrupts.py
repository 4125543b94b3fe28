"""SIGTERM takes Ctrl-C's path (KeyboardInterrupt, exit status 130), also while C code runs.

A Python signal handler runs only between bytecodes. Inside a long C call (z3's check) a SIGINT or
a SIGTERM from a scheduler would therefore wait until the call returns, seconds later. Python's
C-level handler writes the signal number to a wakeup file descriptor at once, however, so
`install()` starts a watcher thread that reads it and cancels the C calls registered with
`cancellable(...)` (z3's interrupt is made to be called from another thread). The call returns, and
the Python handler raises KeyboardInterrupt as usual. The time limit's alarm (SIGALRM, see
tampkit.core.limits) cancels them the same way.

z3 can catch SIGINT itself during a check and cancel it, but one that comes after the check last
looks at its limits is spent there: the check answers as usual, and no handler of ours sees the
signal. So where a SIGINT already ends a C call without z3 (the watcher here, or the default
disposition, under which the kernel ends the process), or is ignored, the planner asks z3 not to
take it (`z3_takes_sigint()`).
"""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager
from typing import Callable, Iterator

_CANCEL: dict[int, Callable[[], None]] = {}      # what the watcher calls on SIGTERM, by registration
_LOCK = threading.Lock()
_TERMINATED = threading.Event()                   # the watcher saw a SIGINT or SIGTERM (z3 then says only "canceled")
_REQUESTED = threading.Event()                    # a SIGINT or SIGTERM arrived: the command must stop
_INSTALLED = False


def _raise_interrupt(signum, frame) -> None:
    # remembered as well as raised: a KeyboardInterrupt that lands in a finalizer (a __del__ run
    # by the garbage collector) is printed and swallowed by Python, and the work would go on
    _REQUESTED.set()
    raise KeyboardInterrupt


def _remember(signum, frame) -> None:
    _REQUESTED.set()


def settle() -> None:
    """The command's work is over: a Ctrl-C or SIGTERM from now on is remembered, not raised, so that
    it cannot surface as a traceback in an exit handler (torch's, logging's) while Python shuts down,
    and the exit status stays the finished command's. install() makes them raise again."""
    if threading.current_thread() is not threading.main_thread():
        return
    for sig in (signal.SIGTERM, signal.SIGINT):
        if signal.getsignal(sig) is _raise_interrupt:
            signal.signal(sig, _remember)


def requested() -> bool:
    """Whether Ctrl-C or SIGTERM has arrived since install(): checked before a result is recorded."""
    return _REQUESTED.is_set()


def install() -> None:
    """Make SIGTERM raise KeyboardInterrupt, and cancel the registered C calls at once (main thread only)."""
    global _INSTALLED
    if threading.current_thread() is not threading.main_thread():
        return                        # tampkit called from a library's thread: signals are its business
    signal.signal(signal.SIGTERM, _raise_interrupt)
    if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, _raise_interrupt, _remember):
        signal.signal(signal.SIGINT, _raise_interrupt)    # (an ignored SIGINT, `nohup`, stays ignored)
    _TERMINATED.clear()               # a new command: an earlier signal (in-process callers) is past
    _REQUESTED.clear()
    if _INSTALLED:
        return
    read, write = os.pipe()
    os.set_blocking(write, False)
    other = signal.set_wakeup_fd(write, warn_on_full_buffer=False)
    if other != -1:
        signal.set_wakeup_fd(other)   # someone else's (an event loop): theirs stays, the plain handler only
        os.close(read)
        os.close(write)
        return
    _INSTALLED = True
    threading.Thread(target=_watch, args=(read,), name="tampkit-sigterm", daemon=True).start()
    # a forked child (a sweep's run) has no watcher thread: it must not keep the wakeup pipe
    os.register_at_fork(after_in_child=_forget)


def _watch(read: int) -> None:
    while True:
        data = os.read(read, 512)
        if not data:
            return
        stop = signal.SIGTERM in data or signal.SIGINT in data
        if stop or signal.SIGALRM in data:
            # SIGALRM: the time limit's alarm (tampkit.core.limits), which a C call would also outlast
            if stop:
                _TERMINATED.set()
            with _LOCK:
                cancels = list(_CANCEL.values())
            for cancel in cancels:
                try:
                    cancel()
                except Exception:     # noqa: BLE001 - a finished call; the handler still raises
                    pass


def _forget() -> None:
    global _INSTALLED
    _INSTALLED = False
    _TERMINATED.clear()
    _REQUESTED.clear()
    try:
        signal.set_wakeup_fd(-1)
    except ValueError:
        pass
    _CANCEL.clear()


def terminated() -> bool:
    """Whether a SIGINT or SIGTERM has reached the watcher: a call that answers "canceled" was
    cancelled by it (not by a limit)."""
    return _TERMINATED.is_set()


def z3_takes_sigint() -> bool:
    """Whether z3 should catch SIGINT itself during a check: only where a handler waits for it that no
    watcher here serves (Python's default, a library caller's own, one not installed from Python).
    Not where SIGINT is ignored, at its default disposition (the kernel ends the process at once: a
    sweep's forked run) or under install()'s watcher, which cancels the check (the CLI)."""
    handler = signal.getsignal(signal.SIGINT)
    if handler in (signal.SIG_IGN, signal.SIG_DFL):
        return False
    served = _INSTALLED and handler in (_raise_interrupt, _remember)
    return not (served and threading.current_thread() is threading.main_thread())


@contextmanager
def cancellable(cancel: Callable[[], None]) -> Iterator[None]:
    """Within the block, a SIGTERM calls cancel() (from another thread) to end a long C call early."""
    key = id(cancel)
    with _LOCK:
        _CANCEL[key] = cancel
    try:
        yield
    finally:
        with _LOCK:
            _CANCEL.pop(key, None)
