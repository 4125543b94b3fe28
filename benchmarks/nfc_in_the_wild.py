"""The NFC in the wild: its verdicts on the queries plain IDTMP asks while solving the shipped packs.

    python benchmarks/nfc_in_the_wild.py                                   # the shipped NFC, all five packs
    python benchmarks/nfc_in_the_wild.py --checkpoint a.safetensors --checkpoint b.safetensors
    python benchmarks/nfc_in_the_wild.py --packs unpack clutter --resolution 0.04

Each pack is solved with plain IDTMP (`feasibility=motion`), and every candidate plan it checks is
recorded (Idtmp._check is wrapped from outside). Then every step of every plan is asked, as a screen
asks it, from the world state it is asked in, and labelled by the motion checker with the solve's
settings and seed (the refiner's own answers: its answers do not depend on the order of queries).
After a feasible step the state follows the motion planner's trajectory and grasp; after an infeasible
one the plan goes on symbolically, as a screen sees it (those steps are counted apart: a wrong verdict
there costs a screen less, since the plan fails anyway). A place whose pick failed has no grasp to
hold the body with and is left unlabelled (counted). A prefix shared by plans is asked once.

Each checkpoint's network then answers the same queries in one batch (threshold --beta, 0.5; every
query answered, none abstained), and the benchmark prints a Markdown table per checkpoint: queries,
feasible share, accuracy, false feasible and false infeasible (fractions of all of the pack's queries),
and the share the `nfc` checker would abstain on (outside the card's trained ranges: passed to the
refiner unscreened), per pack and overall. A pack whose grid is
too large at --resolution (a size limit) is solved at its default resolution instead, and says so.
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Iterator, Sequence

PACKS = ("unpack", "clutter", "regrasp", "pack", "stack")


@dataclass
class PackQueries:
    """The labelled queries of one pack: the scene, each query and the motion checker's verdict."""

    pack: str
    resolution: float | None
    scene: object
    queries: list = field(default_factory=list)
    labels: list[bool] = field(default_factory=list)
    after_failure: list[bool] = field(default_factory=list)   # asked after an infeasible step of its plan
    reasons: list[str] = field(default_factory=list)          # the motion checker's failure kind ("" if feasible)
    unlabelled: int = 0         # places whose pick had failed: no grasp to hold the body with
    plans: int = 0
    solved: bool = False
    plan_length: int = 0
    seconds: float = 0.0
    note: str = ""


@contextmanager
def recording(plans: list) -> Iterator[None]:
    """While active, every candidate plan IDTMP checks is appended to plans (wrapping Idtmp._check)."""
    from tampkit.strategies.idtmp import Idtmp

    original = Idtmp._check

    def check(self, problem, pipeline, plan, *args, **kwargs):
        plans.append(list(plan))
        return original(self, problem, pipeline, plan, *args, **kwargs)

    Idtmp._check = check  # type: ignore[method-assign]
    try:
        yield
    finally:
        Idtmp._check = original  # type: ignore[method-assign]


def label_plans(problem, plans: list, refiner, out: PackQueries) -> None:
    """Ask every step of every plan, from the state it is asked in, and label it with the refiner.

    Up to a plan's first infeasible step the state follows the refiner's trajectories and grasps (what
    IDTMP's refiner is asked). After it the plan goes on as a screen sees it: symbolically, the robot
    at its initial configuration; a step the refiner then refuses only because that start collides,
    and a place whose pick failed (no grasp to hold the body with), are states no refiner is ever in
    and stay unlabelled. A prefix shared by plans is asked once.
    """
    from tampkit.core.failure import FailureKind
    from tampkit.core.state import WorldState

    iface = problem.interface
    home = tuple(problem.scene.robot.initial_configuration)
    seen: dict[tuple, object] = {}
    for plan in plans:
        state = iface.initial_state()
        failed = False
        for i, a in enumerate(plan):
            key = tuple(x.index for x in plan[: i + 1])
            if key in seen:
                state, failed = seen[key]  # type: ignore[misc]
                continue
            q = iface.query(a, state)
            res = None
            if q is not None and (q.kind == "pick" or state.grasp is not None):
                res = refiner.check(q)
                kind = res.failure.kind if res.failure is not None else None
                if failed and not res.feasible and kind is FailureKind.START:
                    out.unlabelled += 1
                else:
                    out.queries.append(q)
                    out.labels.append(bool(res.feasible))
                    out.after_failure.append(failed)
                    out.reasons.append("" if res.feasible or kind is None else kind.value)
            elif q is not None:
                out.unlabelled += 1
            if q is not None:
                ok = res is not None and res.feasible
                state = iface.advance(q, state, res if ok else None)
                if not ok:
                    # the refiner never reaches this state: the screen's view of it, the robot at home
                    failed = True
                    state = WorldState(state.poses, home, state.held, state.grasp, state.held_pose)
            seen[key] = (state, failed)


