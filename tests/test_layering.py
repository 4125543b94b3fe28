"""Imports point down the data flow: the package's import graph (function-level imports included) has no
cycle, the packages import in the order of the data flow, and the bottom package imports no heavy library."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import ROOT

PACKAGE = ROOT / "tampkit"
# Loaded by name (importlib / entry points), invisible to the import statements.
DYNAMIC = {"tampkit.plugins.manager": {"tampkit.plugins.builtins"}}

# The order of tampkit's packages and top-level modules, lowest first (docs/concepts.md#layers): a
# module may import its own package, and any unit of a lower tier; units of one tier do not import
# each other. The root package and the names kept for moved modules (tampkit.errors, tampkit.limits)
# belong to core.
ORDER: list[set[str]] = [
    {"core"},                                  # errors, limits, poses, boxes, state, feasibility types, plan types
    {"interrupts", "forked", "io", "composition"},   # signals, forked calls, atomic files, plain composition
    {"safe_yaml"},                             # bounded YAML (in a forked child)
    {"pddl", "world", "domain_pack"},          # the front end; scenes and pybullet worlds; shipped packs
    {"planning", "motion"},                    # task planners; IK and OMPL
    {"feasibility"},                           # the checkers and what makes the learned ones
    {"tamp"},                                  # problem assembly, interface, pipeline, solve
    {"strategies"},                            # IDTMP and its learning policy, replan
    {"config"},                                # the application's Hydra schema
    {"from_config"},                           # a composed config as calls of the plain-Python solve
    {"experiments"},                           # sweeps, datasets, training runs, reports
    {"plugins"},                               # hooks, the manager, the built-ins' registration
    {"api", "testing"},                        # load_problem and solve in plain Python; plugin authors' test helpers
    {"hydra_run"},                             # `tampkit run`
    {"cli"},                                   # every command
    {"reference", "__main__"},                 # the generated reference pages; python -m tampkit
]
ALIASES = {"tampkit": "core", "tampkit.errors": "core", "tampkit.limits": "core"}
# what the bottom package may never import (not even through a lower module)
HEAVY = ("pybullet", "z3", "pysmt", "torch", "omegaconf", "hydra", "unified_planning", "ompl", "matplotlib")


def _graph(root: Path = ROOT) -> dict[str, set[str]]:
    package = root / "tampkit"
    mods = {}
    for p in package.rglob("*.py"):
        name = ".".join(p.relative_to(root).with_suffix("").parts)
        mods[name.removesuffix(".__init__")] = p
    edges: dict[str, set[str]] = {m: set(DYNAMIC.get(m, ())) for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            edges[m] |= {n for n in names if n in mods and n != m}
    return edges


def _cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(edges[v]):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(edges):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


def unit(module: str) -> str:
    """The package or top-level module that a module belongs to (tampkit.world.scene -> world)."""
    if module in ALIASES:
        return ALIASES[module]
    return module.split(".")[1]


def tier(name: str) -> int:
    """The tier of a unit in ORDER (KeyError: a unit the order does not place)."""
    return next(i for i, t in enumerate(ORDER) if name in t)


def upward_imports(edges: dict[str, set[str]]) -> list[str]:
    """Every import from one unit into another that is not strictly lower in ORDER, as 'a -> b (why)'."""
    out = []
    for m, targets in sorted(edges.items()):
        for t in sorted(targets):
            a, b = unit(m), unit(t)
            if a == b:
                continue
            if tier(b) >= tier(a):
                why = "same tier" if tier(a) == tier(b) else f"{b} is above {a}"
                out.append(f"{m} -> {t} ({why})")
    return out


def _package_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    units: dict[str, set[str]] = {}
    for m, targets in edges.items():
        units.setdefault(unit(m), set()).update(unit(t) for t in targets if unit(t) != unit(m))
    for targets in list(units.values()):
        for t in targets:
            units.setdefault(t, set())
    return _cycle(units)


def test_no_import_cycles():
    cycle = _cycle(_graph())
    assert cycle is None, " -> ".join(cycle)


def test_the_cycle_detector_finds_a_planted_cycle():
    edges = _graph()
    edges["tampkit.config"].add("tampkit.plugins.manager")     # what config used to import
    assert _cycle(edges) is not None


def test_every_package_has_its_place_in_the_order():
    units = {unit(m) for m in _graph()}
    placed = set().union(*ORDER)
    assert units <= placed, f"not in ORDER: {sorted(units - placed)}"
    assert placed <= units, f"ORDER names what does not exist: {sorted(placed - units)}"


def test_packages_import_down_the_order():
    bad = upward_imports(_graph())
    assert not bad, "imports against the package order:\n" + "\n".join(bad)


def test_no_package_cycle():
    cycle = _package_cycle(_graph())
    assert cycle is None, " -> ".join(cycle)


def test_the_order_check_catches_a_planted_upward_import(tmp_path):
    """A copy of the package with one function-level import from core up into the world: caught, and named."""
    shutil.copytree(PACKAGE, tmp_path / "tampkit", ignore=shutil.ignore_patterns("__pycache__", "checkpoints",
                                                                                "assets"))
    pose = tmp_path / "tampkit" / "core" / "pose.py"
    pose.write_text(pose.read_text() + "\n\ndef _planted():\n    from tampkit.world.scene import load_scene\n"
                    "    return load_scene\n")
    assert not upward_imports(_graph())                            # the real package is clean
    bad = upward_imports(_graph(tmp_path))
    assert bad == ["tampkit.core.pose -> tampkit.world.scene (world is above core)"]
    # and an import between two packages of one tier, both ways round: a package cycle as well
    edges = _graph()
    edges["tampkit.world.scene"].add("tampkit.pddl.grounding")
    edges["tampkit.pddl.grounding"].add("tampkit.world.scene")
    assert len(upward_imports(edges)) == 2 and _package_cycle(edges) is not None


def test_core_imports_no_heavy_library():
    """Importing every module of tampkit.core (and the names kept for them) loads no engine, solver, torch or config library."""
    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
                     for p in (PACKAGE / "core").rglob("*.py"))
    modules += ["tampkit.errors", "tampkit.limits"]
    code = ("import sys, importlib\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            f"print(sorted(h for h in {HEAVY!r} if h in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
    # statically too: core's own imports stay inside core (function-level imports included)
    for m, targets in _graph().items():
        if m.startswith("tampkit.core"):
            assert all(t.startswith("tampkit.core") for t in targets), (m, targets)
