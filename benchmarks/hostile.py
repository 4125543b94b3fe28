"""Hostile inputs against the command-line contract (docs/cli.md, docs/configuration.md).

Builds ~100 hostile cases in a temporary folder and runs each as a real CLI subprocess
(``python -m tampkit ...`` with the interpreter running this script), one at a time, and checks
each against the contract:

* the exit status is one of the case's expected statuses (0 solved, 1 no plan within the limits,
  2 bad input, 130 interrupted);
* no "Traceback" on stderr; on exit 2 a message that names the file or key (a substring per case);
* where a time_limit is given: wall <= 1.1 x time_limit + 1 s (start-up); a refusal: wall <= 2 s;
* peak memory (the child's and its reaped children's max RSS, from os.wait4) < 8 GB;
* nothing half-written: a ``--json OUT`` is absent or valid JSON, no stray temporary files beside it;
* signal cases: exit 130, "interrupted" on stderr, no "time limit" on stdout, no interrupted row in
  results.csv, nothing left in the case's own TMPDIR.

    python benchmarks/hostile.py              # every case (about 10-15 minutes on 2 cores)
    python benchmarks/hostile.py --quick      # a subset, under ~3 minutes
    python benchmarks/hostile.py --only scene --markdown

Inputs are copies of the shipped packs (``tampkit export``) and programmatically generated big
ones; everything is deterministic (no randomness; fixed sizes and seeds).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "benchmarks"))
import gen_gripper  # noqa: E402

PY = sys.executable
MEMORY_LIMIT_MB = 8 * 1024
STARTUP_S = 1.0
REFUSAL_S = 1.0


# --------------------------------------------------------------------------------------------
# the case and its outcome


@dataclass
class Result:
    status: int | None              # None: the harness killed it (hung)
    stdout: str
    stderr: str
    wall: float
    peak_mb: float
    problems: list[str] = field(default_factory=list)


@dataclass
class Case:
    """One hostile case. ``argv`` is what follows ``python -m tampkit``; ``run`` replaces it for
    cases that need more than one process or a signal (it returns a Result and may add problems).
    ``time_limit``: the case's time_limit setting (the bound is 1.1 x it + 1 s); ``max_wall``: an
    explicit bound (refusals). ``check``: extra checks on the Result (returns problems)."""
    name: str
    argv: list[str] | None = None
    expect: frozenset[int] = frozenset({2})
    message: str | None = None          # a substring stderr must hold (on exit 2, or always with must_say)
    time_limit: float | None = None
    max_wall: float | None = None
    timeout: float = 120.0              # the harness kills the case after this
    quick: bool = False
    json_out: Path | None = None        # --json OUT: absent or valid JSON, no temp files beside it
    untouched: list[Path] = field(default_factory=list)   # files that must keep their bytes
    check: Callable[[Result], list[str]] | None = None
    run: Callable[["Case"], Result] | None = None
    env: dict[str, str] | None = None
    shell: str | None = None            # a bash command line instead of argv (pipes)

    def command(self) -> str:
        if self.shell:
            return self.shell
        if self.argv is None:
            return f"<{self.name}: scripted>"
        return "python -m tampkit " + " ".join(_quote(a) for a in self.argv)


def _quote(a: str) -> str:
    return a if re.fullmatch(r"[\w./=,:+@%-]+", a) else "'" + a.replace("'", "'\\''") + "'"


def spawn(argv: list[str] | None, *, env=None, timeout=120.0, shell: str | None = None,
          signal_after: float | None = None, sig: int = signal.SIGINT, group_signal=False,
          cwd: Path | None = None) -> Result:
    """Run one CLI process; wall time, peak RSS (os.wait4: the child and its reaped children)."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    full_env.setdefault("PYTHONUNBUFFERED", "1")
    cmd = ["bash", "-c", shell] if shell else [PY, "-m", "tampkit", *argv]
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.monotonic()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=full_env,
                             start_new_session=True, cwd=str(cwd) if cwd else None)
        signalled = False
        killed = False
        status = None
        ru = None
        while True:
            pid, st, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                status = os.waitstatus_to_exitcode(st)
                break
            now = time.monotonic() - t0
            if signal_after is not None and not signalled and now >= signal_after:
                if group_signal:
                    os.killpg(p.pid, sig)      # Ctrl-C: the whole foreground group
                else:
                    os.kill(p.pid, sig)        # kill PID / a scheduler's SIGTERM
                signalled = True
            if now > timeout:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                killed = True
            time.sleep(0.02)
        wall = time.monotonic() - t0
        p.returncode = status
        if status is not None and status < 0:
            status = 128 - status              # killed by a signal: shell convention
        # a process group left behind (e.g. a forked loader) is itself a fault
        leftover = _group_alive(p.pid)
        if leftover:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        out.seek(0)
        err.seek(0)
        res = Result(None if killed else status, out.read().decode("utf-8", "replace"),
                     err.read().decode("utf-8", "replace"), wall, ru.ru_maxrss / 1024.0)
        if killed:
            res.problems.append(f"hung: killed by the harness after {timeout:.0f} s")
        if leftover:
            res.problems.append("processes of its group were still alive after it exited")
        return res


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def evaluate(case: Case, res: Result) -> Result:
    """Check one result against the contract; problems are appended to res.problems."""
    p = res.problems
    if res.status is not None and res.status not in case.expect:
        p.append(f"exit {res.status}, expected {sorted(case.expect)}")
    if "Traceback" in res.stderr or "Traceback" in res.stdout:
        p.append("a traceback")
    if res.status == 2 and not res.stderr.strip():
        p.append("exit 2 with nothing on stderr")
    named = res.status == 2 or (res.status in case.expect and res.status != 0 and len(case.expect) == 1)
    if case.message and named and case.message.lower() not in (res.stderr + res.stdout).lower():
        p.append(f"message does not name {case.message!r}")
    bound = None
    if case.time_limit is not None and math.isfinite(case.time_limit) and case.time_limit > 0:
        bound = 1.1 * case.time_limit + STARTUP_S
    if case.max_wall is not None:
        bound = case.max_wall if bound is None else min(bound, case.max_wall)
    if bound is not None and res.wall > bound:
        p.append(f"wall {res.wall:.1f} s > bound {bound:.1f} s")
    if res.peak_mb > MEMORY_LIMIT_MB:
        p.append(f"peak memory {res.peak_mb:.0f} MB > 8 GB")
    if case.json_out is not None:
        p.extend(_half_written(case.json_out))
    for f, data in getattr(case, "_snapshots", {}).items():
        if not f.exists() or f.read_bytes() != data:
            p.append(f"{f.name} was changed")
    if case.check:
        p.extend(case.check(res))
    return res


def _half_written(out: Path) -> list[str]:
    probs = []
    if out.is_file():
        try:
            json.loads(out.read_text())
        except Exception as exc:  # noqa: BLE001
            probs.append(f"{out.name} is not valid JSON ({type(exc).__name__})")
    parent = out.parent if out.parent.is_dir() else None
    if parent:
        stray = [q.name for q in parent.iterdir() if q.name.startswith(f".{out.name}.")]
        if stray:
            probs.append(f"stray temporary files: {stray}")
    return probs


def run_case(case: Case) -> Result:
    case._snapshots = {f: f.read_bytes() for f in case.untouched if f.is_file()}  # type: ignore[attr-defined]
    if case.run:
        res = case.run(case)
    else:
        res = spawn(case.argv, env=case.env, timeout=case.timeout, shell=case.shell)
    return evaluate(case, res)


# --------------------------------------------------------------------------------------------
# inputs


