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


def run_tampkit(*args: str, cwd: str | Path | None = None, timeout: float = 600,
                env: dict | None = None) -> Completed:
    """Run `python -m tampkit ARGS` as a user would, from cwd (default: a temp dir)."""
    e = dict(os.environ)
    e.update(env or {})
    p = subprocess.run([sys.executable, "-m", "tampkit", *args], cwd=cwd, capture_output=True,
                       text=True, timeout=timeout, env=e)
    # OMPL's bindings print harmless "nanobind: leaked ..." lines at exit.
    err = "\n".join(l for l in p.stderr.splitlines() if "nanobind" not in l and "leak" not in l)
    return Completed(p.returncode, p.stdout, err)


@pytest.fixture
def tampkit_cli(tmp_path):
    """Run the CLI from a temporary directory (not the checkout)."""
    def run(*args: str, **kw) -> Completed:
        kw.setdefault("cwd", tmp_path)
        return run_tampkit(*args, **kw)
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
