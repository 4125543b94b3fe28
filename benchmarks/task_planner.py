"""Benchmark: tampkit's task layer against Fast Downward (LM-cut) and pyperplan (BFS), side by side.

Instances:
- the classical test domains (domains/classical);
- pick-place grids shaped like Unpack at discretisation steps 0.10 m ... 0.005 m (3 boxes from
  region1, 0.2 m square, to region2, 0.3 m square; 18 ... 5,402 locations; STRIPS form,
  benchmarks/gen_pickplace_grid.py);
- gripper with 4 ... 12 balls between two rooms (benchmarks/gen_gripper.py);
- Unpack end to end (`tampkit solve unpack resolution=R`) with the SMT strategy and `replan`.

Every planner runs as a whole process, as a user runs it, with a time limit:
- ``tampkit solve DOMAIN PROBLEM --json`` (interpreter start-up, imports, parsing, grounding,
  planning, validation), with its in-process planning time (grounding + encoding + solving) read
  from the plan document; default settings (encoding and optimality auto), and also
  encoding=ground on the grids and optimality=prove on gripper;
- Fast Downward's own driver (up-fast-downward's binary) with ``--alias seq-opt-lmcut``
  (translator + optimal A* with LM-cut);
- pyperplan BFS through unified-planning (not run on an instance of a family once a smaller one
  ran out of time: its time grows with the number of states).
Times are seconds; "x FD" columns are tampkit's whole process over Fast Downward's.

    python benchmarks/task_planner.py [--limit SECONDS] [--quick] [--markdown OUT.md]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from gen_gripper import generate as gen_gripper, optimal_length  # noqa: E402
from gen_pickplace_grid import generate as gen_grid  # noqa: E402

# step (m) -> locations per side of region1 (0.2 m) and region2 (0.3 m)
GRIDS = {0.10: (3, 3), 0.04: (5, 7), 0.02: (11, 15), 0.01: (21, 31), 0.005: (41, 61)}
BALLS = (4, 6, 8, 10, 12)
UNPACK = (0.02, 0.01, 0.005)
TAMPKIT = [sys.executable, "-m", "tampkit"]


def run(cmd: list[str], limit: float, cwd: str | None = None) -> tuple[float | None, str]:
    """(wall seconds or None past the limit, stdout)."""
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=limit, cwd=cwd)
    except subprocess.TimeoutExpired:
        return None, ""
    return time.perf_counter() - t0, p.stdout + p.stderr


def tampkit(args: list[str], limit: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plan.json"
        wall, text = run(TAMPKIT + ["solve", *args, "--json", str(out), f"time_limit={limit}"], limit + 30)
        if wall is None or not out.exists():
            return {"wall": None}
        doc = json.loads(out.read_text())
    st = doc["stats"]
    # an unsolved run counts as past the limit in the tables
    return {"wall": wall if doc["solved"] else None, "solved": doc["solved"], "length": len(doc["plan"]) if doc["solved"] else None,
            "plan": st["ground_time"] + st["task_time"], "total": st["total_time"],
            "proven": st.get("proven_shortest"), "encoding": st.get("encoding"),
            "motion": st.get("motion_time", 0.0)}


def fast_downward(domain: Path, problem: Path, limit: float) -> dict:
    import up_fast_downward

    driver = Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"
    with tempfile.TemporaryDirectory() as tmp:
        wall, text = run([sys.executable, str(driver), "--alias", "seq-opt-lmcut", str(domain), str(problem)],
                         limit, cwd=tmp)
        plan = Path(tmp) / "sas_plan"
        length = None
        if plan.exists():
            length = sum(1 for line in plan.read_text().splitlines() if line.startswith("("))
    return {"wall": wall, "length": length}


PYPERPLAN = """
import sys, time
from unified_planning.io import PDDLReader
from unified_planning.engines import CompilationKind
from unified_planning.shortcuts import Compiler, OneshotPlanner, get_environment
get_environment().credits_stream = None
p = PDDLReader().parse_problem(sys.argv[1], sys.argv[2])
with OneshotPlanner(name="pyperplan", params={"search": "bfs"}) as planner:
    for kind in (CompilationKind.GROUNDING, CompilationKind.NEGATIVE_CONDITIONS_REMOVING):
        if planner.supports(p.kind):
            break
        with Compiler(problem_kind=p.kind, compilation_kind=kind) as c:
            p = c.compile(p, kind).problem
    r = planner.solve(p)
