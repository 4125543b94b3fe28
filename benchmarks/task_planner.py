"""Benchmark: tampkit's incremental SMT planner against pyperplan's breadth-first search.

Instances: the classical test domains and pick-place grids shaped like Unpack at the paper's
discretisation steps (3 boxes from region1 to region2; region1 0.2 m and region2 0.3 m square,
(2*floor(L/2/s)+1)^2 locations each: 18 locations at 0.10 m ... 346 at 0.02 m, 1402 at 0.01 m).
Both planners get the same STRIPS files; tampkit also solves the existential-goal form.
Each planner runs in a fresh process with a time limit, so the times include parsing.

    python benchmarks/task_planner.py [--limit SECONDS] [--quick] [--markdown OUT.md]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from gen_pickplace_grid import generate  # noqa: E402

# step (m) -> locations per side of region1 (0.2 m) and region2 (0.3 m)
GRIDS = {0.10: (3, 3), 0.08: (3, 3), 0.06: (3, 5), 0.04: (5, 7), 0.02: (11, 15), 0.01: (21, 31)}


def _tampkit(domain: str, problem: str, queue) -> None:
    t0 = time.perf_counter()
    import unified_planning.io  # noqa: F401  (the import is not parse time)
    import unified_planning.shortcuts  # noqa: F401

    from tampkit.pddl.problem import load_problem, validate_plan
    from tampkit.planning.smt import SmtPlanner

    t1 = time.perf_counter()
    pddl = load_problem(domain, problem)
    t2 = time.perf_counter()
    task = pddl.ground()
    t3 = time.perf_counter()
    planner = SmtPlanner(task)
    plan = planner.plan()
    t4 = time.perf_counter()
    ok = validate_plan(task, plan)[0] if plan is not None else False
    queue.put({"import": t1 - t0, "parse": t2 - t1, "ground": t3 - t2, "plan": t4 - t3,
               "total": t4 - t1, "length": len(plan) if plan is not None else None, "valid": ok,
               "actions": len(task.actions), "atoms": len(task.atoms),
               "solver_calls": planner.stats.solver_calls})


def _pyperplan(domain: str, problem: str, queue) -> None:
    t0 = time.perf_counter()
    from unified_planning.io import PDDLReader
    from unified_planning.engines import CompilationKind
    from unified_planning.shortcuts import Compiler, OneshotPlanner, get_environment

    get_environment().credits_stream = None
    t1 = time.perf_counter()
    p = PDDLReader().parse_problem(domain, problem)
    with OneshotPlanner(name="pyperplan", params={"search": "bfs"}) as planner:
        # pyperplan takes typed STRIPS only: ground (evaluates equality) and compile negations away
        for kind in (CompilationKind.GROUNDING, CompilationKind.NEGATIVE_CONDITIONS_REMOVING):
            if planner.supports(p.kind):
                break
            with Compiler(problem_kind=p.kind, compilation_kind=kind) as compiler:
                p = compiler.compile(p, kind).problem
        res = planner.solve(p)
    t2 = time.perf_counter()
    plan = res.plan
    queue.put({"import": t1 - t0, "total": t2 - t1,
               "length": len(plan.actions) if plan is not None else None})


def timed(fn, domain: str, problem: str, limit: float) -> dict | None:
    """Run fn in a fresh process; None if it did not finish within limit seconds."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=fn, args=(str(domain), str(problem), q))
    p.start()
    p.join(limit)
    if p.is_alive():
        p.kill()
        p.join()
        return None
    return q.get() if not q.empty() else {"error": f"exit {p.exitcode}"}


def instances(quick: bool, tmp: Path) -> list[tuple[str, int | None, Path, Path, Path | None]]:
    """(name, locations, domain, problem, exists-form problem dir) for every instance."""
    out = []
    classical = ROOT / "domains" / "classical"
    for dom in sorted(classical.glob("*/domain.pddl")):
        probs = sorted(p for p in dom.parent.glob("p*.pddl"))
        if quick:
            probs = probs[-1:]
        for prob in probs:
            out.append((f"{dom.parent.name}/{prob.stem}", None, dom, prob, None))
    steps = [0.10, 0.04, 0.02] if quick else list(GRIDS)
    for step in steps:
        s1, s2 = GRIDS[step]
        d = tmp / f"grid_{step:g}"
        dom, prob = generate(d / "strips", side1=s1, side2=s2, boxes=3, goal="strips")
        generate(d / "exists", side1=s1, side2=s2, boxes=3, goal="exists")
        out.append((f"grid step {step:g} m", s1 * s1 + s2 * s2, Path(dom), Path(prob), d / "exists"))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=120.0, help="seconds per planner run")
    ap.add_argument("--quick", action="store_true", help="fewer instances")
    ap.add_argument("--markdown", help="also write the table to this file")
    args = ap.parse_args(argv)
    rows = []
    head = ("| instance | locations | ground actions | tampkit parse s | ground s | plan s | total s "
            "| solver calls | length | tampkit exists-goal total s | pyperplan BFS total s | length | BFS / tampkit |")
    lines = [head, "|" + "---|" * 13]
    print(head)
    print(lines[1])
    with tempfile.TemporaryDirectory() as t:
        for name, locs, dom, prob, exists_dir in instances(args.quick, Path(t)):
            tk = timed(_tampkit, dom, prob, args.limit)
            ex = timed(_tampkit, exists_dir / "domain.pddl", exists_dir / "problem.pddl", args.limit) \
                if exists_dir else None
            pp = timed(_pyperplan, dom, prob, args.limit)

            def f(d, k, fmt="{:.2f}"):
                if d is None:
                    return f">{args.limit:g}"
                v = d.get(k)
                return "-" if v is None else fmt.format(v)

            ratio = "-"
            if tk and pp and tk.get("total") and pp.get("total"):
                ratio = f"{pp['total'] / tk['total']:.1f}x"
            elif tk and pp is None:
                ratio = f">{args.limit / tk['total']:.0f}x"
            if tk and tk.get("valid") is False:
                name += " (INVALID PLAN)"
            line = (f"| {name} | {locs or '-'} | {f(tk, 'actions', '{}')} | {f(tk, 'parse')} | "
                    f"{f(tk, 'ground')} | {f(tk, 'plan')} | {f(tk, 'total')} | {f(tk, 'solver_calls', '{}')} | "
                    f"{f(tk, 'length', '{}')} | {f(ex, 'total') if exists_dir else '-'} | {f(pp, 'total')} | "
                    f"{f(pp, 'length', '{}')} | {ratio} |")
            print(line, flush=True)
            lines.append(line)
            rows.append((name, tk, ex, pp))
    note = ("\nTimes exclude interpreter start-up and imports (measured in fresh processes); "
            "'total' = parse + ground + plan (+ validation for tampkit is not included).")
    print(note)
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n" + note + "\n")
    bad = [r[0] for r in rows if r[1] and r[1].get("length") is not None and r[3]
           and r[3].get("length") is not None and r[1]["length"] != r[3]["length"]]
    if bad:
        print(f"LENGTH MISMATCH: {bad}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
