"""Benchmark: the time to encode plan steps, tampkit's planner environment against pysmt's stock walks.

    python benchmarks/encoding.py [--resolutions 0.10 0.04 0.02] [--steps 6] [--repeats 3]

For Unpack's grid at each step size: the ground task of `tampkit solve unpack resolution=R`, then
`--steps` transitions encoded and asserted by an `SmtPlanner` (the encoding `auto` picks), with
tampkit's `PlannerEnvironment` and its z3 converter (tampkit/planning/environment.py) and with
pysmt's own `Environment` and `Z3Converter`. Each measurement runs in a fresh process (a process
that has built other planners is slower: more live objects for the garbage collector), the two
alternating. Times are CPU seconds (`time.process_time`), medians of the repeats; "build" is making
the formulas (pysmt type-checks each new node then), "assert" converting them to z3 and asserting
them. Prints Markdown.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time


def _encode(resolution: float, steps: int, stock: bool) -> dict:
    from pysmt.environment import Environment
    from pysmt.solvers.z3 import Z3Converter

    from tampkit import api
    from tampkit.planning import smt

    task = api.load_problem("unpack", resolution=resolution, seed=0).task
    if stock:       # the planner exactly as before, on pysmt's own walks
        smt.PlannerEnvironment = Environment
        smt.z3_converter = lambda env, ctx: Z3Converter(env, z3_ctx=ctx)
    planner = smt.SmtPlanner(task, seed=0)
    build = assert_ = 0.0
    for t in range(steps):
        t0 = time.process_time()
        f = planner.mgr.And(planner.enc.step(t))
        t1 = time.process_time()
        planner.solver.add_assertion(f)
        build, assert_ = build + t1 - t0, assert_ + time.process_time() - t1
    return {"build": build, "assert": assert_, "encoding": planner.enc.name, "actions": len(task.actions)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolutions", type=float, nargs="+", default=[0.10, 0.04, 0.02])
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--one", nargs=2, metavar=("RESOLUTION", "STOCK"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(_encode(float(a.one[0]), a.steps, a.one[1] == "1")))
        return
    print(f"Unpack, {a.steps} steps encoded and asserted; CPU seconds, medians of {a.repeats}, a fresh process each\n")
    print("| step (m) | ground actions | encoding | pysmt's walks: build / assert / total "
          "| tampkit's: build / assert / total | speed-up |")
    print("|---|---|---|---|---|---|")
    for r in a.resolutions:
        runs: dict[bool, list[dict]] = {True: [], False: []}
        for _ in range(a.repeats):
            for stock in (True, False):
                out = subprocess.run([sys.executable, __file__, "--steps", str(a.steps), "--one", str(r),
                                      "1" if stock else "0"], capture_output=True, text=True, check=True)
                runs[stock].append(json.loads(out.stdout.splitlines()[-1]))
        cells = {}
        for stock, rows in runs.items():
            b = statistics.median(x["build"] for x in rows)
            s = statistics.median(x["assert"] for x in rows)
            cells[stock] = (b, s, b + s)
        old, new, first = cells[True], cells[False], runs[False][0]
        print(f"| {r:.2f} | {first['actions']} | {first['encoding']} | {old[0]:.3f} / {old[1]:.3f} / {old[2]:.3f} "
              f"| {new[0]:.3f} / {new[1]:.3f} / {new[2]:.3f} | {old[2] / new[2]:.1f}x |", flush=True)


if __name__ == "__main__":
    main()
