"""Helpers for the tests of a plugin: tiny problems, and contract checks of checkers and strategies.

    from tampkit.testing import check_checker, check_strategy, tiny_pack, tiny_problem

    def test_my_checker_keeps_the_contract():
        check_checker(MY_SPEC)                 # picks and places of a tiny Unpack at 0.1 m

    def test_my_strategy_keeps_the_contract():
        check_strategy(MY_SPEC)                # blocksworld p01, then a one-box pick and place

A contract check raises ContractError (an AssertionError) listing every breach it found, so a
plain pytest test reports them all; on success it returns what it saw. Everything is real: the
problems are parsed, discretised and grounded as `tampkit solve` does, and the place queries come
from picks the motion checker refined. docs/plugins.md documents these helpers.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from tampkit.core.failure import Failure
from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.tamp.strategy import StrategySpec

MAX_STEP = 0.25          # radians per joint between waypoints (the plan document's limit)


class ContractError(AssertionError):
    """A plugin broke its contract: every breach found, one per line."""


def _registry(extra: Sequence[object] = ()):
    """The installed plugins' registry, with specs not (yet) installed added under their names."""
    from dataclasses import replace

    from tampkit.plugins.manager import Registered, registry

    reg = registry()
    if not extra:
        return reg
    tables = {k: dict(getattr(reg, k)) for k in ("strategies", "checkers", "locations", "domains", "experiments")}
    for spec in extra:
        from tampkit.world.locations import LocationsSpec

        kind = ("checkers" if isinstance(spec, CheckerSpec) else
                "locations" if isinstance(spec, LocationsSpec) else "strategies")
        tables[kind][spec.name] = Registered(spec, "under test", "under test")  # type: ignore[attr-defined]
    return replace(reg, **tables)


def tiny_problem(domain: str | Path = "unpack", problem: str | None = None, *, resolution: float = 0.1,
                 seed: int = 0, overrides: Sequence[str] = ()):
    """A small problem, loaded as a solve loads it: a registered domain or a pack folder (default: the
    shipped Unpack at 0.1 m, three boxes in 9 + 16 locations)."""
    from tampkit.from_config import load

    reg = _registry()
    cfg = _compose(domain, problem, resolution, seed, overrides, reg)
    return load(cfg, reg)


def _compose(domain, problem, resolution, seed, overrides, reg):
    from tampkit.config import compose
    from tampkit.domain_pack import is_registered_name, pack_files, pack_settings

    settings = [f"resolution={resolution}", f"seed={seed}", *overrides]
    if is_registered_name(str(domain), reg.domains):
        values = {"problem": problem} if problem is not None else {}
        return compose([f"domain={domain}", *settings], reg, domain=values)
    return compose(settings, reg, domain=pack_settings(pack_files(str(domain), problem, None)))


def tiny_pack(folder: str | Path, boxes: int = 1) -> Path:
    """Write a domain pack of boxes (1 to 3) 5 cm apart in region1 of Unpack's table, the first to be moved
    into region2; the folder is returned, for `tampkit solve FOLDER` or tiny_problem(FOLDER)."""
    import shutil

    import yaml

    from tampkit.domain_pack import shipped_domains_root

    if not 1 <= boxes <= 3:
        raise ValueError("boxes: 1 to 3")
    src = shipped_domains_root() / "unpack"
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src / "domain.pddl", out / "domain.pddl")
    names = [f"box{k + 1}" for k in range(boxes)]
    scene = yaml.safe_load((src / "scene.yaml").read_text())
    statics = [b for b in scene["bodies"] if not b.get("movable")]
    scene["description"] = f"A tiny pack (tampkit.testing.tiny_pack): {boxes} box(es) on Unpack's table."
    scene["bodies"] = statics + [{"name": n, "size": [0.05, 0.05, 0.08], "position": [0.5 + 0.08 * (k - 1), 0.25, 0.64],
                                  "movable": True} for k, n in enumerate(names)]
    (out / "scene.yaml").write_text(yaml.safe_dump(scene, sort_keys=False))
    (out / "problem.pddl").write_text(
        f"(define (problem tiny-{boxes})\n  (:domain unpack)\n  (:objects {' '.join(names)} - box region1 region2 - region "
        f"pz - direction)\n  (:init (handempty))\n"
        f"  (:goal (exists (?l - location) (and (in ?l region2) (at {names[0]} ?l)))))\n")
    return out