def collect(pack: str, resolution: float | None, seed: int = 0, time_limit: float = 120.0,
            overrides: Sequence[str] = ()) -> PackQueries:
    """Solve pack with plain IDTMP and label every step of every candidate plan it checked."""
    from tampkit import config
    from tampkit.core.limits import LimitReached, TimeLimitOverrun
    from tampkit.plugins.manager import registry
    from tampkit import from_config as solving
    from tampkit.tamp.pipeline import build_pipeline

    reg = registry()
    base = [f"domain={pack}", "feasibility=motion", f"seed={seed}", f"time_limit={time_limit}", *overrides]
    tried = [resolution, None] if resolution is not None else [None]
    note = ""
    for res in tried:
        cfg = config.compose(base + ([f"resolution={res}"] if res is not None else []), reg)
        try:
            problem = solving.load(cfg, reg)
        except (LimitReached, TimeLimitOverrun) as exc:   # too large a grid: the pack's own default instead
            if res is None:
                raise
            note = f"resolution {res}: {exc}; "
            continue
        out = PackQueries(pack, float(cfg.resolution), problem.scene, note=note)
        plans: list = []
        t0 = time.perf_counter()
        with recording(plans):
            result = solving.solve(cfg, reg, problem=problem)
        out.seconds = time.perf_counter() - t0
        out.solved = bool(result.solved)
        out.plan_length = len(result.steps)
        out.plans = len(plans)
        pipeline, _ = build_pipeline(["motion"], reg, problem.scene, config.plain(cfg.checkers) or {}, seed)
        try:
            label_plans(problem, plans, pipeline.refiner, out)
        finally:
            pipeline.close()
        return out
    raise RuntimeError(f"{pack}: no resolution could be loaded ({note})")


@dataclass
class Scores:
    """Counts of one checkpoint's verdicts against the labels."""

    n: int = 0
    feasible: int = 0
    correct: int = 0
    false_feasible: int = 0
    false_infeasible: int = 0
    abstained: int = 0

    def add(self, label: bool, verdict: bool) -> None:
        """Count one (label, verdict) pair."""
        self.n += 1
        self.feasible += label
        self.correct += label == verdict
        self.false_feasible += verdict and not label
        self.false_infeasible += label and not verdict

    def cells(self) -> list[str]:
        """The table cells: queries, feasible share, accuracy, false feasible, false infeasible."""
        if not self.n:
            return ["0", "-", "-", "-", "-", "-"]
        pct = [100.0 * v / self.n for v in (self.feasible, self.correct, self.false_feasible, self.false_infeasible,
                                            self.abstained)]
        return [str(self.n)] + [f"{v:.1f} %" for v in pct]


def verdicts(data: PackQueries, checkpoint: str, beta: float = 0.5) -> list[bool]:
    """The checkpoint's verdicts (p(feasible) > beta) on the pack's queries, in one batch."""
    return [p > beta for p in probabilities(data, checkpoint)]


def probabilities(data: PackQueries, checkpoint: str) -> list[float]:
    """The network's p(feasible) for each of the pack's queries, in one batch (none abstained)."""
    return [float(r.probability) for r in _answers(data, checkpoint, abstain=False)]


def abstentions(data: PackQueries, checkpoint: str) -> list[bool]:
    """Which of the pack's queries the checker abstains on (outside the card's trained ranges)."""
    return [bool(r.details.get("abstained")) for r in _answers(data, checkpoint, abstain=True)]


def _answers(data: PackQueries, checkpoint: str, abstain: bool) -> list:
    from tampkit.core.feasibility import CheckerContext
    from tampkit.plugins.manager import registry

    if not data.queries:
        return []
    spec = registry().get("checkers", "nfc", key="checkers")
    checker = spec.factory(CheckerContext(data.scene, {"checkpoint": checkpoint, "abstain": abstain}, 0))
    try:
        return checker.check_batch(data.queries)
    finally:
        checker.close()


def score(data: PackQueries, verdict: Sequence[bool]) -> Scores:
    """The Scores of verdicts against the pack's labels."""
    s = Scores()
    for label, v in zip(data.labels, verdict):
        s.add(label, v)
    return s