class Work:
    """The temporary folder and the inputs cases share (built lazily, once)."""

    def __init__(self, root: Path):
        self.root = root
        self._pack: Path | None = None
        self._plan: dict | None = None
        self._n = 0

    def new(self, name: str) -> Path:
        self._n += 1
        safe = re.sub(r"[^\w.-]", "_", name)[:40]
        d = self.root / f"{self._n:03d}-{safe}"
        d.mkdir(parents=True)
        return d

    def pack(self) -> Path:
        """A pristine copy of the unpack pack (tampkit export unpack)."""
        if self._pack is None:
            self._pack = self.root / "unpack-pristine"
            r = subprocess.run([PY, "-m", "tampkit", "export", "unpack", str(self._pack)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"tampkit export unpack failed: {r.stderr}")
        return self._pack

    def pack_copy(self, name: str, scene: str | None = None, problem: str | None = None,
                  scene_bytes: bytes | None = None) -> Path:
        d = self.new(name) / "pack"
        shutil.copytree(self.pack(), d)
        if scene is not None:
            (d / "scene.yaml").write_text(scene)
        if scene_bytes is not None:
            (d / "scene.yaml").write_bytes(scene_bytes)
        if problem is not None:
            (d / "problem.pddl").write_text(problem)
        return d

    def scene_text(self) -> str:
        return (self.pack() / "scene.yaml").read_text()

    def plan(self) -> dict:
        """A solved unpack plan document (tampkit solve unpack resolution=0.1 --json P)."""
        if self._plan is None:
            p = self.root / "solved-plan.json"
            r = subprocess.run([PY, "-m", "tampkit", "solve", "unpack", "resolution=0.1", "--json", str(p),
                                "--quiet"], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"could not make the plan document: {r.stderr}")
            self._plan = json.loads(p.read_text())
        return json.loads(json.dumps(self._plan))

    def gripper_rooms(self, rooms: int) -> Path:
        d = self.new(f"gripper-{rooms}-rooms")
        shutil.copyfile(gen_gripper.DOMAIN, d / "domain.pddl")
        names = " ".join(f"room{i}" for i in range(1, rooms + 1))
        (d / "problem.pddl").write_text(
            f"(define (problem rooms-{rooms})\n  (:domain gripper)\n"
            f"  (:objects {names} - room ball1 - ball left right - gripper)\n"
            f"  (:init (robot-at room1) (free left) (free right) (ball-at ball1 room1))\n"
            f"  (:goal (robot-at room{rooms})))\n")
        return d

    def gripper_balls(self, balls: int) -> Path:
        d = self.new(f"gripper-{balls}-balls")
        gen_gripper.generate(d, balls)
        return d


# --------------------------------------------------------------------------------------------
# case families


def time_limit_cases(w: Work) -> list[Case]:
    """Every phase respects time_limit; huge inputs are refused by the size limits."""
    cases = [
        Case("time: unpack resolution=0.005 time_limit=5", ["solve", "unpack", "resolution=0.005", "time_limit=5"],
             expect=frozenset({0, 1}), time_limit=5, quick=True),
        Case("time: unpack resolution=0.002 time_limit=10", ["solve", "unpack", "resolution=0.002", "time_limit=10"],
             expect=frozenset({0, 1}), time_limit=10),
        Case("time: unpack resolution=1e-4 refused", ["solve", "unpack", "resolution=1e-4"],
             expect=frozenset({1}), message="max_locations", max_wall=REFUSAL_S + STARTUP_S, quick=True),
        Case("time: run unpack resolution=1e-4 refused",
             ["run", "resolution=1e-4", f"hydra.run.dir={w.new('run-1e-4')}/out"],
             expect=frozenset({1}), message="max_locations", max_wall=REFUSAL_S + STARTUP_S + 2),
        Case("time: RRTstar planning_time=30 time_limit=3",
             ["solve", "unpack", "checkers.motion.planner=RRTstar", "checkers.motion.planning_time=30",
              "generalisation=plan", "time_limit=3"], expect=frozenset({0, 1}), time_limit=3, quick=True),
        Case("time: check RRTstar planning_time=30 time_limit=3",
             ["check", "unpack", "(pick-up green region1_0_0 pz)", "resolution=0.1",
              "checkers.motion.planner=RRTstar", "checkers.motion.planning_time=30", "time_limit=3"],
             expect=frozenset({0, 1}), time_limit=3),
        Case("time: time_limit=0.5 unpack", ["solve", "unpack", "time_limit=0.5"],
             expect=frozenset({0, 1}), time_limit=0.5, quick=True),
    ]
    rooms1000 = w.gripper_rooms(1000)
    cases.append(Case("time: gripper 1,000 rooms time_limit=10",
                      ["solve", str(rooms1000 / "domain.pddl"), str(rooms1000 / "problem.pddl"), "time_limit=10"],
                      expect=frozenset({0, 1}), time_limit=10))
    rooms2000 = w.gripper_rooms(2000)
    cases.append(Case("time: gripper 2,000 rooms max_ground_actions",
                      ["solve", str(rooms2000 / "domain.pddl"), str(rooms2000 / "problem.pddl")],
                      expect=frozenset({1}), message="max_ground_actions", timeout=300))
    cases.append(Case("time: gripper 2,000 rooms time_limit=5",
                      ["solve", str(rooms2000 / "domain.pddl"), str(rooms2000 / "problem.pddl"), "time_limit=5"],
                      expect=frozenset({1}), time_limit=5))
    big = _big_scene_pack(w, 100_000)
    cases.append(Case("time: 100,000 static boxes time_limit=10", ["solve", str(big), "time_limit=10"],
                      expect=frozenset({0, 1}), time_limit=10))
    cases.append(Case("time: 100,000 static boxes time_limit=2", ["solve", str(big), "time_limit=2"],
                      expect=frozenset({0, 1}), time_limit=2))
    return cases


_BIG: dict[int, Path] = {}


def _big_scene_pack(w: Work, n: int) -> Path:
    """The unpack pack plus n small static boxes far from the robot (x from 20 m on)."""
    if n in _BIG:
        return _BIG[n]
    lines = [w.scene_text().rstrip("\n").replace("\nregions:", "\n" + _far_boxes(n) + "\nregions:")]
    _BIG[n] = w.pack_copy(f"big-scene-{n}", scene="\n".join(lines) + "\n")
    return _BIG[n]


def _far_boxes(n: int) -> str:
    out = []
    side = int(math.ceil(math.sqrt(n)))
    for k in range(n):
        i, j = divmod(k, side)
        out.append(f"  - {{name: far{k}, size: [0.02, 0.02, 0.02], position: [{20 + 0.05 * i:.2f}, "
                   f"{0.05 * j:.2f}, 0.01]}}")
    return "\n".join(out)


def _interrupt_check(res: Result) -> list[str]:
    probs = []
    if "interrupted" not in res.stderr.lower():
        probs.append("no 'interrupted' on stderr")
    if "time limit" in res.stdout.lower():
        probs.append("'time limit' on stdout")
    return probs


def interrupt_cases(w: Work) -> list[Case]:
    """SIGINT / SIGTERM mid-solve and mid-sweep: exit 130, nothing half-written, no rows."""
    balls = w.gripper_balls(14)
    argv_long = ["solve", str(balls / "domain.pddl"), str(balls / "problem.pddl"),
                 "strategy.optimality=prove", "time_limit=120"]
    cases = []
    for sig, group, label, quick in ((signal.SIGINT, True, "SIGINT (Ctrl-C, group)", True),
                                     (signal.SIGTERM, False, "SIGTERM", True),
                                     (signal.SIGINT, False, "SIGINT (pid only)", False)):
        out = w.new(f"int-{label}") / "plan.json"

        def run(case, sig=sig, group=group, out=out):
            tmp = out.parent / "tmp"
            tmp.mkdir()
            res = spawn(case.argv, env={"TMPDIR": str(tmp)}, timeout=60, signal_after=4.0, sig=sig,
                        group_signal=group)
            left = list(tmp.iterdir())
            if left:
                res.problems.append(f"left in TMPDIR: {[q.name for q in left][:5]}")
            if res.wall > 4.0 + 3.0:
                res.problems.append(f"took {res.wall - 4:.1f} s to stop after the signal")
            return res

        cases.append(Case(f"interrupt: {label} to a long gripper solve", [*argv_long, "--json", str(out)],
                          expect=frozenset({130}), json_out=out, run=run, check=_interrupt_check, quick=quick))

    # a signal during the load of a big scene (a forked loader child)
    big = _big_scene_pack(w, 100_000)

    def run_big(case):
        res = spawn(case.argv, timeout=60, signal_after=2.5, sig=signal.SIGTERM)
        if res.wall > 2.5 + 3.0:
            res.problems.append(f"took {res.wall - 2.5:.1f} s to stop after the signal")
        return res

    cases.append(Case("interrupt: SIGTERM while loading 100,000 boxes", ["solve", str(big), "time_limit=60"],
                      expect=frozenset({130}), run=run_big, check=_interrupt_check))

    # a sweep: SIGTERM mid-run; results.csv holds only completed runs; TMPDIR left clean
    for delay, sig, group, label in ((5.0, signal.SIGTERM, False, "SIGTERM"), (5.0, signal.SIGINT, True, "SIGINT")):
        d = w.new(f"sweep-{label}")

        def run_sweep(case, d=d, delay=delay, sig=sig, group=group):
            tmp = d / "tmp"
            tmp.mkdir()
            res = spawn(case.argv, env={"TMPDIR": str(tmp)}, timeout=120, signal_after=delay, sig=sig,
                        group_signal=group)
            left = [q.name for q in tmp.iterdir()]
            if left:
                res.problems.append(f"left in TMPDIR: {left[:5]}")
            res.problems.extend(_rows_complete(d / "out" / "results.csv"))
            return res

        cases.append(Case(f"interrupt: {label} to unpack_sweep quick=true mid-run",
                          ["run", "+experiment=unpack_sweep", "quick=true", f"hydra.run.dir={d / 'out'}"],
                          expect=frozenset({130}), run=run_sweep, quick=(label == "SIGTERM"),
                          check=lambda r: ["no 'interrupted' on stderr"] if "interrupt" not in r.stderr.lower() else []))
    return cases


def _rows_complete(csv_path: Path) -> list[str]:
    if not csv_path.exists():
        return []
    import csv
    try:
        rows = list(csv.DictReader(csv_path.read_text().splitlines()))
    except Exception as exc:  # noqa: BLE001
        return [f"results.csv unreadable: {exc}"]
    bad = [r for r in rows if "interrupt" in (r.get("reason") or "").lower()]
    return [f"results.csv records {len(bad)} interrupted run(s)"] if bad else []


def bad_setting_cases(w: Work) -> list[Case]:
    """Settings that are not numbers, out of range, unknown or malformed: exit 2 naming the key."""
    solve = [
        ("time_limit=nan", "time_limit"), ("time_limit=inf", "time_limit"), ("time_limit=-1", "time_limit"),
        ("time_limit=0", "time_limit"), ("resolution=inf", "resolution"), ("resolution=nan", "resolution"),
        ("resolution=0", "resolution"), ("resolution=-1", "resolution"),
        ("checkers.motion.planning_time=nan", "planning_time"), ("max_horizon=-1", "max_horizon"),
        ("seed=abc", "seed"), ("no_such_key=1", "no_such_key"), ("strategy.no_such=1", "no_such"),
        ("checkers.motion.bogus=1", "bogus"), ("strategy.optimality=${oops}", "oops"),
        ("+strategy=3", "strategy"), ("strategy=nonexistent", "nonexistent"),
        ("feasibility=nonexistent", "nonexistent"), ("max_locations=-5", "max_locations"),
        ("max_ground_actions=abc", "max_ground_actions"), ("strategy.optimality=sometimes", "optimality"),
        ("generalisation=everything", "generalisation"), ("checkers.motion.planner=NoSuchPlanner", "planner"),
        ("seed=1e400", "seed"), ("resolution=1e400", "resolution"), ("time_limit=", "time_limit"),
        ("=3", "=3"), ("resolution", "resolution"),
    ]
    quick = {"time_limit=nan", "resolution=0", "seed=abc", "no_such_key=1", "strategy.optimality=${oops}", "+strategy=3"}
    cases = [Case(f"setting: solve {s}", ["solve", "unpack", s], message=key, max_wall=15, quick=s in quick)
             for s, key in solve]
    run_dir = w.new("run-bad")
    for s, key in [("time_limit=nan", "time_limit"), ("resolution=-1", "resolution"), ("seed=abc", "seed"),
                   ("no_such_key=1", "no_such_key"), ("strategy.optimality=${oops}", "oops"),
                   ("+strategy=3", "strategy")]:
        cases.append(Case(f"setting: run {s}", ["run", s, f"hydra.run.dir={run_dir / 'x'}"], message=key,
                          max_wall=15))
    cases.append(Case("setting: run -m seed=0,abc", ["run", "-m", "domain=gripper", "seed=0,abc",
                                                     f"hydra.sweep.dir={w.new('m-abc') / 'sweep'}"],
                      message="seed", timeout=120, quick=True))
    cases.append(Case("setting: run -m time_limit=5,nan", ["run", "-m", "domain=gripper", "time_limit=5,nan",
                                                           f"hydra.sweep.dir={w.new('m-nan') / 'sweep'}"],
                      message="time_limit", timeout=120))
    return cases


def scene_cases(w: Work) -> list[Case]:
    """Hostile scene files: exit 2 naming scene.yaml and the key (or a valid but odd scene: 0/1)."""
    base = w.scene_text()

    def solve_scene(name, text=None, *, data=None, expect=frozenset({2}), message="scene.yaml", quick=False,
                    problem=None, time_limit=10):
        d = w.pack_copy(name, scene=text, scene_bytes=data, problem=problem)
        return Case(f"scene: {name}", ["solve", str(d), "resolution=0.1", f"time_limit={time_limit}"],
                    expect=expect, message=message, time_limit=time_limit, quick=quick)

    laughs = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefghi", "bcdefghij"))
    green = "{name: green, size: [0.05, 0.05, 0.10], position: [0.52, 0.25, 0.65], movable: true, color: [0.1, 0.75, 0.2]}"
    red = "{name: red, size: [0.05, 0.05, 0.20], position: [0.49, 0.195, 0.70], movable: true, color: [0.9, 0.15, 0.15]}"
    assert green in base and red in base
    cases = [
        solve_scene("billion laughs (top level)", laughs + base, quick=True),
        solve_scene("billion laughs in description", base.replace("description: >", "description: &d >", 1)
                    + "".join(f"x{i}: &x{i} [{', '.join(['*d' if i == 0 else f'*x{i-1}'] * 10)}]\n"
                              for i in range(9))),
        solve_scene("recursive alias", base + "loop: &l [*l]\n"),
        solve_scene("NaN robot base", base.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [.nan, 0.0, 0.6]"),
                    message="base_position", quick=True),
        solve_scene("inf robot base", base.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [0.0, .inf, 0.6]"),
                    message="base_position"),
        solve_scene("huge robot base 1e308", base.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [1e308, 0.0, 0.6]"),
                    expect=frozenset({1, 2})),
        solve_scene("zero base quaternion", base.replace("base_position: [0.0, 0.0, 0.6]",
                                                         "base_position: [0.0, 0.0, 0.6]\n  base_orientation: [0, 0, 0, 0]"),
                    message="base_orientation"),
        solve_scene("infinite region size", base.replace("size: [0.3, 0.3]", "size: [.inf, 0.3]"), message="size",
                    quick=True),
        solve_scene("huge region size 1e9", base.replace("size: [0.3, 0.3]", "size: [1e9, 1e9]"),
                    expect=frozenset({1, 2}), message=None, time_limit=10),
        solve_scene("body size .inf", base.replace("size: [0.05, 0.05, 0.10]", "size: [0.05, .inf, 0.10]"),
                    message="size"),
        solve_scene("body size negative", base.replace("size: [0.05, 0.05, 0.10]", "size: [0.05, -0.05, 0.10]"),
                    message="size"),
        solve_scene("body size as string", base.replace("size: [0.05, 0.05, 0.10]", "size: big"), message="size"),
        solve_scene("colour 35 (0-255)", base.replace("color: [0.1, 0.75, 0.2]", "color: [35, 191, 51]"),
                    message="color"),
        solve_scene("colour negative", base.replace("color: [0.1, 0.75, 0.2]", "color: [-0.1, 0.75, 0.2]"),
                    message="color"),
        solve_scene("colour NaN", base.replace("color: [0.1, 0.75, 0.2]", "color: [.nan, 0.75, 0.2]"),
                    message="color"),
        solve_scene("duplicate body name", base.replace(red, red + "\n  - " + red.replace("0.49", "0.40")),
                    message="red", quick=True),
        solve_scene("duplicate region name", base.replace("- {name: region2,", "- {name: region1,"),
                    message="region1"),
        solve_scene("body floating at start", base.replace(green, green.replace("0.65]", "0.95]")),
                    expect=frozenset({0, 1, 2})),
        solve_scene("body intersecting at start", base.replace(red, red.replace("0.49, 0.195", "0.51, 0.24")),
                    message="intersects", quick=True),
        solve_scene("binds no action", re.sub(r"  actions:\n(    .*\n)+", "  actions: {}\n", base),
                    message="bindings.actions", quick=True),
        solve_scene("unknown key", base.replace("robot:", "robto: 1\nrobot:", 1), message="robto"),
        solve_scene("bindings to a missing parameter",
                    base.replace("pick-up: {kind: pick, body: b,", "pick-up: {kind: pick, body: box,"),
                    message="pick-up"),
        solve_scene("robot URDF missing", base.replace("urdf: iiwa_gripper", "urdf: nowhere.urdf"), message="urdf"),
        solve_scene("robot URDF is the scene itself", base.replace("urdf: iiwa_gripper", "urdf: scene.yaml"),
                    message="urdf"),
        solve_scene("non-UTF-8 bytes", data=base.encode().replace(b"Unpack", b"Unp\xff\xfeack"), quick=True),
        solve_scene("empty file", ""),
        solve_scene("only a comment", "# nothing\n"),
        solve_scene("a YAML list, not a mapping", "- 1\n- 2\n"),
        solve_scene("YAML syntax error", base.replace("bodies:\n", "bodies:\n  - {name: [\n", 1)),
        solve_scene("python object tag", "!!python/object/apply:os.system ['true']\n" + base),
        solve_scene("NUL bytes", data=b"\x00" * 1000),
        solve_scene("100,000-deep nested YAML list", base + "deep: " + "[" * 100_000 + "]" * 100_000 + "\n"),
    ]
    # deeply nested goals (problem files, on the gripper domain)
    for depth, expect, quick in ((60, frozenset({0}), True), (200, frozenset({0, 2}), True), (5000, frozenset({0, 2}), False)):
        d = w.gripper_balls(2)
        goal = "(and " * depth + "(ball-at ball1 roomb) (ball-at ball2 roomb)" + ")" * depth
        text = (d / "problem.pddl").read_text()
        text = re.sub(r"\(:goal .*\)\)\n", f"(:goal {goal}))\n", text, flags=re.S)
        (d / "problem.pddl").write_text(text)
        cases.append(Case(f"scene/problem: {depth}-deep (and ...) goal",
                          ["solve", str(d / "domain.pddl"), str(d / "problem.pddl"), "time_limit=20"],
                          expect=expect, message="problem.pddl", time_limit=20, quick=quick))
    return cases


def pddl_cases(w: Work) -> list[Case]:
    """Faulty PDDL: exit 2 naming the file (and line)."""
    pack = w.pack()
    dom = (pack / "domain.pddl").read_text()
    prob = (pack / "problem.pddl").read_text()

    def with_problem(name, text, message="problem.pddl", quick=False, expect=frozenset({2})):
        d = w.pack_copy(name, problem=text)
        return Case(f"pddl: {name}", ["solve", str(d), "resolution=0.1", "time_limit=10"], expect=expect,
                    message=message, time_limit=10, quick=quick)

    def with_domain(name, text, message="domain.pddl", quick=False):
        d = w.pack_copy(name)
        (d / "domain.pddl").write_text(text)
        return Case(f"pddl: {name}", ["solve", str(d), "resolution=0.1", "time_limit=10"], message=message,
                    time_limit=10, quick=quick)

    assert "green blue red - box" in prob and "(:domain unpack)" in prob
    cases = [
        with_problem("undeclared type", prob.replace("green blue red - box", "green blue red - crate"),
                     message="crate", quick=True),
        with_problem("duplicate object", prob.replace("green blue red - box", "green blue red green - box"),
                     message="green", quick=True),
        with_problem("duplicate object across types", prob.replace("pz - direction", "pz green - direction"),
                     message="green"),
        with_problem("problem names another domain", prob.replace("(:domain unpack)", "(:domain gripper)"),
                     message="gripper", quick=True),
        with_problem("unbalanced parenthesis", prob.rstrip().rstrip(")") , quick=True),
        with_problem("extra closing parenthesis", prob + ")))\n"),
        with_problem("unknown predicate in goal", prob.replace("(at green ?l)", "(on green ?l)"), message="on"),
        with_problem("unknown object in init", prob.replace("(:init (handempty))", "(:init (handempty) (at ghost region1))"),
                     message="ghost"),
        with_problem("wrong arity", prob.replace("(at green ?l)", "(at green)"), message="at"),
        with_problem("not PDDL at all", "hello world\n"),
        with_problem("empty problem", ""),
        with_domain("domain: syntax error", dom.replace("(:action", "(:actoin", 1), quick=True),
        with_domain("domain: undeclared type in parameters", dom.replace(":parameters (?b - box", ":parameters (?b - crate", 1),
                    message="crate"),
        with_domain("domain: empty", ""),
    ]
    binary = w.new("binary") / "domain.pddl"
    binary.write_bytes(bytes(range(256)) * 64)
    cases.append(Case("pddl: binary domain file", ["solve", str(binary), str(pack / "problem.pddl"),
                                                   "--scene", str(pack / "scene.yaml")],
                      message="domain.pddl", max_wall=15, quick=True))
    png = w.new("png") / "problem.pddl"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(2000))
    cases.append(Case("pddl: PNG as problem", ["solve", str(pack / "domain.pddl"), str(png),
                                              "--scene", str(pack / "scene.yaml")], message="problem.pddl",
                      max_wall=15))
    cases.append(Case("pddl: missing domain file", ["solve", str(w.root / "nowhere" / "domain.pddl")],
                      message="nowhere", max_wall=15, quick=True))
    cases.append(Case("pddl: missing problem file", ["solve", str(pack / "domain.pddl"), str(w.root / "nope.pddl")],
                      message="nope", max_wall=15))
    dirs = w.new("dir-as-file")
    (dirs / "problem.pddl").mkdir()
    cases.append(Case("pddl: directory as problem file", ["solve", str(pack / "domain.pddl"), str(dirs / "problem.pddl"),
                                                         "--scene", str(pack / "scene.yaml")],
                      message="problem.pddl", max_wall=15, quick=True))
    (dirs / "scene.yaml").mkdir()
    cases.append(Case("pddl: directory as scene file", ["solve", str(pack / "domain.pddl"), str(pack / "problem.pddl"),
                                                       "--scene", str(dirs / "scene.yaml")],
                      message="scene.yaml", max_wall=15))
    cases.append(Case("pddl: empty pack folder", ["solve", str(w.new("empty-pack"))], message="domain.pddl", max_wall=15))
    cases.append(Case("pddl: /dev/zero as domain", ["solve", "/dev/zero", str(pack / "problem.pddl")],
                      message="/dev/zero", max_wall=15, timeout=60))
    return cases