def sample_queries(problem, *, places: bool = True, limit: int = 12, seed: int = 0) -> list[FeasibilityQuery]:
    """Queries of problem's actions: picks applicable in the initial state, and with places, places of
    the first body whose pick the motion checker refines, asked after that pick, taken from each region
    in turn (at most limit in all). Each has its typed fields (location, region, held, action_args) filled."""
    from tampkit.tamp.pipeline import build_pipeline
    from tampkit.tamp.walk import walk

    task, iface = problem.task, problem.interface
    if iface is None:
        raise ValueError(f"{problem.name}: a symbolic problem has no queries")
    state = iface.initial_state()
    picks = [a for a in task.actions if task.applicable(a, task.init) and iface.kind(a) == "pick"]
    out = [iface.query(a, state) for a in picks][:limit]
    if not places or len(out) >= limit:
        return out
    pipeline, _ = build_pipeline(["motion"], _registry(), problem.scene, {}, seed)
    try:
        for pick in picks:
            w = walk(problem, pipeline, [pick])
            if w.failed is not None:
                continue
            body = iface.describe(pick)[1]
            by_region: dict[str | None, list[FeasibilityQuery]] = {}
            for a in task.actions:
                if iface.describe(a)[:2] == ("place", body) and task.applicable(a, w.atoms):
                    q = iface.query(a, w.state)
                    by_region.setdefault(q.region, []).append(q)
            # every region in turn, so that a screen that reads the region meets each of them
            rows = list(by_region.values())
            for k in range(max(map(len, rows), default=0)):
                for row in rows:
                    if k < len(row) and len(out) < limit:
                        out.append(row[k])
            break
    finally:
        pipeline.close()
    return out


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _breaches_of(result: Any, query: FeasibilityQuery, spec: CheckerSpec, scene, joints: int) -> list[str]:
    """What is wrong with one answer (empty: nothing)."""
    at = f"{query.action or query.kind + ' ' + query.body}"
    if not isinstance(result, FeasibilityResult):
        return [f"{at}: returned {type(result).__name__}, not a FeasibilityResult"]
    out = []
    if not isinstance(result.feasible, bool):
        out.append(f"{at}: feasible is {result.feasible!r}, not True or False")
    if result.checker != spec.name:
        out.append(f"{at}: checker is {result.checker!r}, not the spec's name {spec.name!r}")
    if result.probability is not None and not (_finite(result.probability) and 0.0 <= result.probability <= 1.0):
        out.append(f"{at}: probability {result.probability!r} is not within 0 to 1")
    movable = {b.name for b in scene.movable}
    bad = [c for c in result.culprits if c not in movable]
    if bad:
        out.append(f"{at}: culprits {bad} are not movable bodies of the scene ({', '.join(sorted(movable))})")
    failure = result.failure
    if failure is not None and not isinstance(failure, Failure):
        out.append(f"{at}: failure is a {type(failure).__name__}, not a tampkit.core.failure.Failure or None")
    elif failure is not None and result.feasible:
        out.append(f"{at}: a feasible answer carries a failure")
    elif failure is not None and failure.blocking is not None:
        stray = sorted({b for group in failure.blocking for b in group} - movable)
        if stray:
            out.append(f"{at}: failure.blocking names {stray}, not movable bodies of the scene")
    trajectory = result.trajectory or []
    if not spec.refines and trajectory:
        out.append(f"{at}: a screen returned a trajectory (only a refiner may)")
    if spec.refines and result.feasible:
        if not trajectory:
            out.append(f"{at}: a refiner answered feasible without a trajectory")
        else:
            if any(len(q) != joints for q in trajectory):
                out.append(f"{at}: a waypoint has not {joints} joint values")
            elif max(abs(a - b) for a, b in zip(trajectory[0], query.state.configuration)) > 1e-6:
                out.append(f"{at}: the first waypoint is not the state's configuration")
            else:
                step = max((max(abs(a - b) for a, b in zip(p, q)) for p, q in zip(trajectory, trajectory[1:])),
                           default=0.0)
                if step > MAX_STEP + 1e-9:
                    out.append(f"{at}: waypoints {step:.3f} rad apart (at most {MAX_STEP})")
        if query.kind == "pick" and result.grasp is None:
            out.append(f"{at}: a refined pick without a grasp")
        if result.attached not in (None, query.body):
            out.append(f"{at}: attached is {result.attached!r}, not None or the body {query.body!r}")
    return out


