"""Shared fixtures: paths of the shipped domains and a runner for the `tampkit` command."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains"
CLASSICAL = DOMAINS / "classical"
DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(Path(__file__).resolve().parent))   # tests/oracle.py


@dataclass
class Completed:
    returncode: int
    stdout: str
    stderr: str


# Commands run in a process of their own even by default: `run` is Hydra's main (it reads sys.argv,
# configures logging, may change directory and fork workers), and a changed environment (a plugin
# on PYTHONPATH, TAMPKIT_* variables) must be seen by a fresh plugin registry.
SUBPROCESS_COMMANDS = {"run"}


def run_tampkit(*args: str, cwd: str | Path | None = None, timeout: float = 600,
                env: dict | None = None, process: bool | None = None) -> Completed:
    """Run `tampkit ARGS` from cwd and return its exit status and output.

    In this process by default (the CLI's main with argv, stdout and stderr captured, cwd and the
    environment restored after): the same code as the console script but for the interpreter's
    start and exit, which the subprocess smoke tests keep covering. process=True, a changed env, or
    a command in SUBPROCESS_COMMANDS runs `python -m tampkit ARGS` as a user would.
    """
    if process is None:
        process = bool(env) or (bool(args) and args[0] in SUBPROCESS_COMMANDS)
    return (_in_subprocess if process else _in_process)(list(args), cwd, timeout, env)


def _in_subprocess(args: list[str], cwd, timeout: float, env: dict | None) -> Completed:
    e = dict(os.environ)
    e.update(env or {})
    p = subprocess.run([sys.executable, "-m", "tampkit", *args], cwd=cwd, capture_output=True,
                       text=True, timeout=timeout, env=e)
    # OMPL's bindings print harmless "nanobind: leaked ..." lines at exit.
    err = "\n".join(l for l in p.stderr.splitlines() if "nanobind" not in l and "leak" not in l)
    return Completed(p.returncode, p.stdout, err)


def _in_process(args: list[str], cwd, timeout: float, env: dict | None) -> Completed:
    """main(args) here: an exception escaping it is what the interpreter would print, exit 1."""
    import contextlib
    import io
    import signal
    import traceback

    from tampkit.cli import main

    out, err = io.StringIO(), io.StringIO()
    old_cwd, old_env = os.getcwd(), dict(os.environ)
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(args)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            except Exception:           # noqa: BLE001 - what the interpreter does with it
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(old_cwd)
        os.environ.clear()
        os.environ.update(old_env)
        for s, h in handlers.items():
            signal.signal(s, h)
    return Completed(int(code), out.getvalue(), err.getvalue())


def as_from_a_terminal() -> None:
    """preexec_fn for a child that must start as one started from a shell would: SIGINT and SIGTERM
    at their defaults and unblocked, whatever this worker's own dispositions and mask are (both are
    inherited across exec, and xdist workers and the code under test may have changed them)."""
    import signal

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


@pytest.fixture(autouse=True)
def _signal_dispositions_restored():
    """Each test leaves SIGINT and SIGTERM as it found them.

    A test that calls tampkit's main() in this process (directly, not through run_tampkit) ends
    with the CLI ignoring both signals once the outcome is known (cli._exit). An ignored SIGINT
    is inherited by every process this worker starts later, and a Python child keeps it ignored,
    so a later test's Ctrl-C would never reach its tampkit (the interrupted-sweep tests).
    """
    import signal

    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, set())
    yield
    for s, h in saved.items():
        if h is not None:
            signal.signal(s, h)
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@pytest.fixture
def tampkit_cli(tmp_path):
    """Run the CLI from a temporary directory (not the checkout); in this process unless it must not be."""
    def run(*args: str, **kw) -> Completed:
        kw.setdefault("cwd", tmp_path)
        return run_tampkit(*args, **kw)
    return run


@pytest.fixture
def tampkit_process(tmp_path):
    """Run `python -m tampkit` as a process of its own (the smoke tests of start-up and exit)."""
    def run(*args: str, **kw) -> Completed:
        kw.setdefault("cwd", tmp_path)
        return run_tampkit(*args, process=True, **kw)
    return run


def classical_problems(include_unsolvable: bool = False) -> list[tuple[str, Path, Path]]:
    """(domain name, domain file, problem file) of every classical test problem."""
    out = []
    for dom in sorted(CLASSICAL.glob("*/domain.pddl")):
        for prob in sorted(dom.parent.glob("*.pddl")):
            if prob.name == "domain.pddl":
                continue
            if prob.name.startswith("unsolvable") != include_unsolvable:
                continue
            out.append((dom.parent.name, dom, prob))
    return out


def reachable_states(task, limit: int) -> list[frozenset[int]]:
    """States of a ground task reachable from its initial state, breadth first, until limit are found."""
    from collections import deque

    seen, frontier = {task.init}, deque([task.init])
    order = [task.init]
    while frontier and len(seen) < limit:
        s = frontier.popleft()
        for a in task.actions:
            if task.applicable(a, s):
                n = task.apply(a, s)
                if n not in seen:
                    seen.add(n)
                    order.append(n)
                    frontier.append(n)
    return order