print("LENGTH", len(r.plan.actions) if r.plan else -1)
"""


def pyperplan(domain: Path, problem: Path, limit: float) -> dict:
    wall, text = run([sys.executable, "-c", PYPERPLAN, str(domain), str(problem)], limit)
    m = re.search(r"LENGTH (-?\d+)", text)
    return {"wall": wall, "length": int(m.group(1)) if m and int(m.group(1)) >= 0 else None}


def fmt(d: dict | None, key: str, limit: float, spec: str = "{:.2f}") -> str:
    if d is None:
        return "not run"
    if d.get("wall") is None:
        return f">{limit:g}"
    v = d.get(key)
    return "-" if v is None else spec.format(v)


def ratio(a: dict, b: dict) -> str:
    if a.get("wall") and b and b.get("wall"):
        return f"{a['wall'] / b['wall']:.2f}"
    return "-"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=120.0, help="seconds per planner run")
    ap.add_argument("--quick", action="store_true", help="fewer instances")
    ap.add_argument("--markdown", help="also write the tables to this file")
    ap.add_argument("--families", default="classical,grid,gripper,unpack",
                    help="comma-separated subset of classical,grid,gripper,unpack")
    args = ap.parse_args(argv)
    limit = args.limit
    families = set(args.families.split(","))
    out: list[str] = []

    def emit(line: str = "") -> None:
        print(line, flush=True)
        out.append(line)

    mismatches = []
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        emit("| instance | locations | tampkit planning s | tampkit whole s | length | proven | encoding "
             "| FD LM-cut whole s | length | tampkit / FD | pyperplan BFS whole s | length |")
        emit("|" + "---|" * 12)
        rows = []
        classical = ROOT / "domains" / "classical"
        for dom in sorted(classical.glob("*/domain.pddl")):
            probs = sorted(dom.parent.glob("p*.pddl"))
            rows += [(f"{dom.parent.name}/{p.stem}", None, dom, p, "classical") for p in (probs[-1:] if args.quick else probs)]
        for step in ([0.10, 0.02, 0.01] if args.quick else GRIDS):
            s1, s2 = GRIDS[step]
            d, p = gen_grid(tmp / f"grid_{step:g}", side1=s1, side2=s2, boxes=3, goal="strips")
            rows.append((f"grid step {step:g} m", s1 * s1 + s2 * s2, Path(d), Path(p), "grid"))
        for n in ((4, 8) if args.quick else BALLS):
            d, p = gen_gripper(tmp / f"gripper_{n}", n)
            rows.append((f"gripper {n} balls (optimal {optimal_length(n)})", None, d, p, "gripper"))
        timed_out: set[str] = set()
        for name, locs, dom, prob, family in rows:
            if family not in families:
                continue
            tk = tampkit([str(dom), str(prob)], limit)
            fd = fast_downward(dom, prob, limit)
            pp = None
            if family not in timed_out:
                pp = pyperplan(dom, prob, limit)
                if pp["wall"] is None:
                    timed_out.add(family)
            for other in (fd, pp):
                if other and other.get("length") is not None and tk.get("length") is not None \
                        and tk.get("proven") and other["length"] != tk["length"]:
                    mismatches.append(name)
            emit(f"| {name} | {locs or '-'} | {fmt(tk, 'plan', limit)} | {fmt(tk, 'wall', limit)} | "
                 f"{fmt(tk, 'length', limit, '{}')} | {'yes' if tk.get('proven') else 'no' if tk.get('wall') else '-'} | "
                 f"{tk.get('encoding') or '-'} | {fmt(fd, 'wall', limit)} | {fmt(fd, 'length', limit, '{}')} | "
                 f"{ratio(tk, fd)} | {fmt(pp, 'wall', limit)} | {fmt(pp, 'length', limit, '{}')} |")
            extra = {"grid": "strategy.encoding=ground", "gripper": "strategy.optimality=prove"}.get(family)
            if extra is not None:
                ex = tampkit([str(dom), str(prob), extra], limit)
                emit(f"| {name}, {extra.split('.', 1)[1]} | {locs or '-'} | {fmt(ex, 'plan', limit)} | "
                     f"{fmt(ex, 'wall', limit)} | {fmt(ex, 'length', limit, '{}')} | "
                     f"{'yes' if ex.get('proven') else '-'} | {ex.get('encoding') or '-'} | | | {ratio(ex, fd)} | | |")
        emit()
        if "unpack" not in families:
            UNPACK_RUN: tuple = ()
        else:
            UNPACK_RUN = (0.02, 0.01) if args.quick else UNPACK
        emit("Unpack end to end (`tampkit solve unpack resolution=R`, plans checked; seconds):")
        emit()
        emit("| resolution | locations | idtmp total s | idtmp task s | idtmp motion s | replan total s | replan task s | replan / idtmp |")
        emit("|" + "---|" * 8)
        for r in UNPACK_RUN:
            a = tampkit(["unpack", f"resolution={r}"], limit)
            b = tampkit(["unpack", f"resolution={r}", "strategy=replan"], limit)
            locs = {0.02: 346, 0.01: 1402, 0.005: 5402}[r]
            task = lambda d: "-" if not d.get("wall") else f"{d['total'] - d['motion']:.2f}"  # noqa: E731
            rr = f"{b['total'] / a['total']:.1f}" if a.get("wall") and b.get("wall") else "-"
            emit(f"| {r:g} m | {locs} | {fmt(a, 'total', limit)} | {task(a)} | {fmt(a, 'motion', limit)} | "
                 f"{fmt(b, 'total', limit)} | {task(b)} | {rr} |")
    emit()
    emit(f"Limit {limit:g} s per run; 'planning' = grounding + encoding + solving inside tampkit; 'whole' = "
         "the process as a user runs it (Python start-up, imports, parsing, validation included); "
         "Unpack's task column is total minus motion time (parsing, discretising, grounding, planning, checks).")
    if args.markdown:
        Path(args.markdown).write_text("\n".join(out) + "\n")
    if mismatches:
        print(f"LENGTH MISMATCH (a plan called proven shortest is longer than another planner's): {mismatches}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
