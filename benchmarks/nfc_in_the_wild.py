"""The NFC in the wild: its verdicts on the queries plain IDTMP asks while solving the shipped packs.

    python benchmarks/nfc_in_the_wild.py --cache wild.pkl                  # the shipped NFC, all five packs
    python benchmarks/nfc_in_the_wild.py --cache wild.pkl --checkpoint a.safetensors --checkpoint b.safetensors
    python benchmarks/nfc_in_the_wild.py --packs unpack --seeds 0 --resolutions 0.04 --generalisation relevant

Each pack is solved with plain IDTMP (`feasibility=motion`) once per seed (--seeds), grid resolution
(--resolutions) and generalisation (--generalisation: `relevant`, plain IDTMP's default, and `state`,
under which it checks many more candidate plans), and every candidate plan it checks is recorded
(Idtmp._check is wrapped from outside). Then every step of every plan is asked, as a screen asks it,
from the world state it is asked in, and labelled by the motion checker with the solve's settings and
seed (the refiner's own answers: its answers do not depend on the order of queries). After a feasible
step the state follows the motion planner's trajectory and grasp; after an infeasible one the plan
goes on symbolically, as a screen sees it (those steps are counted apart: a wrong verdict there costs
a screen less, since the plan fails anyway). A place whose pick failed has no grasp to hold the body
with and is left unlabelled (counted). A prefix shared by plans is asked once.

A query asked by several solves (the same kind, body, direction and target pose from the same world
state: every movable body's pose, the robot's joints, what it holds and how) is scored once, with the
label of the first solve that asked it (solves in the order pack, generalisation, resolution, seed,
whatever order the options list them in); the script says how many queries were asked, how many were unique, and how many repeats the motion
checker labelled otherwise than the first time (its answers depend on the solve's seed).

Each checkpoint's network then answers the same queries (threshold --beta, 0.5; every query
answered, none abstained, no occupancy rule), and the benchmark prints a Markdown table per checkpoint: unique queries,
feasible share, accuracy with its 95 % Wilson interval, false feasible, and false infeasible with its
interval (fractions of all of the pack's queries), and the share the `nfc` checker would abstain on
(outside the card's trained ranges: passed to the refiner unscreened), per pack and overall; then
the same for what the checker tells the planner in a solve (a placing pose that meets another body
refused by geometry, `checkers.nfc.occupancy`; an abstained query passed on as feasible). --breakdown adds a table per pack by the query's kind (pick, place), by whether it was
asked after a refused step of its plan, and by the generalisation of the solve that first asked it; --errors lists every misjudged query.
--as-labelled asks each query the network misjudges again as a dataset labels a scene: the body
picked at the query's target pose in the same direction, from the robot's initial configuration with
nothing in hand (the checkpoint card's motion settings). It tells apart the errors that are the
network's own (it is wrong about what it was trained to answer) from those where the step differs from
what a dataset asks (the arm elsewhere, a body in hand), which no training on such datasets can fix.

A pack whose grid is too large at a resolution (a size limit, or grounding past --time-limit) is
solved at its default resolution instead, and says so; where that default is one of --resolutions
the fallback would repeat that solve and is skipped. Once a resolution has failed to load for a
pack it is not tried again for the pack's other seeds and generalisations.

--cache FILE keeps each solve's labelled queries, written after every solve, so that other
checkpoints (or a run cut short) skip the solves already made: a solve is read from the cache when
its pack, resolution, seed and generalisation match, and the others are run and added. A cache made
with another --time-limit or tampkit version is refused (exit status 2), as is a file that is not a
cache this script wrote.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Iterator, Sequence

PACKS = ("unpack", "clutter", "regrasp", "pack", "stack")
GENERALISATIONS = ("relevant", "state")
CACHE_FORMAT = 2


@dataclass
class PackQueries:
    """The labelled queries of one solve of a pack: the scene, each query and the motion checker's verdict."""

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
    seed: int = 0
    generalisation: str = ""    # "" : the strategy's default
    skipped: bool = False       # not solved: its resolution did not load and the fallback repeats another solve
    load_failure: str = ""      # why the resolution asked for did not load ("" : it did)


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


def default_resolution(pack: str, overrides: Sequence[str] = ()) -> float:
    """The grid resolution the pack is solved at when none is given."""
    from tampkit import config
    from tampkit.plugins.manager import registry

    return float(config.compose([f"domain={pack}", *overrides], registry()).resolution)