def table(rows: list[tuple[str, Scores]], title: str) -> str:
    """A Markdown table of per-pack scores (and the overall row)."""
    head = "| pack | queries | feasible | accuracy | false feasible | false infeasible | would abstain |"
    lines = [f"**{title}**", "", head, "|---|---:|---:|---:|---:|---:|---:|"]
    lines += ["| " + " | ".join([name, *s.cells()]) + " |" for name, s in rows]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Collect, label and score; print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packs", nargs="+", default=list(PACKS), help="shipped packs (default: all five)")
    ap.add_argument("--resolution", type=float, default=0.02, help="grid resolution where the pack allows it")
    ap.add_argument("--checkpoint", action="append", default=None,
                    help="an NFC checkpoint (repeatable; default: the shipped one)")
    ap.add_argument("--beta", type=float, default=0.5, help="a step is feasible when p(feasible) > beta")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--errors", action="store_true", help="list the queries each checkpoint misjudges")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds per solve")
    ap.add_argument("--cache", help="a file for the labelled queries: read if it exists (same packs, resolution "
                                    "and seed), else written, so that other checkpoints skip the solves")
    args = ap.parse_args(argv)
    checkpoints = args.checkpoint or [""]
    data = _cached(args) if args.cache else None
    fresh = data is None
    data = data or []
    for pack in args.packs if fresh else []:
        d = collect(pack, args.resolution, args.seed, args.time_limit)
        data.append(d)
    if fresh and args.cache:
        _save(args, data)
    for d in data:
        pack = d.pack
        print(f"{pack}: resolution {d.resolution}, {'solved' if d.solved else 'NOT solved'} "
              f"({d.plan_length} actions) in {d.seconds:.1f} s, {d.plans} candidate plans, {len(d.queries)} "
              f"labelled queries ({sum(d.after_failure)} after a failed step, {sum(d.labels)} feasible), "
              f"{d.unlabelled} unlabelled" + (f" [{d.note.rstrip('; ')}]" if d.note else ""), flush=True)
    for ckpt in checkpoints:
        rows, used = [], []
        total, total_used = Scores(), Scores()
        wrong = []
        for d in data:
            probs = probabilities(d, ckpt)
            s = score(d, [p > args.beta for p in probs])
            passed = abstentions(d, ckpt)
            s.abstained = sum(passed)
            # what the checker tells the planner in a solve: an abstained query is passed on, "feasible"
            u = score(d, [a or p > args.beta for p, a in zip(probs, passed)])
            u.abstained = s.abstained
            used.append((f"{d.pack} ({d.resolution:g} m)", u))
            for k in ("n", "feasible", "correct", "false_feasible", "false_infeasible", "abstained"):
                setattr(total_used, k, getattr(total_used, k) + getattr(u, k))
            wrong += [f"- {d.pack}: {_describe(q)}: motion {'feasible' if ok else 'infeasible'}, p = {p:.3f}"
                      + (f" ({why})" if why else "") + (" (after a failed step)" if late else "")
                      for q, ok, p, late, why in zip(d.queries, d.labels, probs, d.after_failure, d.reasons)
                      if (p > args.beta) != ok]
            rows.append((f"{d.pack} ({d.resolution:g} m)", s))
            for k in ("n", "feasible", "correct", "false_feasible", "false_infeasible", "abstained"):
                setattr(total, k, getattr(total, k) + getattr(s, k))
        rows.append(("all", total))
        used.append(("all", total_used))
        print()
        print(table(rows, f"checkpoint: {ckpt or 'shipped'} (threshold {args.beta:g}), the network alone"))
        print()
        print(table(used, f"checkpoint: {ckpt or 'shipped'}, as the `nfc` checker answers in a solve (abstained "
                          "queries passed on as feasible)"))
        if args.errors and wrong:
            print()
            print("\n".join(wrong))
    return 0


def _describe(q) -> str:
    """A query in a few words: kind, body, direction, where, and what the hand holds."""
    x, y, z = q.target_pose.position
    held = f", holding {q.state.held}" if q.state.held and q.kind == "pick" else ""
    return f"{q.kind} {q.body} {q.direction} at ({x:.3f}, {y:.3f}, {z:.3f}){held}"


def _key(args) -> dict:
    import tampkit

    return {"packs": list(args.packs), "resolution": args.resolution, "seed": args.seed,
            "time_limit": args.time_limit, "tampkit": tampkit.__version__}


def _cached(args) -> list[PackQueries] | None:
    """The cache's labelled queries if it was made for these arguments, else None."""
    import pickle
    from pathlib import Path

    path = Path(args.cache)
    if not path.is_file():
        return None
    with path.open("rb") as f:
        key, data = pickle.load(f)     # a file this script wrote: trusted like the script itself
    return data if key == _key(args) else None


def _save(args, data: list[PackQueries]) -> None:
    import os
    import pickle
    from pathlib import Path

    path = Path(args.cache)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as f:
        pickle.dump((_key(args), data), f)
    os.replace(tmp, path)


if __name__ == "__main__":
    raise SystemExit(main())