def plan_document_cases(w: Work) -> list[Case]:
    """Mutated plan documents for tampkit replay: 1 for a plan that fails, 2 for a malformed one."""
    cases = []

    def replay(name, doc=None, *, text=None, data=None, expect=frozenset({2}), message=None, quick=False,
               max_wall=30.0):
        f = w.new(f"plan-{name}") / "plan.json"
        if data is not None:
            f.write_bytes(data)
        elif text is not None:
            f.write_text(text)
        else:
            f.write_text(json.dumps(doc))
        cases.append(Case(f"plan: {name}", ["replay", str(f)], expect=expect, message=message,
                          max_wall=max_wall, quick=quick))
        return f

    base = w.plan()
    step = next(i for i, s in enumerate(base["plan"]) if len(s["trajectory"]) >= 3)

    d = w.plan()
    d["plan"][step]["trajectory"][2][0] = d["plan"][step]["trajectory"][1][0] + 2.5
    replay("2.5 rad jump between waypoints", d, expect=frozenset({2}), message="2.5", quick=True)
    replay("the solved plan as is", w.plan(), expect=frozenset({0}), quick=True)
    d = w.plan()
    d["plan"][step]["trajectory"][1][0] = 1e6
    replay("waypoint of 1e6 rad", d, expect=frozenset({1, 2}), max_wall=10, quick=True)
    d = w.plan()
    d["plan"][step]["trajectory"] = [d["plan"][step]["trajectory"][0]] * 50_000
    replay("50,000 identical waypoints", d, expect=frozenset({0, 1, 2}), max_wall=60)
    txt = w.new("urdf-text") / "robot.urdf"
    txt.write_text("this is not a robot\n")
    d = w.plan()
    d["scene"]["robot"]["urdf"] = str(txt)
    replay("URDF is a text file", d, message="urdf", quick=True)
    png = w.new("urdf-png") / "robot.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(1000))
    d = w.plan()
    d["scene"]["robot"]["urdf"] = str(png)
    replay("URDF is a PNG", d, message="urdf")
    d = w.plan()
    d["scene"]["robot"]["urdf"] = "/dev/zero"
    replay("URDF is /dev/zero", d, message="urdf", max_wall=15)
    d = w.plan()
    d["scene"]["robot"]["urdf"] = str(w.root)
    replay("URDF is a folder", d, message="urdf")
    d = w.plan()
    d["plan"][0]["body"] = {"name": "red"}
    replay("body is an object", d, message="body", quick=True)
    d = w.plan()
    d["scene"]["bodies"][0]["movable"] = "yes"
    replay("movable is 'yes'", d, message="movable", quick=True)
    full = json.dumps(w.plan())
    replay("truncated JSON", text=full[: len(full) // 2], message="plan.json", quick=True)
    d = w.plan()
    d["scene"]["bodies"][0]["position"][0] = float("nan")
    replay("NaN body position", text=json.dumps(d), message="position", quick=True)
    d = w.plan()
    d["plan"][step]["trajectory"][1][3] = float("inf")
    replay("Infinity in a trajectory", text=json.dumps(d), message="trajectory")
    d = w.plan()
    d["scene"]["bodies"][0]["half_extents"] = [-1, 0.1, 0.1]
    replay("negative half extents", d, message="half_extents")
    d = w.plan()
    d["scene"]["robot"]["base_orientation"] = [0, 0, 0, 0]
    replay("zero quaternion", d, message="base_orientation")
    d = w.plan()
    d["plan"][step]["trajectory"][1] = d["plan"][step]["trajectory"][1][:3]
    replay("waypoint with 3 of 7 values", d, message="trajectory")
    d = w.plan()
    d["plan"][step]["action"] = 7
    replay("action is a number", d, message="action")
    d = w.plan()
    d["plan"][step]["attached"] = "ghost"
    replay("attached names no body", d, expect=frozenset({1, 2}), message="ghost")
    replay("empty object", {}, quick=True)
    replay("a JSON list", [1, 2, 3])
    replay("empty file", text="")
    replay("binary file", data=bytes(range(256)) * 8, message="plan.json")
    replay("deeply nested JSON", text="[" * 100_000 + "]" * 100_000, message="plan.json")
    d = w.plan()
    d["solved"] = False
    d["plan"] = []
    replay("unsolved document", d, expect=frozenset({2}))
    cases.append(Case("plan: missing file", ["replay", str(w.root / "nope.json")], message="nope.json", max_wall=10))
    cases.append(Case("plan: a folder", ["replay", str(w.root)], message=str(w.root.name), max_wall=10))
    return cases


def output_cases(w: Work) -> list[Case]:
    """--json targets, pipes, run folders, resumes and reports."""
    pack = w.pack_copy("outputs")
    prob = pack / "problem.pddl"
    cases = [
        Case("output: --json naming the problem file", ["solve", str(pack), "resolution=0.1", "--json", str(prob)],
             message="problem.pddl", untouched=[prob, pack / "domain.pddl", pack / "scene.yaml"], max_wall=20, quick=True),
        Case("output: --json naming the scene file", ["solve", str(pack), "resolution=0.1", "--json",
                                                      str(pack / "scene.yaml")],
             message="scene.yaml", untouched=[pack / "scene.yaml"], max_wall=20),
        Case("output: --json a folder", ["solve", str(pack), "resolution=0.1", "--json", str(pack)],
             message=str(pack.name), max_wall=20, quick=True),
        Case("output: --json under a file", ["solve", str(pack), "resolution=0.1", "--json", str(prob / "out.json")],
             message="problem.pddl", untouched=[prob], max_wall=20, quick=True),
        Case("output: --json in /proc (unwritable)", ["solve", str(pack), "resolution=0.1", "--json", "/proc/plan.json"],
             message="/proc", max_wall=20),
        Case("output: --json in a missing folder", ["solve", str(pack), "resolution=0.1", "--json",
                                                    str(w.root / "missing" / "dir" / "p.json")],
             expect=frozenset({0, 2}), max_wall=20),
        Case("output: --json given twice", ["solve", str(pack), "resolution=0.1", "--json", str(w.root / "a.json"),
                                            "--json", str(w.root / "b.json")], expect=frozenset({0, 2}), max_wall=20),
        Case("output: --json without a value", ["solve", str(pack), "resolution=0.1", "--json"], message="--json",
             max_wall=10),
    ]
    ro = w.new("readonly")
    os.chmod(ro, 0o555)
    if os.geteuid() != 0:    # root writes anywhere; /proc stands in for it above
        cases.append(Case("output: --json in an unwritable folder", ["solve", str(pack), "resolution=0.1",
                                                                     "--json", str(ro / "p.json")],
                          message=str(ro.name), max_wall=20))
    cases.append(Case("output: solve | head -1",
                      shell=f"{_quote(PY)} -m tampkit solve {_quote(str(pack))} resolution=0.1 | head -1; "
                            "exit ${PIPESTATUS[0]}",
                      expect=frozenset({0}), max_wall=30, quick=True,
                      check=lambda r: ["BrokenPipe on stderr"] if "BrokenPipe" in r.stderr else []))
    cases.append(Case("output: plugins | head -1",
                      shell=f"{_quote(PY)} -m tampkit plugins | head -1; exit ${{PIPESTATUS[0]}}",
                      expect=frozenset({0}), max_wall=30,
                      check=lambda r: ["BrokenPipe on stderr"] if "BrokenPipe" in r.stderr else []))
    cases.append(Case("output: solve to a closed stdout",
                      shell=f"{_quote(PY)} -m tampkit solve {_quote(str(pack))} resolution=0.1 >&-",
                      expect=frozenset({0, 1, 2}), max_wall=30))

    # two runs at once into different folders
    two = w.new("two-runs")

    def run_two(case):
        procs, t0 = [], time.monotonic()
        outs = []
        for k in range(2):
            out = open(two / f"stdout{k}", "wb")
            err = open(two / f"stderr{k}", "wb")
            outs.append((out, err))
            procs.append(subprocess.Popen([PY, "-m", "tampkit", "run", "domain=gripper", "time_limit=30",
                                           f"hydra.run.dir={two / f'out{k}'}"], stdout=out, stderr=err,
                                          stdin=subprocess.DEVNULL))
        codes, peak = [], 0.0
        for p in procs:
            _, st, ru = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(st)
            codes.append(p.returncode)
            peak = max(peak, ru.ru_maxrss / 1024)
        for o, e in outs:
            o.close()
            e.close()
        stderr = "".join((two / f"stderr{k}").read_text(errors="replace") for k in range(2))
        res = Result(max(codes), "", stderr, time.monotonic() - t0, peak)
        if codes != [0, 0]:
            res.problems.append(f"exit statuses {codes}")
        for k in range(2):
            if not any((two / f"out{k}").glob("*")):
                res.problems.append(f"out{k} is empty")
        return res

    cases.append(Case("runs: two `tampkit run domain=gripper` at once", expect=frozenset({0}), run=run_two,
                      max_wall=90, quick=True))

    # a run into another experiment's folder; a resume with other settings
    other = w.new("other-experiment") / "out"
    first = subprocess.run([PY, "-m", "tampkit", "run", "domain=gripper", "time_limit=30", f"hydra.run.dir={other}"],
                           capture_output=True, text=True)
    held = [p for p in other.iterdir() if p.is_file()] if other.is_dir() else []
    if first.returncode != 0:
        print(f"warning: could not prepare the run folder: {first.stderr[-300:]}", file=sys.stderr)
    cases.append(Case("runs: unpack_sweep into another run's folder",
                      ["run", "+experiment=unpack_sweep", "quick=true", f"hydra.run.dir={other}"],
                      message="hydra.run.dir", untouched=[p for p in held if p.suffix in (".csv", ".json", ".md")],
                      max_wall=30, quick=True))
    cases.append(Case("runs: resume with a different seed",
                      ["run", "domain=gripper", "time_limit=30", "seed=7", f"hydra.run.dir={other}"],
                      message="seed", untouched=[p for p in held if p.suffix in (".csv", ".json", ".md")],
                      max_wall=30, quick=True))
    cases.append(Case("runs: resume with a different domain",
                      ["run", "domain=blocksworld", "time_limit=30", f"hydra.run.dir={other}"],
                      message="domain", untouched=[p for p in held if p.suffix in (".csv", ".json", ".md")],
                      max_wall=30))
    nested = w.new("nested-settings") / "out"
    if other.is_dir():
        shutil.copytree(other, nested)
        for name in ("settings.json",):
            if (nested / name).is_file():
                (nested / name).write_text("[" * 100_000 + "]" * 100_000)
    cases.append(Case("runs: resume where settings.json is 100,000-deep JSON",
                      ["run", "domain=gripper", "time_limit=30", f"hydra.run.dir={nested}"],
                      message="settings.json", max_wall=30))
    cases.append(Case("runs: hydra.run.dir=/proc/x", ["run", "domain=gripper", "hydra.run.dir=/proc/x"],
                      message="hydra.run.dir", max_wall=15, quick=True))
    f = w.new("run-dir-file") / "afile"
    f.write_text("x")
    cases.append(Case("runs: hydra.run.dir is a file", ["run", "domain=gripper", f"hydra.run.dir={f}"],
                      message="hydra.run.dir", untouched=[f], max_wall=15))

    # reports
    def report_dir(name, data: bytes | None):
        d = w.new(f"report-{name}")
        if data is not None:
            (d / "results.csv").write_bytes(data)
        return d

    hdr = b"experiment,variant,domain,resolution,seed,strategy,feasibility,generalisation,solved,plan_length,reason\n"
    cases += [
        Case("report: non-UTF-8 results.csv", ["report", str(report_dir("latin1", hdr + b"unpack_sweep,r\xe9levant,"
                                                                          b"unpack,0.1,0,idtmp,motion,relevant,True,6,\n"))],
             message="results.csv", max_wall=20, quick=True),
        Case("report: empty results.csv", ["report", str(report_dir("empty", b""))], message="results.csv", max_wall=20),
        Case("report: binary results.csv", ["report", str(report_dir("binary", bytes(range(256)) * 40))],
             message="results.csv", max_wall=20),
        Case("report: no results.csv", ["report", str(report_dir("none", None))], message="results.csv", max_wall=20),
        Case("report: a missing folder", ["report", str(w.root / "no-such-run")], message="no-such-run", max_wall=20),
        Case("report: NaN numbers", ["report", str(report_dir("nan", hdr.rstrip(b"\n") + b",total_time\n"
                                                              b"unpack_sweep,relevant,unpack,nan,0,idtmp,motion,"
                                                              b"relevant,True,6,,nan\n"))],
             expect=frozenset({0, 2}), max_wall=20),
    ]
    return cases


FAMILIES = [time_limit_cases, interrupt_cases, bad_setting_cases, scene_cases, pddl_cases, plan_document_cases,
            output_cases]


# --------------------------------------------------------------------------------------------
# Issue 19, round 2: the bounds of `replay` and `view` and of robot files ("bounds: ..."); signals,
# faults and orphans of sweeps and solves ("signals: ..."); run folders and resumes ("resumes: ...").
# One block, appended to FAMILIES below it: `--only bounds:`, `--only signals:`, `--only resumes:`.


def _bsr_long_plan(doc: dict, waypoints: int) -> dict:
    """doc with its first step prefixed by waypoints that rock joint 1 by 0.04 rad (inside every limit)."""
    step = doc["plan"][0]
    q0 = step["trajectory"][0]
    extra = [[round(v + (0.04 if k % 2 and j == 0 else 0.0), 4) for j, v in enumerate(q0)] for k in range(waypoints)]
    step["trajectory"] = extra + [q0] + step["trajectory"]
    return doc


def _bsr_chain_urdf(path: Path, links: int, joint: str = "fixed") -> Path:
    parts = ['<?xml version="1.0"?>', '<robot name="chain">']
    parts += [f'<link name="l{i}"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>'
              for i in range(links)]
    parts += [f'<joint name="j{i}" type="{joint}"><parent link="l{i}"/><child link="l{i + 1}"/>'
              '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
              for i in range(links - 1)]
    path.write_text("\n".join(parts + ["</robot>"]))
    return path


def _bsr_robot_with_extra_links(path: Path, links: int) -> Path:
    """The shipped iiwa_gripper URDF with links more small boxes fixed to its base."""
    import tampkit.world.robots as robots

    src = Path(robots.ROBOTS["iiwa_gripper"].urdf).read_text()
    extra = "".join(f'<link name="x{i}"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>'
                    f'</link><joint name="xj{i}" type="fixed"><parent link="lbr_iiwa_link_0"/><child link="x{i}"/>'
                    f'<origin xyz="{-0.3 - 0.02 * (i % 50):.2f} {0.02 * (i // 50):.2f} 0"/></joint>\n'
                    for i in range(links))
    path.write_text(src.replace("</robot>", extra + "</robot>"))
    return path


def _bsr_unprivileged() -> list[str] | None:
    """A prefix that runs a command without the right to bind ports below 1024 (None: not possible here)."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        return None
    prefix = ["setpriv", "--bounding-set=-net_bind_service", "--inh-caps=-all"]
    r = subprocess.run([*prefix, PY, "-c", "import socket; socket.socket().bind(('127.0.0.1', 80))"],
                       capture_output=True)
    return prefix if r.returncode != 0 else None


def _bsr_proc_group(pgid: int) -> list[int]:
    """Live (not zombie) processes of a process group."""
    out = []
    for st in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = st.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(st.parent.name))
    return out


def _bsr_children(pid: int) -> list[int]:
    out = []
    for st in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = st.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(st.parent.name))
    return out


def _bsr_tmpfs(where: Path, size: str) -> Path | None:
    """A tmpfs of size mounted at where (root only; None where it cannot be mounted)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return None
    where.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True)
    return where if r.returncode == 0 else None


def _bsr_fill(mount: Path) -> None:
    """Fill a (tmpfs) file system: every later write there fails with ENOSPC."""
    fd = os.open(mount / ".filler", os.O_WRONLY | os.O_CREAT)
    try:
        while os.write(fd, b"\0" * 65536):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)