def collect(pack: str, resolution: float | None, seed: int = 0, time_limit: float = 120.0,
            overrides: Sequence[str] = (), generalisation: str | None = None, fallback: bool = True,
            known_failure: str = "") -> PackQueries:
    """Solve pack with plain IDTMP and label every step of every candidate plan it checked.

    A resolution that does not load (a size limit, or grounding past the time limit) falls back to
    the pack's default; with fallback=False the solve is skipped instead (PackQueries.skipped, the
    reason in note). known_failure: the reason that resolution already failed for this pack (it is
    not tried again).
    """
    from tampkit import config
    from tampkit.core.limits import LimitReached, TimeLimitOverrun
    from tampkit.plugins.manager import registry
    from tampkit import from_config as solving
    from tampkit.tamp.pipeline import build_pipeline

    reg = registry()
    gen = [f"generalisation={generalisation}"] if generalisation else []
    base = [f"domain={pack}", "feasibility=motion", f"seed={seed}", f"time_limit={time_limit}", *gen, *overrides]
    tried = [resolution, None] if resolution is not None else [None]
    note = failure = ""
    if known_failure and resolution is not None:
        tried, failure = [None], known_failure
        note = f"resolution {resolution:g}: {failure} (as before); "
    for res in tried:
        if res is None and resolution is not None and not fallback:
            return PackQueries(pack, resolution, None, note=note, seed=seed, generalisation=generalisation or "",
                               skipped=True, load_failure=failure)
        cfg = config.compose(base + ([f"resolution={res}"] if res is not None else []), reg)
        try:
            problem = solving.load(cfg, reg)
        except (LimitReached, TimeLimitOverrun) as exc:   # too large a grid: the pack's own default instead
            if res is None:
                raise
            failure = str(exc)
            note = f"resolution {res:g}: {exc}; "
            continue
        out = PackQueries(pack, float(cfg.resolution), problem.scene, note=note, seed=seed,
                          generalisation=generalisation or "", load_failure=failure)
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


def query_key(q) -> tuple:
    """What makes two queries the same: kind, body, direction, target pose and the whole world state."""
    def r(v) -> tuple:
        return tuple(round(float(x), 6) for x in v)

    st = q.state
    grasp = None if st.grasp is None else (st.grasp.direction, r(st.grasp.body_in_hand.position),
                                           r(st.grasp.body_in_hand.orientation))
    poses = tuple(sorted((b, r(p.position), r(p.orientation)) for b, p in st.poses.items()))
    return (q.kind, q.body, q.direction, r(q.target_pose.position), r(q.target_pose.orientation), poses,
            r(st.configuration), st.held, grasp)


@dataclass
class Unique:
    """The distinct queries of a pack's solves: (solve index, query index) of each one's first asking."""

    kept: list[tuple[int, int]] = field(default_factory=list)
    asked: int = 0
    relabelled: int = 0      # repeats the motion checker labelled otherwise than the first time


def unique(solves: Sequence[PackQueries]) -> Unique:
    """The distinct queries over solves, each at its first asking (solves in the order given)."""
    first: dict[tuple, bool] = {}
    u = Unique()
    for si, d in enumerate(solves):
        for qi, (q, label) in enumerate(zip(d.queries, d.labels)):
            u.asked += 1
            k = query_key(q)
            if k in first:
                u.relabelled += first[k] != label
                continue
            first[k] = label
            u.kept.append((si, qi))
    return u


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95 % for z = 1.96) of a proportion k / n."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


@dataclass
class Scores:
    """Counts of one checkpoint's verdicts against the labels."""

    n: int = 0
    feasible: int = 0
    correct: int = 0
    false_feasible: int = 0
    false_infeasible: int = 0
    abstained: int = 0
    after_failure: int = 0

    def add(self, label: bool, verdict: bool, abstained: bool = False, after_failure: bool = False) -> None:
        """Count one (label, verdict) pair."""
        self.n += 1
        self.feasible += label
        self.correct += label == verdict
        self.false_feasible += verdict and not label
        self.false_infeasible += label and not verdict
        self.abstained += abstained
        self.after_failure += after_failure

    def __iadd__(self, other: "Scores") -> "Scores":
        for k in ("n", "feasible", "correct", "false_feasible", "false_infeasible", "abstained", "after_failure"):
            setattr(self, k, getattr(self, k) + getattr(other, k))
        return self

    def cells(self) -> list[str]:
        """The table cells: queries, feasible share, accuracy [interval], false feasible, false infeasible
        [interval], would abstain."""
        if not self.n:
            return ["0", "-", "-", "-", "-", "-"]

        def pct(k: int) -> str:
            return f"{100.0 * k / self.n:.1f} %"

        def interval(k: int) -> str:
            lo, hi = wilson(k, self.n)
            return f"{pct(k)} [{100 * lo:.1f}, {100 * hi:.1f}]"

        n = f"{self.n} ({self.after_failure})" if self.after_failure else str(self.n)
        return [n, pct(self.feasible), interval(self.correct), pct(self.false_feasible),
                interval(self.false_infeasible), pct(self.abstained)]


