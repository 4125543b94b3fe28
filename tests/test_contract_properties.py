"""The input contract as a property: whatever a PDDL file, a scene, an override or a plan document is
mutated into, tampkit answers with exit status 0, 1 or 2, never a traceback, never a half-written
output, and within a bounded time.

Inputs start valid (gripper p01, the Unpack pack, a solved Unpack plan document) and are mutated by
hypothesis: slices deleted or repeated, tokens replaced by hostile ones (nan, inf, 1e308, aliases,
brackets), characters inserted, JSON values swapped for others. The examples are derandomised, so
a failure found here is found again on every run.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import time
import uuid
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from conftest import CLASSICAL, DOMAINS  # noqa: E402
from tampkit.cli import main  # noqa: E402

HOSTILE = ["nan", "inf", "-inf", "-1", "0", "1e308", "1e-300", "", "yes", "null", "[", "]", "(", ")", "{", "}",
           "*a", "&a", "!!python/object:os.system", "'", '"', "?x", "- ", ":", "é", "\\x00", "3.5", "[1, 2]",
           "(and)", "(not", "-", "ball1", "room", "rooma", "object", "location", "region1"]
CHARS = "()[]{}:-*&!%\"'\n\t é#,?"
MAX_SECONDS = 60.0                  # per example: time_limit is 10 s; start-up, checks and replay on top


def _run(argv: list[str]) -> tuple[int, str, str, float]:
    """Run the CLI in this process; an exception escaping main() fails the test (a traceback)."""
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def _assert_contract(rc: int, out: str, err: str, wall: float, folder: Path, outputs: list[Path]) -> None:
    assert rc in (0, 1, 2), (rc, out[-2000:], err[-2000:])
    assert "Traceback" not in err and "Traceback" not in out, err[-3000:]
    if rc == 2:
        assert err.strip(), "exit 2 needs a message"
    assert wall < MAX_SECONDS, f"took {wall:.1f} s"
    for p in outputs:                # nothing half-written: absent, or complete
        if p.exists():
            json.loads(p.read_text())
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".") or p.suffix in (".tmp", ".part")]
    assert not leftovers, leftovers


@st.composite
def mutated_text(draw, text: str) -> str:
    """text with one to three mutations."""
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "repeat", "token", "insert", "truncate"]))
        n = len(text)
        if n == 0:
            break
        i = draw(st.integers(0, n - 1))
        j = min(n, i + draw(st.integers(1, 80)))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "repeat":
            text = text[:j] + text[i:j] * draw(st.integers(1, 20)) + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.text(alphabet=CHARS, min_size=1, max_size=4)) + text[i:]
        elif op == "truncate":
            text = text[:i]
        else:
            tokens = list(re.finditer(r"[^\s()\[\]{},:]+", text))
            if tokens:
                m = tokens[draw(st.integers(0, len(tokens) - 1))]
                text = text[:m.start()] + draw(st.sampled_from(HOSTILE)) + text[m.end():]
    return text


def _folder(root: Path) -> Path:
    d = root / uuid.uuid4().hex[:8]
    d.mkdir()
    return d


SETTINGS = dict(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                       HealthCheck.data_too_large])

DOMAIN_TEXT = (CLASSICAL / "gripper" / "domain.pddl").read_text()
PROBLEM_TEXT = (CLASSICAL / "gripper" / "p01.pddl").read_text()
SCENE_TEXT = (DOMAINS / "unpack" / "scene.yaml").read_text()


@settings(max_examples=40, **SETTINGS)
@given(which=st.sampled_from(["domain", "problem"]), data=st.data())
def test_mutated_pddl_keeps_the_contract(tmp_path_factory, which, data):
    d = _folder(tmp_path_factory.getbasetemp())
    dom, prob = d / "domain.pddl", d / "problem.pddl"
    dom.write_text(data.draw(mutated_text(DOMAIN_TEXT)) if which == "domain" else DOMAIN_TEXT)
    prob.write_text(data.draw(mutated_text(PROBLEM_TEXT)) if which == "problem" else PROBLEM_TEXT)
    plan = d / "plan.json"
    rc, out, err, wall = _run(["solve", str(dom), str(prob), "time_limit=10", "--json", str(plan)])
    _assert_contract(rc, out, err, wall, d, [plan])


@settings(max_examples=25, **SETTINGS)
@given(data=st.data())
def test_mutated_scenes_keep_the_contract(tmp_path_factory, data):
    d = _folder(tmp_path_factory.getbasetemp())
    pack = d / "pack"
    shutil.copytree(DOMAINS / "unpack", pack)
    (pack / "scene.yaml").write_text(data.draw(mutated_text(SCENE_TEXT)))
    plan = d / "plan.json"
    rc, out, err, wall = _run(["solve", str(pack), "resolution=0.1", "time_limit=10", "--json", str(plan)])
    _assert_contract(rc, out, err, wall, d, [plan])


KEYS = ["time_limit", "resolution", "seed", "max_horizon", "max_locations", "max_ground_actions", "generalisation",
        "strategy", "strategy.optimality", "strategy.proof_budget", "strategy.encoding", "feasibility",
        "feasibility.pipeline", "checkers.motion.planning_time", "checkers.motion.planner", "locations",
        "locations.sampled.count", "domain", "verbose", "quick", "no_such_key", "checkers.nope.x"]
VALUES = ["nan", "inf", "-1", "0", "1e308", "abc", "", "[1,2]", "{a: 1}", "null", "true", "0.1", "3", "'x y'",
          "${oops}", "[", "motion", "grid", "sampled", "prove", "bounded", "ground", "factored", "relevant"]


@settings(max_examples=40, **SETTINGS)
@given(overrides=st.lists(st.tuples(st.sampled_from(KEYS), st.sampled_from(VALUES),
                                    st.sampled_from(["", "+", "~"])), min_size=1, max_size=3))
def test_hostile_overrides_keep_the_contract(tmp_path_factory, overrides):
    d = _folder(tmp_path_factory.getbasetemp())
    ovs = [f"{prefix}{k}={v}" if prefix != "~" else f"~{k}" for k, v, prefix in overrides]
    ovs = [o for o in ovs if not o.startswith(("time_limit=", "+time_limit="))] + ["time_limit=10"]
    plan = d / "plan.json"
    rc, out, err, wall = _run(["solve", "gripper", "p01", *ovs, "--json", str(plan)])
    _assert_contract(rc, out, err, wall, d, [plan])


@pytest.fixture(scope="module")
def plan_document(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("doc") / "plan.json"
    rc, out, err, _ = _run(["solve", "unpack", "resolution=0.1", "--json", str(path)])
    assert rc == 0, out + err
    return json.loads(path.read_text())


def _paths(node, prefix=()):
    """Every (path, value) inside a JSON document, trajectories sampled (they hold thousands of numbers)."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in list(enumerate(node))[:3] + list(enumerate(node))[-1:]:
            yield from _paths(v, prefix + (i,))


JSON_VALUES = [None, True, "yes", "", 0, -1, 1e6, float("nan"), float("inf"), [], {}, [0.0], [[1e6] * 7],
               {"a": 1}, "/etc/passwd", "../x.urdf", [1, 2, 3]]


@settings(max_examples=30, **SETTINGS)
@given(data=st.data())
def test_mutated_plan_documents_keep_the_contract(tmp_path_factory, plan_document, data):
    d = _folder(tmp_path_factory.getbasetemp())
    doc = json.loads(json.dumps(plan_document))
    paths = [p for p, _ in _paths(doc) if p]
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        parent = doc
        try:
            for k in path[:-1]:
                parent = parent[k]
            if data.draw(st.booleans()) and isinstance(parent, dict):
                del parent[path[-1]]
            else:
                parent[path[-1]] = data.draw(st.sampled_from(JSON_VALUES))
        except (KeyError, IndexError, TypeError):
            continue                 # an earlier mutation removed the way there
    f = d / "plan.json"
    f.write_text(json.dumps(doc))     # NaN and Infinity as JSON writes them: hostile too
    rc, out, err, wall = _run(["replay", str(f)])
    _assert_contract(rc, out, err, wall, d, [])
