"""A command imports what it uses: the heavy modules each kind of command may import, checked at its exit.

Each command runs as a whole process (`python -m tampkit ...`, its own exit path included); an
atexit hook, which tampkit's exit still runs, records which of the heavy top-level packages were
imported. Timings are benchmarks/startup.py's business; this is about what gets imported at all.
"""

from __future__ import annotations

import json
import subprocess
import sys

from pathlib import Path

import pytest

HEAVY = ("torch", "pybullet", "ompl", "matplotlib", "viser", "scipy", "ConfigSpace", "networkx", "numpy", "hydra",
         "omegaconf", "z3", "pysmt", "unified_planning", "jsonschema", "PIL", "safetensors")

PROBE = """
import atexit, json, runpy, sys
heavy = json.loads(sys.argv[1])
out = sys.argv[2]
def record():
    with open(out, "w") as f:
        json.dump(sorted(m for m in heavy if m in sys.modules), f)
atexit.register(record)
sys.argv = ["tampkit", *sys.argv[3:]]
runpy.run_module("tampkit", run_name="__main__")
"""

GEOMETRY = {"pybullet", "ompl", "numpy"}
# a solve or a check composes its settings without Hydra (tampkit.composition); bad input may ask Hydra
# for the wording of the error
SOLVING = {"omegaconf", "z3", "pysmt", "unified_planning", "numpy"}
CASES = [
    # (what kind of command, its arguments, the heavy packages it may import, its exit status)
    ("usage", ["--help"], set(), 0),
    ("a command's help", ["help", "solve"], set(), 0),
    ("a command's --help", ["solve", "--help"], set(), 0),
    ("listing the plugins", ["plugins"], {"omegaconf", "hydra"}, 0),
    ("a symbolic solve", ["solve", "blocksworld", "p01"], SOLVING, 0),
    ("a geometric solve", ["solve", "unpack", "resolution=0.1", "max_horizon=2"], SOLVING | GEOMETRY, 1),
    ("a learned screen's check", ["check", "unpack", "(pick-up red region1_0_-1 pz)", "resolution=0.1",
                                  "feasibility=nfc"], SOLVING | GEOMETRY | {"safetensors"}, 0),
    ("bad input", ["solve", "blocksworld", "p01", "seed=x"], {"hydra", "omegaconf"}, 2),
]


def imported_by(args: list[str], tmp_path) -> tuple[set[str], subprocess.CompletedProcess]:
    """The heavy packages `tampkit ARGS` imported, and the finished process."""
    out = tmp_path / "modules.json"
    p = subprocess.run([sys.executable, "-c", PROBE, json.dumps(HEAVY), str(out), *args], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert out.is_file(), p.stderr[-3000:]
    return set(json.loads(out.read_text())), p


@pytest.mark.parametrize("kind,args,allowed,status", CASES, ids=[c[0] for c in CASES])
def test_a_command_imports_only_what_it_uses(tmp_path, kind, args, allowed, status):
    got, p = imported_by(args, tmp_path)
    assert p.returncode == status, p.stderr[-3000:]
    assert got <= allowed, f"{kind} (tampkit {' '.join(args)}) imported {sorted(got - allowed)}"


def test_every_commands_help_imports_nothing_heavy(tmp_path):
    code = ("import contextlib, io, json, sys; from tampkit.cli import COMMANDS, main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    codes = [main([c, '--help']) for c in COMMANDS]\n"
            f"print(json.dumps([codes, sorted(m for m in {list(HEAVY)!r} if m in sys.modules)]))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    codes, heavy = json.loads(p.stdout)
    assert set(codes) == {0} and heavy == []


def test_no_command_pays_for_unified_plannings_configspace(tmp_path):
    """unified-planning's engines come without ConfigSpace (SciPy); ConfigSpace itself still works after."""
    code = ("import sys; from tampkit.pddl.engines import import_engines; import_engines(); "
            "assert 'ConfigSpace' not in sys.modules and 'scipy' not in sys.modules; "
            "from unified_planning.engines.engine import Engine, ConfigurationSpace as Deferred; "
            "space = Engine.get_configuration_space(); import ConfigSpace; "
            "assert isinstance(space, ConfigSpace.ConfigurationSpace) and isinstance(space, Deferred); "
            "assert sys.modules['ConfigSpace'] is ConfigSpace and hasattr(ConfigSpace, 'CategoricalHyperparameter'); "
            "print('ok')")
    _prints_ok(code)


def test_no_command_pays_for_unified_plannings_networkx(tmp_path):
    """unified-planning comes without networkx; its graph functions still work, on real networkx graphs."""
    root = Path(__file__).resolve().parent.parent / "domains" / "classical" / "blocksworld"
    code = ("import sys; from tampkit.pddl.engines import import_engines; import_engines(); "
            "assert 'networkx' not in sys.modules; "
            "from tampkit.pddl.reader import read_problem; "
            f"p = read_problem({str(root / 'domain.pddl')!r}, {str(root / 'p01.pddl')!r}); "
            "assert 'networkx' not in sys.modules; "
            "from unified_planning.plans import SequentialPlan, ActionInstance, PlanKind; "
            "A, B = p.object('a'), p.object('b'); "
            "plan = SequentialPlan([ActionInstance(p.action('pick-up'), [A]), ActionInstance(p.action('stack'), [A, B])]); "
            "order = plan.convert_to(PlanKind.PARTIAL_ORDER_PLAN, p); "
            "from unified_planning.model.problem import generate_causal_graph; graph, _ = generate_causal_graph(p); "
            "import networkx; "
            "assert type(order._graph) is networkx.DiGraph and type(graph) is networkx.DiGraph; "
            "assert isinstance(graph, sys.modules['unified_planning.model.problem'].nx.DiGraph); "
            "assert sys.modules['networkx'] is networkx and len(list(order.all_sequential_plans())) == 1; "
            "print('ok')")
    _prints_ok(code)


def test_the_test_would_see_a_heavy_import(tmp_path):
    """The probe is not blind: a command that uses pybullet is seen importing it."""
    got, p = imported_by(["solve", "unpack", "resolution=0.1", "max_horizon=2"], tmp_path)
    assert "pybullet" in got and "ompl" in got, (got, p.stderr[-2000:])


def _prints_ok(code: str) -> None:
    """Run code in a fresh interpreter; it must exit 0 having printed "ok"."""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr[-3000:]