def verdicts(data: PackQueries, checkpoint: str, beta: float = 0.5) -> list[bool]:
    """The checkpoint's verdicts (p(feasible) > beta) on the pack's queries, in one batch."""
    return [p > beta for p in probabilities(data, checkpoint)]


def probabilities(data: PackQueries, checkpoint: str) -> list[float]:
    """The network's p(feasible) for each of the pack's queries, in one batch (none abstained, no occupancy rule)."""
    return [float(r.probability) for r in _answers(data, checkpoint, abstain=False, occupancy=False)]


def checker_answers(data: PackQueries, checkpoint: str) -> list[tuple[bool, bool]]:
    """(abstained, refused as occupied) for each of the pack's queries, as the `nfc` checker answers in a solve."""
    return [(bool(r.details.get("abstained")), bool(r.details.get("occupied")))
            for r in _answers(data, checkpoint, abstain=True)]


def _answers(data: PackQueries, checkpoint: str, abstain: bool, occupancy: bool = True) -> list:
    from tampkit.core.feasibility import CheckerContext
    from tampkit.plugins.manager import registry

    if not data.queries:
        return []
    spec = registry().get("checkers", "nfc", key="checkers")
    checker = spec.factory(CheckerContext(data.scene, {"checkpoint": checkpoint, "abstain": abstain,
                                                       "occupancy": occupancy}, 0))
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


HEAD = ("| {first} | queries (after a refused step) | feasible | accuracy [95 % CI] | false feasible "
        "| false infeasible [95 % CI] | would abstain |")


def table(rows: list[tuple[str, Scores]], title: str, first: str = "pack") -> str:
    """A Markdown table of per-pack scores (and the overall row)."""
    lines = [f"**{title}**", "", HEAD.format(first=first), "|---|---:|---:|---:|---:|---:|---:|"]
    lines += ["| " + " | ".join([name, *s.cells()]) + " |" for name, s in rows]
    return "\n".join(lines)


@dataclass
class Answer:
    """One unique query with its label and a checkpoint's answers."""

    pack: str
    query: object
    label: bool
    after_failure: bool
    reason: str
    p: float
    abstained: bool
    solve: str              # the first solve that asked it, in a few words
    generalisation: str = ""    # that solve's generalisation
    occupied: bool = False      # the checker refuses it by geometry (a placing pose that meets a body)
    scene: object = None        # that solve's scene and seed
    seed: int = 0


def answers(solves: Sequence[PackQueries], u: Unique, checkpoint: str) -> list[Answer]:
    """The checkpoint's answers on a pack's unique queries (each solve's queries in one batch)."""
    probs = [probabilities(d, checkpoint) for d in solves]
    used = [checker_answers(d, checkpoint) for d in solves]
    out = []
    for si, qi in u.kept:
        d = solves[si]
        abstained, occupied = used[si][qi]
        out.append(Answer(d.pack, d.queries[qi], d.labels[qi], d.after_failure[qi], d.reasons[qi],
                          probs[si][qi], abstained, _solve_name(d), d.generalisation, occupied, d.scene, d.seed))
    return out


def scores(rows: Sequence[Answer], beta: float, used: bool = False) -> Scores:
    """The Scores of answers: the network alone, or as the checker answers (used: occupied placing poses
    refused by geometry, abstained queries passed as feasible)."""
    s = Scores()
    for a in rows:
        verdict = (not a.occupied and (a.abstained or a.p > beta)) if used else a.p > beta
        s.add(a.label, verdict, a.abstained, a.after_failure)
    return s


def _solve_name(d: PackQueries) -> str:
    return f"{d.generalisation or 'default'}, {d.resolution:g} m, seed {d.seed}"