def check_checker(spec: CheckerSpec, *, problem=None, queries: Sequence[FeasibilityQuery] | None = None,
                  settings: Any = None, seed: int = 0) -> list[FeasibilityResult]:
    """Assert a checker's contract (docs/plugins.md) on queries (default: sample_queries(tiny_problem()));
    the answers, one per query. Checked: what the factory makes (name, check, close), each answer
    (a FeasibilityResult of this checker, probability within 0 to 1, culprits among the movable
    bodies, a typed failure (blocking sets of movable bodies) only on infeasible answers, a screen without trajectories, a refiner's trajectory starting at the
    state's configuration in steps of at most 0.25 rad, with a grasp for a pick), check_batch
    agreeing with check, and a second checker of the same seed giving the same answers, with the
    query's action text and without it (the text is for messages; a checker reads the typed fields)."""
    from tampkit.plugins.lazy import load

    problem = problem if problem is not None else tiny_problem()
    queries = list(queries) if queries is not None else sample_queries(problem, seed=seed)
    factory = load(spec.factory) if not isinstance(spec.factory, str) else _lazy(spec.factory)
    scene = problem.scene
    joints = len(scene.robot.joints)
    breaches: list[str] = []

    from tampkit.tamp.settings import settings_object

    values = settings_object(spec.settings, settings, f"checkers.{spec.name}")   # an instance, or a mapping

    def make():
        return factory(CheckerContext(scene, values, seed))

    checker = make()
    for attr in ("check", "close"):
        if not callable(getattr(checker, attr, None)):
            breaches.append(f"the factory's object has no {attr}() method")
    if getattr(checker, "name", spec.name) != spec.name:
        breaches.append(f"the checker's name {checker.name!r} is not the spec's {spec.name!r}")
    if breaches:
        raise ContractError("\n".join(breaches))
    try:
        answers = [checker.check(q) for q in queries]
        for q, r in zip(queries, answers):
            breaches += _breaches_of(r, q, spec, scene, joints)
        batch = getattr(checker, "check_batch", None)
        if callable(batch):
            got = list(batch(list(queries)))
            if len(got) != len(queries):
                breaches.append(f"check_batch returned {len(got)} answers for {len(queries)} queries")
            else:
                for q, one, many in zip(queries, answers, got):
                    breaches += _breaches_of(many, q, spec, scene, joints)
                    if isinstance(many, FeasibilityResult) and isinstance(one, FeasibilityResult) \
                            and many.feasible != one.feasible:
                        breaches.append(f"{q.action}: check_batch says feasible={many.feasible}, check {one.feasible}")
    finally:
        checker.close()
    again = make()
    try:
        for q, r in zip(queries, answers):
            r2 = again.check(q)
            if not (isinstance(r, FeasibilityResult) and isinstance(r2, FeasibilityResult)):
                continue
            if (r.feasible, tuple(r.culprits)) != (r2.feasible, tuple(r2.culprits)):
                breaches.append(f"{q.action}: a second checker of seed {seed} answered otherwise "
                                f"({r.feasible}, {list(r.culprits)} then {r2.feasible}, {list(r2.culprits)})")
                continue
            # the action's text is for messages: what a checker decides by is in the typed fields
            r3 = again.check(replace(q, action=""))
            if isinstance(r3, FeasibilityResult) and \
                    (r.feasible, tuple(r.culprits)) != (r3.feasible, tuple(r3.culprits)):
                breaches.append(f"{q.action}: the same query without its action text answered otherwise "
                                f"({r.feasible}, {list(r.culprits)} then {r3.feasible}, {list(r3.culprits)}): "
                                "query.action is for messages; read location, region, held, action_args")
    finally:
        again.close()
    if breaches:
        raise ContractError("\n".join(breaches))
    return answers