def _bsr_unmount(mount: Path) -> None:
    subprocess.run(["umount", "-l", str(mount)], capture_output=True)


def _bsr_every_row_has_its_plan(folder: Path) -> list[str]:
    import csv

    if not (folder / "results.csv").is_file():
        return []
    with open(folder / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    missing = [f"{r['variant']}_r{float(r['resolution']):g}_s{r['seed']}.json" for r in rows
               if not (folder / "plans" / f"{r['variant']}_r{float(r['resolution']):g}_s{r['seed']}.json").is_file()]
    return [f"results.csv rows without their plan document: {missing}"] if missing else []


def bounds_signals_resumes_cases(w: Work) -> list[Case]:
    """Issue 19's bounds, signals and orphans, and runs and resumes (one contiguous block)."""
    cases: list[Case] = []

    # -- bounds: replay and view ------------------------------------------------------------------
    def doc_file(name: str, doc: dict) -> Path:
        f = w.new(f"bounds-{name}") / "plan.json"
        f.write_text(json.dumps(doc, separators=(",", ":")))
        return f

    huge = doc_file("100000-waypoints", _bsr_long_plan(w.plan(), 100_000))
    long = doc_file("15000-waypoints", _bsr_long_plan(w.plan(), 15_000))
    base = w.plan()
    step = next(i for i, s in enumerate(base["plan"]) if len(s["trajectory"]) >= 3)
    d = w.plan()
    d["plan"][step]["trajectory"][1][0] = 1e300
    far = doc_file("1e300-rad", d)
    d = w.plan()
    d["plan"][step]["trajectory"][2][0] = d["plan"][step]["trajectory"][1][0] + 2.5
    jump = doc_file("2.5-rad-jump", d)
    d = w.plan()
    d["scene"]["robot"]["initial_configuration"][3] = 10.0
    start = doc_file("start-outside-limits", d)
    solved = doc_file("solved", w.plan())
    for cmd, extra in (("replay", []), ("view", ["--port", "0"])):
        cases += [
            Case(f"bounds: {cmd} a {huge.stat().st_size / 1e6:.1f} MB plan of 100,000 waypoints",
                 [cmd, str(huge), *extra], message="--max-waypoints", max_wall=15, quick=True),
            Case(f"bounds: {cmd} a 1e300 rad waypoint", [cmd, str(far), *extra], message="outside its limits",
                 max_wall=20, quick=cmd == "view"),
            Case(f"bounds: {cmd} a 2.5 rad jump", [cmd, str(jump), *extra], message="2.5 rad", max_wall=20,
                 quick=cmd == "view"),
            Case(f"bounds: {cmd} a start configuration outside the limits", [cmd, str(start), *extra],
                 message="initial_configuration", max_wall=20),
            Case(f"bounds: {cmd} --time-limit nan", [cmd, str(solved), *extra, "--time-limit", "nan"],
                 message="--time-limit", max_wall=15),
            Case(f"bounds: {cmd} --max-waypoints 0", [cmd, str(solved), *extra, "--max-waypoints", "0"],
                 message="--max-waypoints", max_wall=15),
        ]
    cases.append(Case("bounds: replay --time-limit 1e300", ["replay", str(solved), "--time-limit", "1e300"],
                      expect=frozenset({0}), max_wall=30))
    cases.append(Case("bounds: solve time_limit=1e300", ["solve", "gripper", "time_limit=1e300"],
                      expect=frozenset({0}), max_wall=30))
    cases.append(Case("bounds: replay 15,000 waypoints --time-limit 5", ["replay", str(long), "--time-limit", "5"],
                      expect=frozenset({0, 1}), time_limit=5, quick=True))
    cases.append(Case("bounds: replay 100,000 waypoints --max-waypoints 200000 --time-limit 5",
                      ["replay", str(huge), "--max-waypoints", "200000", "--time-limit", "5"],
                      expect=frozenset({1}), message="time limit", time_limit=5))
    cases.append(Case("bounds: view 15,000 waypoints --time-limit 2",
                      ["view", str(long), "--port", "0", "--time-limit", "2"],
                      expect=frozenset({1}), message="time limit", time_limit=2))

    # -- bounds: view's address -------------------------------------------------------------------
    prefix = _bsr_unprivileged()
    if prefix is not None:
        cases.append(Case("bounds: view --port 80 without the privilege",
                          shell=" ".join(_quote(a) for a in [*prefix, PY, "-m", "tampkit", "view", str(solved),
                                                              "--port", "80"]),
                          message="permission denied", max_wall=15, quick=True,
                          check=lambda r: ["it served"] if "viewer:" in r.stdout else []))
    for host in ("999.1.1.1", "no-such-host.invalid", "10.255.255.254", "", "a b", "x" * 300):
        cases.append(Case(f"bounds: view --host {host[:20]!r}", ["view", str(solved), "--host", host, "--port", "0"],
                          message="--host", max_wall=15, quick=host == "999.1.1.1"))

    def run_busy(case):
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            s.listen()
            return spawn(["view", str(solved), "--port", str(s.getsockname()[1])], timeout=30)

    cases.append(Case("bounds: view --port in use", run=run_busy, message="already in use", max_wall=15))

    # -- bounds: robot files ------------------------------------------------------------------------
    scene = w.scene_text()

    def robot_pack(name: str, urdf: Path) -> Path:
        text = scene.replace("urdf: iiwa_gripper",
                             f"urdf: {urdf}\n  joints: [{', '.join(f'lbr_iiwa_joint_{i}' for i in range(1, 8))}]\n"
                             "  end_effector_link: tool\n  initial_configuration: [0.0, 0.03, 0.0, -1.78, 0.0, 1.33, 0.0]")
        return w.pack_copy(name, scene=text)

    d2000 = robot_pack("robot-2000-links", _bsr_robot_with_extra_links(w.new("urdf-2000") / "robot.urdf", 2000))
    # refused while the scene loads; on a loaded machine the time limit may come first (exit 1)
    cases.append(Case("bounds: a 2,000-link robot time_limit=5", ["solve", str(d2000), "time_limit=5"],
                      expect=frozenset({1, 2}), message="robot.urdf", time_limit=5, quick=True))
    chain = _bsr_chain_urdf(w.new("urdf-20000") / "chain.urdf", 20_000)
    d20000 = robot_pack("robot-20000-links", chain)
    cases.append(Case("bounds: a 20,000-link robot", ["solve", str(d20000), "time_limit=60"], message="links",
                      max_wall=20))
    dof = _bsr_chain_urdf(w.new("urdf-130-dof") / "chain.urdf", 130, "revolute")
    cases.append(Case("bounds: a robot of 130 moving joints",
                      ["solve", str(robot_pack("robot-130-dof", dof)), "time_limit=60"],
                      message="degrees of freedom", max_wall=20))
    d = w.plan()
    d["scene"]["robot"]["urdf"] = str(chain)
    cases.append(Case("bounds: replay a plan whose robot has 20,000 links", ["replay", str(doc_file("urdf", d))],
                      message="links", max_wall=15))

    # -- signals: orphans, late signals, full disks -------------------------------------------------
    def run_sigkill_sweep(case):
        d = w.new("sigkill-sweep")
        argv = [PY, "-m", "tampkit", "run", "+experiment=unpack_sweep", "quick=true", "time_limit=300",
                f"hydra.run.dir={d / 'out'}"]
        t0 = time.monotonic()
        p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                             start_new_session=True)
        probs = []
        while time.monotonic() - t0 < 90 and p.poll() is None and not _bsr_children(p.pid):
            time.sleep(0.05)
        if p.poll() is not None or not _bsr_children(p.pid):
            probs.append("no forked run appeared")
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        killed_at = time.monotonic()
        while _bsr_proc_group(p.pid) and time.monotonic() - killed_at < 3:
            time.sleep(0.05)
        left = _bsr_proc_group(p.pid)
        if left:
            probs.append(f"{len(left)} process(es) of the sweep still running 3 s after it was killed")
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        return Result(128 + signal.SIGKILL, "", "", time.monotonic() - t0, 0.0, probs)

    cases.append(Case("signals: SIGKILL a sweep while its forked run works", run=run_sigkill_sweep,
                      expect=frozenset({137}), quick=True))

    def run_late_sigterm(case):
        """SIGTERM at a range of moments around the end of a solve: 0 or 130, never death by the signal."""
        first = spawn(["solve", "gripper"], timeout=60)
        probs, statuses = list(first.problems), []
        for k in range(6):
            at = max(0.0, first.wall - 0.25 + 0.08 * k)
            r = spawn(["solve", "gripper"], timeout=60, signal_after=at, sig=signal.SIGTERM)
            statuses.append(r.status)
            if "Traceback" in r.stderr:
                probs.append(f"a traceback (SIGTERM at {at:.2f} s)")
        if any(s not in (0, 130) for s in statuses):
            probs.append(f"statuses {statuses}")
        return Result(0 if not probs else 1, "", "", first.wall, first.peak_mb, probs)

    cases.append(Case("signals: SIGTERM as solve prints its last line", run=run_late_sigterm, expect=frozenset({0})))
    late = w.new("late-signal") / "late.py"
    late.write_text("import atexit, os, signal, sys\nsys.argv = ['tampkit', 'plugins']\nfrom tampkit.cli import main\n"
                    "atexit.register(lambda: os.kill(os.getpid(), signal.SIGTERM))\nraise SystemExit(main())\n")
    cases.append(Case("signals: SIGTERM in the interpreter's last moments", shell=f"{_quote(PY)} {_quote(str(late))}",
                      expect=frozenset({0}), max_wall=20))

    if os.geteuid() == 0:
        def run_full_hydra(case):
            mount = _bsr_tmpfs(w.new("full-hydra") / "disk", "256k")
            if mount is None:
                return Result(2, "", "tampkit: error: (skipped: no tmpfs)", 0.0, 0.0)
            try:
                _bsr_fill(mount)
                return spawn(["run", "domain=gripper", f"hydra.run.dir={mount / 'run'}"], timeout=60)
            finally:
                _bsr_unmount(mount)

        cases.append(Case("signals: a full disk under Hydra's config.yaml", run=run_full_hydra,
                          message="No space left on device", max_wall=20, quick=True))

        def run_full_sweep(case):
            mount = _bsr_tmpfs(w.new("full-sweep") / "disk", "8m")
            if mount is None:
                return Result(2, "", "tampkit: error: (skipped: no tmpfs)", 0.0, 0.0)
            out = mount / "run"
            try:
                t0 = time.monotonic()
                p = subprocess.Popen([PY, "-m", "tampkit", "run", "+experiment=unpack_sweep", "quick=true",
                                      "time_limit=120", f"hydra.run.dir={out}"], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
                # full once the first run's row is in: the next run's document cannot be written
                while p.poll() is None and time.monotonic() - t0 < 200:
                    if (out / "results.csv").is_file() and (out / "results.csv").read_text().count("\n") >= 2:
                        _bsr_fill(mount)
                        break
                    time.sleep(0.02)
                so, se = p.communicate(timeout=300)
                res = Result(p.returncode, so, se, time.monotonic() - t0, 0.0)
                res.problems.extend(_bsr_every_row_has_its_plan(out))
                return res
            finally:
                _bsr_unmount(mount)

        cases.append(Case("signals: the disk fills during a sweep", run=run_full_sweep,
                          message="No space left on device", timeout=300))

    def run_stdout_full(case):
        return spawn(None, shell=f"{_quote(PY)} -m tampkit plugins > /dev/full", timeout=30)

    if Path("/dev/full").exists():
        cases.append(Case("signals: standard output on a full device", run=run_stdout_full,
                          message="No space left on device", max_wall=20))

    # -- resumes: run folders -----------------------------------------------------------------------
    def run_two_sweeps(case):
        d = w.new("two-sweeps-one-folder") / "out"
        common = [PY, "-m", "tampkit", "run", "+experiment=unpack_sweep", "domain=gripper", "quick=true",
                  "experiment.quick.variants=[relevant]", f"hydra.run.dir={d}"]
        t0 = time.monotonic()
        first = subprocess.Popen(common, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 stdin=subprocess.DEVNULL)
        while not (d / "settings.json").exists() and first.poll() is None and time.monotonic() - t0 < 60:
            time.sleep(0.02)
        res = spawn(common[3:] + ["generalisation=state"], timeout=60)
        first.communicate(timeout=120)
        if first.returncode != 0:
            res.problems.append(f"the first sweep ended with {first.returncode}")
        return res

    cases.append(Case("resumes: two sweeps with different settings in one folder at once", run=run_two_sweeps,
                      message="another run is using this folder", quick=True))

    edited = w.pack_copy("resume-edited-scene")
    out = w.new("resume-edited-scene-out") / "out"
    prep = subprocess.run([PY, "-m", "tampkit", "run", f"domain={edited}", "resolution=0.1", "time_limit=60",
                           f"hydra.run.dir={out}"], capture_output=True, text=True)
    if prep.returncode != 0:
        print(f"warning: could not prepare the resume case: {prep.stderr[-300:]}", file=sys.stderr)
    (edited / "scene.yaml").write_text((edited / "scene.yaml").read_text().replace("0.65]", "0.651]", 1))
    cases.append(Case("resumes: resume after the scene file was edited",
                      ["run", f"domain={edited}", "resolution=0.1", "time_limit=60", f"hydra.run.dir={out}"],
                      message="other contents of domain.scene", max_wall=30,
                      untouched=[out / "results.csv", out / "settings.json"]))
    cases.append(Case("resumes: replan strategy.planner=pyperplan on Unpack",
                      ["solve", "unpack", "strategy=replan", "strategy.planner=pyperplan", "time_limit=60"],
                      message="strategy.planner", max_wall=40, quick=True))
    afile = w.new("export-under-a-file") / "afile"
    afile.write_text("x")
    cases += [
        Case("resumes: export to /proc/x/pack", ["export", "unpack", "/proc/x/pack"], message="/proc/x/pack",
             max_wall=15, quick=True),
        Case("resumes: export under a file", ["export", "unpack", str(afile / "pack")], message="afile", max_wall=15),
    ]
    exported = w.new("export-modes") / "pack"

    def modes(res: Result) -> list[str]:
        mask = os.umask(0)
        os.umask(mask)
        probs = []
        if not exported.is_dir():
            return ["no pack folder"]
        if _bsr_stat_mode(exported) != 0o777 & ~mask:
            probs.append(f"folder mode {_bsr_stat_mode(exported):o}")
        bad = [f"{f.name} {_bsr_stat_mode(f):o}" for f in exported.iterdir() if _bsr_stat_mode(f) != 0o666 & ~mask]
        return probs + ([f"file modes {bad}"] if bad else [])

    cases.append(Case("resumes: exported pack modes", ["export", "unpack", str(exported)], expect=frozenset({0}),
                      max_wall=15, check=modes))
    for yaws in ("[inf]", "[0,nan]", "[-inf,90]"):
        cases.append(Case(f"resumes: sampled yaws {yaws}", ["solve", "unpack", "resolution=0.1", "locations=sampled",
                                                            f"locations.sampled.yaws={yaws}"],
                          message="locations.sampled.yaws", max_wall=20, quick=yaws == "[inf]"))
    nan_scene = scene.replace("\nregions:", "\nlocations: {generator: sampled, count: 4, yaws: [0, .nan]}\nregions:", 1)
    cases.append(Case("resumes: sampled yaws .nan in the scene file",
                      ["solve", str(w.pack_copy("scene-nan-yaw", scene=nan_scene)), "resolution=0.1"],
                      message="yaws", max_wall=20))
    objects = w.gripper_balls(20_000)
    cases.append(Case("resumes: a 20,000-object problem time_limit=20",
                      ["solve", str(objects / "domain.pddl"), str(objects / "problem.pddl"), "time_limit=20"],
                      expect=frozenset({0, 1}), time_limit=20))
    return cases


def _bsr_stat_mode(p: Path) -> int:
    import stat

    return stat.S_IMODE(p.stat().st_mode)


FAMILIES.append(bounds_signals_resumes_cases)


# --------------------------------------------------------------------------------------------
# issue 19, soundness section (final check, start states and scene values, PDDL features, a new
# user's friction): one contiguous block; `--only soundness/` selects these cases.

YES_PLUGIN = REPO / "tests" / "data" / "yes_plugin"


def soundness_cases(w: Work) -> list[Case]:
    """Plans that cannot happen never get exit 0; impossible starts and unreadable inputs are exit 2
    naming the body, key or feature; the friction a new user met."""
    cases: list[Case] = []
    yes_env = {"PYTHONPATH": str(YES_PLUGIN)}

    def not_solved(res: Result) -> list[str]:
        return ["says solved"] if re.search(r"^solved ", res.stdout, re.M) else []

    # -- the final check of a plan: a checker that says yes to everything ----------------------
    for mode in ("cheat", "given", "none"):
        out = w.new(f"yes-{mode}") / "plan.json"
        cases.append(Case(f"soundness/plan: yes-to-everything checker ({mode}), max_horizon=2",
                          ["solve", "unpack", "feasibility=yes", f"checkers.yes.mode={mode}", "resolution=0.1",
                           "strategy.max_horizon=2", "--json", str(out)], expect=frozenset({1}),
                          env=yes_env, json_out=out, check=not_solved, max_wall=60))
    cases.append(Case("soundness/plan: yes-to-everything checker (cheat), time_limit=20",
                      ["solve", "unpack", "feasibility=yes", "checkers.yes.mode=cheat", "resolution=0.1",
                       "time_limit=20"], expect=frozenset({1}), env=yes_env, time_limit=20, check=not_solved))

    # -- doctored plan documents: tampkit replay finds each --------------------------------------
    def replay(name: str, doc: dict, message: str) -> None:
        f = w.new(f"sound-{name}") / "plan.json"
        f.write_text(json.dumps(doc))
        cases.append(Case(f"soundness/plan: {name}", ["replay", str(f)], expect=frozenset({1}), message=message,
                          max_wall=60))

    d = w.plan()
    d["plan"][0]["trajectory"] = d["plan"][0]["trajectory"][:1]
    replay("a pick that ends 0.5 m from its box", d, "does not reach")
    d = w.plan()
    q0 = d["plan"][0]["trajectory"][0]
    d["plan"][0]["trajectory"] = [q0]
    d["plan"][1]["trajectory"][0] = list(q0)
    pose = next(b for b in d["scene"]["bodies"] if b["name"] == d["plan"][0]["body"])
    # a "grasp" that puts the box where it stands with the hand at home: computed with plain pybullet
    import pybullet as pb
    c = pb.connect(pb.DIRECT)
    try:
        r = d["scene"]["robot"]
        rid = pb.loadURDF(r["urdf"], r["base_position"], r["base_orientation"], useFixedBase=True, physicsClientId=c)
        info = [pb.getJointInfo(rid, j, physicsClientId=c) for j in range(pb.getNumJoints(rid, physicsClientId=c))]
        for name, v in zip(r["joints"], q0):
            pb.resetJointState(rid, next(i[0] for i in info if i[1].decode() == name), v, physicsClientId=c)
        ee = next(i[0] for i in info if i[12].decode() == r["end_effector_link"])
        s = pb.getLinkState(rid, ee, computeForwardKinematics=True, physicsClientId=c)
        inv = pb.invertTransform(s[4], s[5])
        pos, orn = pb.multiplyTransforms(inv[0], inv[1], pose["position"], pose["orientation"])
    finally:
        pb.disconnect(physicsClientId=c)
    d["plan"][0]["grasp"] = {"position": list(pos), "orientation": list(orn)}
    replay("a grasp made up to reach the box from home", d, "cannot make this grasp")
    d = w.plan()
    d["plan"][1]["grasp"]["position"][0] += 0.05
    replay("a body that jumps in the hand", d, "another grasp")
    d = w.plan()
    d["plan"][2]["trajectory"][0][1] += 0.1
    replay("a discontinuity between steps", d, "from where the previous step ended")
    d = w.plan()
    d["plan"][1]["target"]["position"][1] += 0.1
    replay("a release away from the target", d, "away from the step's target")
    d = w.plan()
    d["plan"][1]["attached"] = "green"
    replay("a body carried that nobody picked", d, "but the hand holds")
    d = w.plan()
    d["plan"][0]["direction"] = "+y"
    replay("a grasp from another direction than the step's", d, "cannot make this grasp")
    d = w.plan()
    d["plan"][1]["attached"] = None
    replay("a place that carries nothing", d, "a place must carry")
    d = w.plan()
    red = next(b for b in d["scene"]["bodies"] if b["name"] == d["plan"][0]["body"])
    d["scene"]["bodies"].append({"name": "lid", "shape": "box", "half_extents": [0.01, 0.01, 0.01],
                                 "position": [red["position"][0], red["position"][1],
                                              red["position"][2] + red["half_extents"][2] + 0.01],
                                 "orientation": [0, 0, 0, 1], "movable": True})
    replay("a pick under a load", d, "stand(s) on it")
    d = w.plan()
    d["plan"][-1]["grasp"]["position"][2] += 1.4e-4
    f = w.new("sound-contact-scale") / "plan.json"
    f.write_text(json.dumps(d))
    cases.append(Case("soundness/friction: a contact-scale penetration shows its size", ["replay", str(f)],
                      expect=frozenset({1}), message=" um", max_wall=60,
                      check=lambda res: ["prints 0.0 mm"] if "0.0 mm" in res.stdout else []))

    # -- start states and scene values -----------------------------------------------------------
    text = w.scene_text()
    home = "  base_position: [0.0, 0.0, 0.6]  # on top of the pedestal"

    def scene(name: str, edited: str, message: str) -> None:
        assert edited != text, name
        pack = w.pack_copy(f"sound-{name}", scene=edited)
        cases.append(Case(f"soundness/start: {name}", ["solve", str(pack), "resolution=0.1", "time_limit=30"],
                          message=message, max_wall=30))

    def body(extra: str) -> str:
        return text.replace("\nregions:", f"  - {extra}\n\nregions:", 1)

    scene("robot base inside the table", text.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [0.5, 0.0, 0.5]"),
          "bodies[1] (table)")
    scene("start configuration outside the joint limits",
          text.replace(home, home + "\n  initial_configuration: [0.0, 0.03, 0.0, -2.5, 0.0, 1.33, 0.0]"),
          "robot.initial_configuration")
    scene("a static bar through the arm", body("{name: bar, size: [0.02, 0.6, 0.02], position: [0.27, 0.0, 1.3]}"),
          "(bar)")
    scene("a box inside the robot's base",
          body("{name: intruder, size: [0.05, 0.05, 0.05], position: [0.0, 0.0, 0.65], movable: true}"), "(intruder)")
    scene("two boxes overlapping by 0.05 mm",
          text.replace("position: [0.465, 0.25, 0.675]", "position: [0.47005, 0.25, 0.675]"), "by 50 um")
    scene("base_position given twice", text.replace(home, home + "\n  base_position: [0.0, 0.0, 0.7]"),
          "duplicate key 'base_position'")
    scene("a body's key given twice", text.replace("{name: green, size:", "{name: green, movable: false, size:"),
          "duplicate key 'movable'")
    site = w.new("sound-nan-generator") / "site"
    (site / "tampkit_nan_locations").mkdir(parents=True)
    (site / "tampkit_nan_locations" / "__init__.py").write_text(
        "from tampkit.plugins import hookimpl\n"
        "from tampkit.world.locations import Location, LocationsSpec\n\n"
        "def _nan(ctx):\n"
        "    return [Location(f'{ctx.region.name}_n{k}', ctx.region.name, (k,), (float('nan'), 0.0, ctx.region.center[2]))\n"
        "            for k in range(3)]\n\n"
        "@hookimpl\n"
        "def tampkit_register_locations():\n"
        "    return [LocationsSpec('nanloc', _nan, 'test only: NaN positions')]\n")
    info = site / "tampkit_nan_locations-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-nan-locations\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tampkit]\nnanloc = tampkit_nan_locations\n")
    cases.append(Case("soundness/start: a placement generator that returns NaN positions",
                      ["solve", "unpack", "locations=nanloc", "time_limit=30"], env={"PYTHONPATH": str(site)},
                      message="placement generator 'nanloc'", max_wall=30))

    # -- PDDL features unified-planning cannot read ----------------------------------------------
    dom = ("(define (domain d)\n  (:requirements :strips{req})\n  (:predicates (p ?x) (q ?x))\n  {derived}\n"
           "  (:action a :parameters (?x) :precondition {pre} :effect (not (p ?x))))\n")
    prob = "(define (problem pr) (:domain d) (:objects o) (:init (p o))\n  (:goal {goal}))\n"
    for name, req, derived, pre, goal, message in (
            ("a derived predicate", "", "(:derived (q ?x) (p ?x))", "(q ?x)", "(not (p o))", "derived predicates"),
            ("the :derived-predicates requirement", " :derived-predicates", "", "(p ?x)", "(not (p o))",
             "derived predicates"),
            ("a preference in a precondition", " :preferences", "", "(and (p ?x) (preference pa (q ?x)))",
             "(not (p o))", "preferences"),
            ("a preference in the goal", "", "", "(p ?x)", "(and (not (p o)) (preference g (q o)))", "preferences")):
        d_ = w.new(f"sound-pddl-{name}")
        (d_ / "domain.pddl").write_text(dom.format(req=req, derived=derived, pre=pre))
        (d_ / "problem.pddl").write_text(prob.format(goal=goal))
        cases.append(Case(f"soundness/pddl: {name}", ["solve", str(d_ / "domain.pddl"), str(d_ / "problem.pddl")],
                          message=f"unsupported PDDL feature: {message}", max_wall=20,
                          check=lambda res: ["called a syntax error"] if "syntax error" in res.stderr else []))

    # -- friction a new user met -----------------------------------------------------------------
    pack = w.pack_copy("sound-renamed-scene")
    (pack / "scene.yaml").rename(pack / "my_scene.yaml")
    cases.append(Case("soundness/friction: a pack whose scene file has another name", ["solve", str(pack)],
                      message="my_scene.yaml", max_wall=20))
    here = w.new("sound-shadow")
    shutil.copytree(w.pack(), here / "unpack")
    cases.append(Case("soundness/friction: a local folder named like a registered domain",
                      shell=f"cd {here} && {PY} -m tampkit solve unpack resolution=0.1 --quiet", expect=frozenset({0}),
                      max_wall=60, check=lambda res: [] if "is the registered domain" in res.stderr
                      else ["no note that the folder is not used"]))
    blocked = w.pack_copy("sound-static-lid", scene=body("{name: lid, size: [0.04, 0.04, 0.01], "
                                                          "position: [0.52, 0.25, 0.74]}"))
    cases.append(Case("soundness/friction: a pick blocked only by a fixed lid", ["solve", str(blocked), "resolution=0.1",
                                                                                  "time_limit=60"],
                      expect=frozenset({1}), message="(pick-up green region1_0_0 pz)", time_limit=60, max_wall=40,
                      check=lambda res: [] if "the scene rules the goal out" in res.stdout else ["no cause named"]))
    cases.append(Case("soundness/friction: solve --quiet without --json", ["solve", "unpack", "resolution=0.1", "--quiet"],
                      expect=frozenset({0}), max_wall=60,
                      check=lambda res: [] if res.stdout.startswith("solved unpack") else ["printed nothing"]))
    cases.append(Case("soundness/friction: the first getting-started command", ["solve", "unpack", "resolution=0.1"],
                      expect=frozenset({0}), max_wall=60,
                      check=lambda res: ["the replay rejected a plan the checker made"]
                      if "dense replay rejected" in res.stdout else []))
    return cases