def plan_solves(packs: Sequence[str], seeds: Sequence[int], resolutions: Sequence[float],
                generalisations: Sequence[str]) -> list[tuple[str, str, float, int]]:
    """The solves to make, as (pack, generalisation, resolution, seed), in the order they are scored.

    That order does not depend on the order the options were given in (generalisations as in
    GENERALISATIONS, resolutions and seeds ascending), so that a query's first asking, and with it
    its label, is the same however they were listed.
    """
    gens = sorted(generalisations, key=GENERALISATIONS.index)
    return [(p, g, r, s) for p in packs for g in gens for r in sorted(resolutions) for s in sorted(seeds)]


def main(argv: Sequence[str] | None = None) -> int:
    """Collect, label and score; print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packs", nargs="+", default=list(PACKS), choices=PACKS, help="shipped packs (default: all five)")
    ap.add_argument("--resolutions", "--resolution", nargs="+", type=float, default=[0.02, 0.04],
                    help="grid resolutions, where the pack allows them (default: 0.02 0.04)")
    ap.add_argument("--seeds", "--seed", nargs="+", type=int, default=[0, 1, 2], help="solve seeds (default: 0 1 2)")
    ap.add_argument("--generalisation", nargs="+", default=list(GENERALISATIONS), choices=GENERALISATIONS,
                    help="plain IDTMP's generalisations (default: relevant state)")
    ap.add_argument("--checkpoint", action="append", default=None,
                    help="an NFC checkpoint (repeatable; default: the shipped one)")
    ap.add_argument("--beta", type=float, default=0.5, help="a step is feasible when p(feasible) > beta")
    ap.add_argument("--errors", action="store_true", help="list the queries each checkpoint misjudges")
    ap.add_argument("--breakdown", action="store_true",
                    help="per pack, by the query's kind, by whether it follows a refused step and by the "
                         "generalisation of the solve that first asked it")
    ap.add_argument("--as-labelled", action="store_true",
                    help="ask each misjudged query again as a dataset labels a scene (the body picked at its "
                         "target pose from the initial configuration, nothing in hand): how many of the "
                         "network's errors are the training label's own answer")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds per solve")
    ap.add_argument("--cache", help="a file for each solve's labelled queries: solves found there are read, "
                                    "the others run and added")
    args = ap.parse_args(argv)
    for name in ("resolutions", "seeds", "generalisation", "packs"):
        setattr(args, name, list(dict.fromkeys(getattr(args, name))))
    checkpoints = args.checkpoint or [""]
    cache: dict = {}
    if args.cache:
        try:
            cache = _cached(args)
        except CacheError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    planned = plan_solves(args.packs, args.seeds, args.resolutions, args.generalisation)
    done = sum(k in cache for k in planned)
    if args.cache:
        print(f"cache {args.cache}: {done} of {len(planned)} solves read, {len(planned) - done} to run", flush=True)
    defaults = {p: default_resolution(p) for p in args.packs}
    # seed outermost, so that a run cut short has every pack at its first seeds
    for key in sorted((k for k in planned if k not in cache), key=lambda k: k[3]):
        pack, gen, res, seed = key
        failed = next((d.load_failure for (p, _, r, _), d in cache.items() if p == pack and r == res
                       and d.load_failure), "")
        d = collect(pack, res, seed, args.time_limit, generalisation=gen,
                    fallback=not (defaults[pack] in args.resolutions and defaults[pack] != res), known_failure=failed)
        cache[key] = d
        if args.cache:
            _save(args, cache)
        print("solved: " + _solve_line(d), file=sys.stderr, flush=True)
    solves_of = {p: [cache[k] for k in planned if k[0] == p and not cache[k].skipped] for p in args.packs}
    for k in planned:
        print(_solve_line(cache[k]))
    print()
    uniq = {p: unique(solves_of[p]) for p in args.packs}
    for p in args.packs:
        u = uniq[p]
        print(f"{p}: {u.asked} queries asked over {len(solves_of[p])} solves, {len(u.kept)} unique"
              f" ({u.relabelled} repeats labelled otherwise than at their first asking)")
    for ckpt in checkpoints:
        name = ckpt or "shipped"
        rows, used, brk = [], [], []
        all_answers: list[Answer] = []
        wrong = []
        for p in args.packs:
            ans = answers(solves_of[p], uniq[p], ckpt)
            all_answers += ans
            res = sorted({d.resolution for d in solves_of[p]})
            label = f"{p} ({', '.join(f'{r:g}' for r in res)} m)" if res else p
            rows.append((label, scores(ans, args.beta)))
            used.append((label, scores(ans, args.beta, used=True)))
            for sub, keep in (("pick", lambda a: a.query.kind == "pick"), ("place", lambda a: a.query.kind == "place"),
                              ("before any refusal", lambda a: not a.after_failure),
                              ("after a refused step", lambda a: a.after_failure),
                              *((f"first asked under {g}", lambda a, g=g: a.generalisation == g)
                                for g in sorted(set(args.generalisation), key=GENERALISATIONS.index)
                                if len(set(args.generalisation)) > 1)):
                brk.append((f"{p}: {sub}", scores([a for a in ans if keep(a)], args.beta)))
            wrong += [f"- {a.pack}: {_describe(a.query)}: motion {'feasible' if a.label else 'infeasible'}, "
                      f"p = {a.p:.3f}" + (f" ({a.reason})" if a.reason else "")
                      + (" (after a failed step)" if a.after_failure else "")
                      + (" (abstained)" if a.abstained else "") + f" [{a.solve}]"
                      for a in ans if (a.p > args.beta) != a.label]
        rows.append(("all", scores(all_answers, args.beta)))
        used.append(("all", scores(all_answers, args.beta, used=True)))
        print()
        print(table(rows, f"checkpoint: {name} (threshold {args.beta:g}), the network alone"))
        print()
        print(table(used, f"checkpoint: {name}, as the `nfc` checker answers in a solve (placing poses that "
                          "meet a body refused by geometry, abstained queries passed on as feasible)"))
        if args.breakdown:
            print()
            print(table(brk, f"checkpoint: {name}, the network alone, by kind and by place in the plan", "subset"))
        if args.as_labelled:
            per = []
            for p in args.packs:
                bad = [a for a in all_answers if a.pack == p and (a.p > args.beta) != a.label]
                print(f"asking {len(bad)} misjudged {p} queries as a dataset asks them ...", file=sys.stderr, flush=True)
                per.append((p, bad, as_labelled(bad, ckpt)))
            print()
            print(as_labelled_table(per, f"checkpoint: {name}, the network's wrong answers asked again as a "
                                         "dataset labels a scene (a pick from the initial configuration)"))
        if args.errors and wrong:
            print()
            print(error_table([a for a in all_answers if (a.p > args.beta) != a.label],
                              f"checkpoint: {name}, the misjudged queries by kind"))
            print()
            print("\n".join(wrong))
    return 0


def as_labelled(wrong: Sequence[Answer], checkpoint: str) -> list[bool]:
    """The motion checker's answer to each query asked as a dataset asks it: the body picked where the
    query would leave it (its target pose), in the same direction, the other bodies where they are, from
    the robot's initial configuration with nothing in hand; the checkpoint card's motion settings, the
    solve's seed. A place that would put the body inside another is infeasible (a dataset's `occupied`)."""
    from tampkit.core.feasibility import CheckerContext
    from tampkit.core.state import WorldState
    from tampkit.feasibility.checkpoint import read_checkpoint
    from tampkit.feasibility.learned import SHIPPED
    from tampkit.feasibility.motion import MotionChecker

    motion = {**read_checkpoint(checkpoint or SHIPPED["nfc"]).card.get("motion", {}), "culprit_analysis": False}
    checkers: dict[int, MotionChecker] = {}
    out = []
    try:
        for a in wrong:
            q, scene = a.query, a.scene
            checker = checkers.get(id(scene))
            if checker is None:
                checker = checkers[id(scene)] = MotionChecker(CheckerContext(scene, motion, a.seed))
            checker.use_scene(scene, a.seed)
            state = WorldState({**q.state.poses, q.body: q.target_pose}, tuple(scene.robot.initial_configuration))
            if q.kind == "place":
                checker.world.set_state(state)
                if checker.world.body_collisions(q.body, q.target_pose):
                    out.append(False)     # put inside another body: a dataset labels it occupied, not planned
                    continue
            out.append(bool(checker.check(replace(q, kind="pick", state=state, held=None)).feasible))
    finally:
        for c in checkers.values():
            c.close()
    return out


def as_labelled_table(rows: list[tuple[str, Sequence[Answer], list[bool]]], title: str) -> str:
    """Per pack: the network's wrong answers, and how many of them match the label a dataset would give."""
    lines = [f"**{title}**", "", "| pack | false infeasible | ... infeasible as a dataset asks it | false feasible "
             "| ... feasible as a dataset asks it |", "|---|---:|---:|---:|---:|"]
    for name, wrong, again in rows:
        fi = [g for a, g in zip(wrong, again) if a.label]
        ff = [g for a, g in zip(wrong, again) if not a.label]
        share = lambda k, n: f"{k} ({100 * k / n:.0f} %)" if n else "0"      # noqa: E731
        lines.append(f"| {name} | {len(fi)} | {share(fi.count(False), len(fi))} | {len(ff)} | "
                     f"{share(ff.count(True), len(ff))} |")
    return "\n".join(lines)