def _lazy(target: str):
    from tampkit.plugins.lazy import Lazy

    return Lazy(target, plugin="under test", distribution="under test")


def check_strategy(spec: StrategySpec, *, domains: Sequence[tuple[str | Path, str | None, float]] | None = None,
                   settings: Any = None, seed: int = 0, time_limit: float = 120.0,
                   pack_folder: str | Path | None = None) -> list:
    """Assert a strategy's contract on small problems (default: blocksworld p01, and tiny_pack(1) in
    pack_folder, or a temporary folder): it returns a SolveResult; a solved one's plan is valid
    symbolically (unified-planning's validator) and, with a scene, replays densely without a problem;
    the same seed gives the same plan. Each problem must be solved (pass domains= to give others:
    (domain or pack folder, problem or None, resolution)). A plan the framework's final check refuses
(tampkit.tamp.verify) is a breach too. The results, one per problem."""
    import dataclasses
    import tempfile

    from omegaconf import open_dict

    from tampkit.core.errors import PluginError
    from tampkit.core.plan import SolveResult
    from tampkit.from_config import solve
    from tampkit.pddl.problem import validate_plan

    reg = _registry([spec])
    breaches: list[str] = []
    results = []
    with tempfile.TemporaryDirectory(prefix="tampkit-testing-") as tmp:
        if domains is None:
            pack = tiny_pack(pack_folder or Path(tmp) / "tiny", boxes=1)
            domains = [("blocksworld", "p01", 0.1), (pack, None, 0.1)]
        for domain, problem_name, resolution in domains:
            where = f"{Path(str(domain)).name}{' ' + problem_name if problem_name else ''}"
            plans = []
            for _ in range(2):
                cfg = _compose(domain, problem_name, resolution, seed, [f"time_limit={time_limit}"], reg)
                with open_dict(cfg):
                    given = dataclasses.asdict(settings) if dataclasses.is_dataclass(settings) else dict(settings or {})
                    cfg.strategy = {"name": spec.name, **dict(spec.defaults), **given}
                try:
                    result = solve(cfg, reg)
                except PluginError as exc:      # the framework's final check refused what it returned
                    breaches.append(f"{where}: the framework's final check refused it: {exc}")
                    result = None
                    break
                if not isinstance(result, SolveResult):
                    raise ContractError(f"{where}: solve returned {type(result).__name__}, not a SolveResult")
                plans.append([f"({' '.join([s.action, *s.args])})" for s in result.steps] if result.solved else None)
                if not result.solved:        # every default problem is small and solvable
                    breaches.append(f"{where}: not solved within {time_limit:g} s: {result.reason}")
                    break
                if result.solved:
                    from tampkit.from_config import load

                    task = load(cfg, reg).task
                    try:
                        actions = [task.action(a) for a in plans[-1]]
                    except KeyError as exc:
                        breaches.append(f"{where}: the plan names an action the task has not: {exc}")
                        continue
                    ok, reason, _ = validate_plan(task, actions)
                    if not ok:
                        breaches.append(f"{where}: the plan is not valid: {reason}")
                    if result.scene is not None:
                        from tampkit.world.replay import check_plan_document

                        problems = check_plan_document(result.document(), source=where)
                        breaches += [f"{where}: the dense replay found: {p}" for p in problems]
            if len(plans) == 2 and plans[0] != plans[1]:
                breaches.append(f"{where}: seed {seed} gave two plans: {plans[0]} and {plans[1]}")
            if result is not None:
                results.append(result)
    if breaches:
        raise ContractError("\n".join(breaches))
    return results