FAMILIES.append(soundness_cases)


# --------------------------------------------------------------------------------------------
# datasets, signals during their generation, learning settings (issue 19: bounds) -- one block.
# Inputs are built lazily (two 8-scene datasets, made on first use), so that --only elsewhere
# costs nothing.


class _Datasets:
    """Small datasets made once (tampkit run +experiment=make_dataset), and copies to doctor."""

    def __init__(self, w: Work):
        self.w = w
        self.made: dict[int, Path] = {}

    def get(self, seed: int) -> Path:
        if seed not in self.made:
            d = self.w.root / f"dataset-seed{seed}"
            r = subprocess.run([PY, "-m", "tampkit", "run", "+experiment=make_dataset", "dataset.size=8",
                                "dataset.shard_size=4", f"dataset.seed={seed}", "dataset.workers=1",
                                f"dataset.path={d}", f"hydra.run.dir={d}-run"], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"make_dataset failed: {r.stderr[-2000:]}")
            self.made[seed] = d
        return self.made[seed]

    def copy(self, name: str, seed: int = 7) -> Path:
        dst = self.w.new(name) / "ds"
        shutil.copytree(self.get(seed), dst)
        return dst


def _manifest_edit(folder: Path, edit: Callable[[dict], None]) -> None:
    m = json.loads((folder / "manifest.json").read_text())
    edit(m)
    (folder / "manifest.json").write_text(json.dumps(m))