def error_table(wrong: Sequence[Answer], title: str) -> str:
    """A Markdown table counting misjudged queries by pack, error, kind, direction and the motion checker's reason."""
    from collections import Counter

    count = Counter((a.pack, "false infeasible" if a.label else "false feasible", a.query.kind,
                     a.query.direction, a.reason or "-", a.after_failure) for a in wrong)
    lines = [f"**{title}**", "", "| pack | error | kind | direction | motion's reason | after a refused step | count |",
             "|---|---|---|---|---|---|---:|"]
    lines += [f"| {p} | {e} | {k} | {d} | {r} | {'yes' if late else 'no'} | {n} |"
              for (p, e, k, d, r, late), n in sorted(count.items(), key=lambda kv: (kv[0][0], -kv[1], kv[0]))]
    return "\n".join(lines)


def _solve_line(d: PackQueries) -> str:
    if d.skipped:
        return (f"{d.pack} ({d.generalisation}, seed {d.seed}): skipped [{d.note.rstrip('; ')}; its fallback "
                "would repeat the solve at the default resolution]")
    return (f"{d.pack} ({d.generalisation}, seed {d.seed}): resolution {d.resolution:g}, "
          f"{'solved' if d.solved else 'NOT solved'} ({d.plan_length} actions) in {d.seconds:.1f} s, {d.plans} "
          f"candidate plans, {len(d.queries)} labelled queries ({sum(d.after_failure)} after a failed step, "
          f"{sum(d.labels)} feasible), {d.unlabelled} unlabelled"
          + (f" [{d.note.rstrip('; ')}]" if d.note else ""))


def _describe(q) -> str:
    """A query in a few words: kind, body, direction, where, and what the hand holds."""
    x, y, z = q.target_pose.position
    held = f", holding {q.state.held}" if q.state.held and q.kind == "pick" else ""
    return f"{q.kind} {q.body} {q.direction} at ({x:.3f}, {y:.3f}, {z:.3f}){held}"


class CacheError(Exception):
    """A --cache file this run cannot use: named, with the fault."""


def _key(args) -> dict:
    """What a cache's solves depend on besides their own pack, generalisation, resolution and seed."""
    import tampkit

    return {"format": CACHE_FORMAT, "time_limit": args.time_limit, "tampkit": tampkit.__version__}


def _cached(args) -> dict:
    """The cache's solves, keyed (pack, generalisation, resolution, seed); {} if there is no file yet."""
    import pickle
    from pathlib import Path

    path = Path(args.cache)
    if not path.exists():
        return {}
    try:
        with path.open("rb") as f:
            stored = pickle.load(f)     # a file this script wrote: trusted like the script itself
    except Exception as exc:
        raise CacheError(f"{path}: not a cache this script wrote ({type(exc).__name__}: {exc})") from None
    if not (isinstance(stored, dict) and isinstance(stored.get("key"), dict) and isinstance(stored.get("solves"), dict)):
        raise CacheError(f"{path}: a cache of an older version of this script (one seed, resolution and "
                         "generalisation); delete it or pass another --cache")
    key, want = stored["key"], _key(args)
    diff = [f"{k} {key.get(k)!r} (this run: {v!r})" for k, v in want.items() if key.get(k) != v]
    if diff:
        raise CacheError(f"{path}: made with other options: {', '.join(diff)}; delete it or pass another --cache")
    try:
        # each solve's fields, not its PackQueries: the script runs as __main__, its tests import it by name
        return {k: PackQueries(**(v if isinstance(v, dict) else vars(v))) for k, v in stored["solves"].items()}
    except TypeError as exc:
        raise CacheError(f"{path}: a solve this version cannot read ({exc}); delete it or pass another "
                         "--cache") from None


def _save(args, solves: dict) -> None:
    import os
    import pickle
    from pathlib import Path

    path = Path(args.cache)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as f:
        pickle.dump({"key": _key(args), "solves": {k: vars(v) for k, v in solves.items()}}, f)
    os.replace(tmp, path)


if __name__ == "__main__":
    raise SystemExit(main())