def _set(path: str, value) -> Callable[[dict], None]:
    def edit(m: dict) -> None:
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        node = m
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value(node[keys[-1]]) if callable(value) else value
    return edit


def _lazy(build: Callable[[], list[str]], keep: Callable[[], list[Path]] | None = None,
          after: Callable[[Result], list[str]] | None = None) -> Callable[[Case], Result]:
    """A case's run: build its inputs now, run it, then check that `keep` files kept their bytes."""
    def run(case: Case) -> Result:
        case.argv = build()
        kept = {f: f.read_bytes() for f in (keep() if keep else [])}
        res = spawn(case.argv, env=case.env, timeout=case.timeout)
        res.problems.extend(f"{f.name} was changed" for f, b in kept.items() if not f.exists() or f.read_bytes() != b)
        if after:
            res.problems.extend(after(res))
        return res
    return run


def _foreign_shard(ds: _Datasets, name: str, update_checksum: bool, drop_manifest: bool = False) -> Path:
    """A copy of the seed-7 dataset whose shard 1 (and its summary) comes from the seed-8 dataset."""
    d = ds.copy(name)
    other = ds.get(8)
    for ext in (".npz", ".json"):
        shutil.copyfile(other / f"shards/shard-00001{ext}", d / f"shards/shard-00001{ext}")
    if update_checksum:
        sha = json.loads((other / "manifest.json").read_text())["shards"][1]["sha256"]
        _manifest_edit(d, _set("shards.1.sha256", sha))
    if drop_manifest:
        (d / "manifest.json").unlink()
    return d


def _bomb_shard(d: Path, rows: int, bodies: int = 6) -> None:
    """Shard 0 rewritten: its boxes array declares rows x bodies x 7 float32 (zeros: a small file); the
    manifest's checksum updated, the settings record kept, as a forger would."""
    import zipfile

    import numpy as np

    p = d / "shards/shard-00000.npz"
    orig = zipfile.ZipFile(p)
    members = {n: orig.read(n) for n in orig.namelist()}
    comment = orig.comment
    orig.close()
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.comment = comment
        for n, data in members.items():
            if n != "boxes.npy":
                zf.writestr(n, data)
                continue
            with zf.open(n, "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(f, {"descr": "<f4", "fortran_order": False,
                                                         "shape": (rows, bodies, 7)})
                chunk, left = bytes(1 << 22), rows * bodies * 7 * 4
                while left:
                    f.write(chunk[:min(left, len(chunk))])
                    left -= min(left, len(chunk))
    import hashlib
    _manifest_edit(d, _set("shards.0.sha256", hashlib.sha256(p.read_bytes()).hexdigest()))


def _until_shard(argv: list[str], shards: Path, sig: int, group: bool, after_kill_s: float = 0.0) -> Result:
    """Run argv; once a shard file exists, send sig (to the process or its group); the Result as spawn's.
    After SIGKILL, waits after_kill_s and reports any process of its group still running."""
    full_env = dict(os.environ, PYTHONUNBUFFERED="1")
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.monotonic()
        p = subprocess.Popen([PY, "-m", "tampkit", *argv], stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                             env=full_env, start_new_session=True)
        sent, status, ru, problems = None, None, None, []
        while True:
            pid, st, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                status = os.waitstatus_to_exitcode(st)
                break
            if sent is None and shards.is_dir() and any(shards.glob("shard-*.npz")):
                time.sleep(0.5)            # the pool is busy with the next shards
                (os.killpg if group else os.kill)(p.pid, sig)
                sent = time.monotonic()
            if time.monotonic() - t0 > 300:
                os.killpg(p.pid, signal.SIGKILL)
                problems.append("hung: killed by the harness after 300 s")
            time.sleep(0.02)
        wall = time.monotonic() - t0
        p.returncode = status
        if sent is None:
            problems.append("finished before a shard was written; no signal sent")
        elif sig != signal.SIGKILL and time.monotonic() - sent > 3.0:
            problems.append(f"took {time.monotonic() - sent:.1f} s to stop after the signal")
        time.sleep(after_kill_s)
        if _group_alive(p.pid):
            problems.append("processes of its group (workers, resource tracker) still running after it ended")
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if status is not None and status < 0:
            status = 128 - status
        out.seek(0)
        err.seek(0)
        res = Result(status, out.read().decode("utf-8", "replace"), err.read().decode("utf-8", "replace"), wall,
                     ru.ru_maxrss / 1024.0, problems)
    return res


def dataset_learning_cases(w: Work) -> list[Case]:
    """Dataset sizes and forged datasets, signals during make_dataset, learning settings and divergence."""
    ds = _Datasets(w)
    mk = ["run", "+experiment=make_dataset"]
    cases: list[Case] = []

    def gen(name: str, *settings: str, message: str, quick: bool = False) -> None:
        d = w.new(name)
        cases.append(Case(f"dataset bounds: {name}", [*mk, *settings, f"dataset.path={d / 'ds'}",
                                                      f"hydra.run.dir={d / 'run'}"],
                          message=message, max_wall=30, quick=quick,
                          check=lambda r, d=d: ["the dataset folder was made (a claim left)"]
                          if (d / "ds").exists() else []))

    gen("size=10**15", f"dataset.size={10 ** 15}", message="dataset.size", quick=True)
    gen("size=1e15", "dataset.size=1e15", message="dataset.size")
    gen("10**7 scenes in shards of 1", "dataset.size=10000000", "dataset.shard_size=1", message="dataset.shard_size")
    gen("shard_size=10**9", "dataset.shard_size=1000000000", message="dataset.shard_size")
    gen("workers=100000", "dataset.workers=100000", message="dataset.workers")
    gen("seed=2**70", f"dataset.seed={2 ** 70}", message="dataset.seed")

    def verify(name: str, build: Callable[[], Path], message: str, quick: bool = False, max_mb: float | None = None,
               command: str = "verify") -> None:
        def check(r: Result) -> list[str]:
            return [f"peak memory {r.peak_mb:.0f} MB > {max_mb:.0f} MB"] if max_mb and r.peak_mb > max_mb else []
        cases.append(Case(f"dataset forged: {name}", None, message=message, max_wall=30, quick=quick,
                          run=_lazy(lambda: ["dataset", command, str(build())]), check=check))

    verify("a shard of another seed (checksum updated)", lambda: _foreign_shard(ds, "foreign-sha", True),
           "another dataset", quick=True)
    verify("a shard of another seed", lambda: _foreign_shard(ds, "foreign", False), "checksum")
    for key, value in (("config.robot.base_position", lambda v: [v[0] + 0.01, *v[1:]]), ("seed", 8),
                       ("config.sampler.window", 0.6), ("config.robot.urdf", "iiwa"),
                       ("config.motion.planning_checks", lambda v: v + 1)):
        verify(f"edited {key}", lambda key=key, value=value: _edited(ds, key, value), "settings_sha256",
               quick=key == "seed")

    def bomb(name: str, rows: int, bodies: int = 6) -> Path:
        d = ds.copy(name)
        _bomb_shard(d, rows, bodies)
        return d

    verify("a 1.6 MB shard declaring 1.6 GB", lambda: bomb("bomb-1.6GB", 10_000_000), "shard-00000.npz",
           quick=True, max_mb=600)
    verify("a small shard declaring 100,000 scenes", lambda: bomb("bomb-100k", 100_000), "declares", max_mb=600)
    verify("a shard declaring 600 bodies", lambda: bomb("bomb-bodies", 4, 600), "declares", max_mb=600)

    def devzero() -> Path:
        d = ds.copy("devzero")
        (d / "shards/shard-00000.npz").unlink()
        (d / "shards/shard-00000.npz").symlink_to("/dev/zero")
        return d

    verify("a shard linked to /dev/zero", devzero, "shard-00000.npz")
    for key, value, command in (("size", "8", "verify"), ("shards.0.size", True, "verify"),
                                ("feasible_rate.+x", "a", "info"), ("generation.seconds", "x", "info"),
                                ("format_version", "2", "info"), ("shards", "x", "verify"),
                                ("shards.1.file", 17, "verify"), ("shard_size", -4, "verify"),
                                ("shapes.boxes", ["float32", [10 ** 9, 7]], "verify"), ("config.robot", [], "verify")):
        head = key.split(".")[0] if key != "config.robot" else key
        verify(f"{command}: manifest {key}={value!r}", lambda key=key, value=value: _edited(ds, key, value), head,
               command=command)

    # a resume keeps no shard of another dataset: the result is byte-identical to a clean dataset
    def resume_same(r: Result) -> list[str]:
        import hashlib
        got = w.root / "resume-foreign-out"
        if not (got / "manifest.json").is_file():
            return ["no manifest after the resume"]
        want = json.loads((ds.get(7) / "manifest.json").read_text())["shards"]
        have = json.loads((got / "manifest.json").read_text())["shards"]
        if [s["sha256"] for s in want] != [s["sha256"] for s in have]:
            return ["the resumed dataset differs from a clean one (a foreign shard was kept)"]
        if hashlib.sha256((got / "shards/shard-00001.npz").read_bytes()).hexdigest() != want[1]["sha256"]:
            return ["shard 1 is not the dataset's own"]
        return []

    def resume_argv() -> list[str]:
        d = _foreign_shard(ds, "resume-foreign", False, drop_manifest=True)
        shutil.move(str(d), str(w.root / "resume-foreign-out"))
        return [*mk, "dataset.size=8", "dataset.shard_size=4", "dataset.seed=7", "dataset.workers=1",
                f"dataset.path={w.root / 'resume-foreign-out'}", f"hydra.run.dir={w.root / 'resume-foreign-run'}"]

    cases.append(Case("dataset forged: a resume with a shard of another seed", None, expect=frozenset({0}),
                      max_wall=120, run=_lazy(resume_argv, after=resume_same)))

    # outputs that would change a dataset or a pack
    def own_manifest() -> list[str]:
        d = ds.get(7)
        return ["run", "+experiment=train_nfc", f"dataset.path={d}", f"train.output={d / 'manifest.json'}",
                "train.epochs=1", f"hydra.run.dir={w.new('train-into-dataset')}"]

    cases.append(Case("dataset outputs: train.output naming the dataset's manifest.json", None, message="train.output",
                      max_wall=60, quick=True,
                      run=_lazy(own_manifest, keep=lambda: [ds.get(7) / "manifest.json"])))
    cases.append(Case("dataset outputs: train.output inside the dataset's shards/", None, message="train.output",
                      max_wall=60,
                      run=_lazy(lambda: ["run", "+experiment=train_nfc", f"dataset.path={ds.get(7)}",
                                         f"train.output={ds.get(7) / 'shards' / 'nfc.safetensors'}",
                                         f"hydra.run.dir={w.new('train-into-shards')}"],
                                after=lambda r: ["a file was written into the dataset"]
                                if list((ds.get(7) / "shards").glob("nfc*")) else [])))
    pack = w.root / "shown-pack"

    def show_again() -> list[str]:
        if not pack.exists():
            subprocess.run([PY, "-m", "tampkit", "dataset", "show", str(ds.get(7)), "0", "--pack", str(pack)],
                           capture_output=True)
        return ["dataset", "show", str(ds.get(7)), "1", "--pack", str(pack)]

    cases.append(Case("dataset outputs: show --pack over an existing pack", None, message="--overwrite", max_wall=30,
                      run=_lazy(show_again, keep=lambda: [pack / "scene.yaml", pack / "problem.pddl"]), quick=True))
    cases.append(Case("dataset outputs: show --pack --overwrite replaces it", None, expect=frozenset({0}),
                      max_wall=30, run=_lazy(lambda: [*show_again(), "--overwrite"])))
    cases.append(Case("dataset outputs: show --pack into the dataset folder", None, message="--pack", max_wall=30,
                      run=_lazy(lambda: ["dataset", "show", str(ds.get(7)), "0", "--pack", str(ds.get(7) / "shards")])))

    # signals during make_dataset with 2 workers; a resume afterwards finishes the same dataset
    for sig, group, label in ((signal.SIGTERM, False, "SIGTERM"), (signal.SIGINT, True, "SIGINT (group)")):
        d = w.new(f"make-dataset-{label}")

        def run_sig(case: Case, d=d, sig=sig, group=group) -> Result:
            argv = [*mk, "dataset.size=120", "dataset.shard_size=2", "dataset.workers=2", f"dataset.path={d / 'ds'}"]
            case.argv = [*argv, f"hydra.run.dir={d / 'run'}"]
            res = _until_shard(case.argv, d / "ds" / "shards", sig, group)
            kept = len(list((d / "ds" / "shards").glob("shard-*.npz")))
            if not 0 < kept < 60:
                res.problems.append(f"{kept} of 60 shards on disk after the signal")
            r = subprocess.run([PY, "-m", "tampkit", *argv, f"hydra.run.dir={d / 'run2'}"],
                               capture_output=True, text=True, timeout=600)
            v = subprocess.run([PY, "-m", "tampkit", "dataset", "verify", str(d / "ds")], capture_output=True, text=True)
            if r.returncode != 0 or v.returncode != 0:
                res.problems.append(f"the resume exited {r.returncode}, verify {v.returncode}: {v.stderr[-200:]}")
            return res

        cases.append(Case(f"dataset signals: {label} to make_dataset with 2 workers", None, expect=frozenset({130}),
                          run=run_sig, check=_interrupt_check, quick=label == "SIGTERM"))
    dk = w.new("make-dataset-SIGKILL")
    cases.append(Case("dataset signals: SIGKILL to make_dataset with 2 workers leaves no process", None,
                      expect=frozenset({137}), quick=True,
                      run=lambda case: _until_shard(
                          [*mk, "dataset.size=120", "dataset.shard_size=2", "dataset.workers=2",
                           f"dataset.path={dk / 'ds'}", f"hydra.run.dir={dk / 'run'}"],
                          dk / "ds" / "shards", signal.SIGKILL, False, after_kill_s=3.0)))
    # a SIGTERM while Python runs its exit handlers (as a training ends): no traceback, the command's status
    code = ("import atexit, os, signal, sys, time; "
            "atexit.register(lambda: (os.kill(os.getpid(), signal.SIGTERM), time.sleep(0.3))); "
            "from tampkit.cli import main; sys.argv = ['tampkit', *sys.argv[1:]]; raise SystemExit(main())")
    cases.append(Case("dataset signals: SIGTERM during the exit handlers", None, expect=frozenset({0}), max_wall=60,
                      run=lambda case: spawn(None, shell=f"{_quote(PY)} -c {_quote(code)} dataset verify "
                                                         f"{_quote(str(ds.get(7)))}", timeout=60),
                      check=lambda r: ["'Exception ignored' on stderr"] if "Exception ignored" in r.stderr else []))

    # learning settings: refused before any work (dataset.size=8 bounds the work if one is not)
    for setting, key in (("train.pos_weight=-1", "train.pos_weight"), ("train.pos_weight=[1,2]", "train.pos_weight"),
                         ("train.pos_weight=nan", "train.pos_weight"), ("train.threads=100000", "train.threads"),
                         ("train.lr=nan", "train.lr"), ("train.lr=-1", "train.lr"), ("train.split=1.5", "train.split"),
                         ("train.epochs=abc", "train.epochs"), ("train.batch_size=0", "train.batch_size"),
                         ("train.lr_decay=2", "train.lr_decay"), ("train.augment=flip", "train.augment"),
                         ("train.model.name=resnet", "train.model.name"),
                         ("train.model.hidden=[100000,100000]", "train.model"), (f"train.seed={2 ** 64}", "train.seed"),
                         ("train.batch_size=1000000", "train.batch_size"), ("train.split=0.99999", "train.split")):
        d = w.new(f"learn-{setting}")
        cases.append(Case(f"learning settings: {setting}", ["run", "+experiment=train_nfc", setting, "dataset.size=8",
                                                             f"dataset.path={d / 'ds'}", f"hydra.run.dir={d / 'run'}"],
                          message=key, max_wall=60, quick=key == "train.pos_weight",
                          check=lambda r, d=d: ["a dataset was made before the settings were checked"]
                          if (d / "ds").exists() else []))

    def no_nan(run_dir: Path) -> Callable[[Result], list[str]]:
        def check(r: Result) -> list[str]:
            m = run_dir / "metrics.json"
            if not m.is_file():
                return ["no metrics.json"]
            text = m.read_text()
            probs = ["NaN or Infinity in metrics.json"] if "NaN" in text or "Infinity" in text else []
            if json.loads(text).get("diverged") is not True:
                probs.append("metrics.json does not say diverged")
            if "diverged" not in r.stderr:
                probs.append("no 'diverged' on stderr")
            return probs
        return check

    run_dir = w.root / "diverged-run"
    cases.append(Case("learning settings: train.lr=1e30 diverges", None, expect=frozenset({1}), max_wall=120,
                      run=_lazy(lambda: ["run", "+experiment=train_nfc", f"dataset.path={ds.get(7)}", "train.lr=1e30",
                                         "train.batch_size=2", "train.split=0.5", "train.epochs=2",
                                         f"hydra.run.dir={run_dir}"]), check=no_nan(run_dir)))
    return cases


def _edited(ds: _Datasets, key: str, value) -> Path:
    d = ds.copy(f"edited-{key}")
    _manifest_edit(d, _set(key, value))
    return d


FAMILIES.append(dataset_learning_cases)


# --------------------------------------------------------------------------------------------
# the table


def _fmt(case: Case, res: Result) -> tuple[str, ...]:
    got = "hung" if res.status is None else str(res.status)
    return (case.name, "/".join(str(s) for s in sorted(case.expect)), got, f"{res.wall:.1f}", f"{res.peak_mb:.0f}",
            "ok" if not res.problems else "FAIL: " + "; ".join(res.problems))


def _tail(text: str, n: int = 3) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return " | ".join(lines[-n:])[-400:]


def main(argv=None) -> int:
    # a shell starts background jobs (`nohup ... &`) with SIGINT ignored, and the children would
    # inherit that: give them the default, so that the Ctrl-C cases test tampkit, not the shell
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a subset (under ~3 minutes)")
    ap.add_argument("--only", metavar="SUBSTRING", help="only the cases whose name holds SUBSTRING")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    args = ap.parse_args(argv)

    root = Path(tempfile.mkdtemp(prefix="tampkit-hostile-"))
    w = Work(root)
    try:
        cases: list[Case] = []
        for family in FAMILIES:
            cases.extend(family(w))
        if args.quick:
            cases = [c for c in cases if c.quick]
        if args.only:
            cases = [c for c in cases if args.only.lower() in c.name.lower()]
        if args.list:
            for c in cases:
                print(f"{c.name}\t{c.command()}")
            return 0
        rows, failed = [], []
        for i, case in enumerate(cases, 1):
            print(f"[{i}/{len(cases)}] {case.name} ...", file=sys.stderr, flush=True)
            res = run_case(case)
            rows.append(_fmt(case, res))
            if res.problems:
                failed.append((case, res))
            print(f"    -> {rows[-1][2]} in {rows[-1][3]} s, {rows[-1][4]} MB: {rows[-1][5]}", file=sys.stderr,
                  flush=True)
        head = ("case", "expected", "got", "wall s", "peak MB", "verdict")
        if args.markdown:
            print("| " + " | ".join(head) + " |")
            print("|" + "---|" * len(head))
            for r in rows:
                print("| " + " | ".join(x.replace("|", "\\|") for x in r) + " |")
        else:
            widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(head[:-1])]
            print("  ".join(h.ljust(wd) for h, wd in zip(head, widths)) + "  verdict")
            for r in rows:
                print("  ".join(x.ljust(wd) for x, wd in zip(r, widths)) + "  " + r[-1])
        if failed:
            print("\nCases that do not hold the contract:")
            for case, res in failed:
                print(f"\n* {case.name}\n  command: {case.command()}\n  status {res.status}, wall {res.wall:.1f} s, "
                      f"peak {res.peak_mb:.0f} MB: {'; '.join(res.problems)}\n  stderr: {_tail(res.stderr)}"
                      f"\n  stdout: {_tail(res.stdout, 2)}")
        n, m = len(rows) - len(failed), len(rows)
        print(f"\n{n} of {m} cases hold the contract ({100.0 * n / max(m, 1):.0f} %)")
        return 0 if not failed else 1
    finally:
        if args.keep:
            print(f"inputs kept in {root}", file=sys.stderr)
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
