"""IDTMP's screen-audit policy: which screen rejections the refiner re-checks before the search deepens.

The policy (Idtmp.audit_candidates, docs/learning.md) is checked on the shipped NFC built on
Unpack's scene, with rejections as the screen writes them; then on real solves, where the old
policy (strategy.screen_audit_floor=0) and the default differ.
"""

from __future__ import annotations

import pytest

from conftest import DOMAINS
from tampkit import api
from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerContext, FeasibilityResult
from tampkit.feasibility.learned import nfc_factory
from tampkit.strategies.idtmp import Idtmp, _Failure, joint_probability
from tampkit.tamp.pipeline import CheckerStats, FeasibilityPipeline
from tampkit.world.scene import load_scene

STATE = {"generalisation": "state"}


@pytest.fixture(scope="module")
def nfc():
    screen = nfc_factory(CheckerContext(load_scene(str(DOMAINS / "unpack" / "scene.yaml")), {}, 0))
    yield screen
    screen.close()


def _pipeline(screen, calls=100, rejected=30, abstained=0):
    return FeasibilityPipeline([screen], None, stats={screen.name: CheckerStats(calls, rejected, abstained)})


def _rejection(*ps, checker="nfc"):
    """A plan the screen rejected at its first step, with p(feasible) ps at each rejected step."""
    results = [FeasibilityResult(False, checker, probability=p) for p in ps]
    return ["plan"], _Failure(0, None, results[0], frozenset(), screened=True, joint=joint_probability(results))


def _audited(strategy, pipeline, *rejections):
    return [f.result.probability for _, f in strategy.audit_candidates(pipeline, list(rejections))]


def test_joint_probability_is_the_product_or_unknown():
    r = [FeasibilityResult(False, "nfc", probability=p) for p in (0.4, 0.3)]
    assert joint_probability(r) == pytest.approx(0.12)
    assert joint_probability([*r, FeasibilityResult(False, "plugin")]) is None
    assert joint_probability([]) == 1.0


def test_only_uncertain_rejections_are_audited(nfc):
    s = Idtmp(STATE, 0)
    assert nfc.beta == 0.5 and s.settings.screen_audit_floor == 0.5
    got = _audited(s, _pipeline(nfc), _rejection(0.45), _rejection(0.25), _rejection(0.249), _rejection(0.003),
                   _rejection(0.4, 0.3))
    assert got == [0.45, 0.25]              # 0.249 and 0.003 are confident; 0.4 x 0.3 = 0.12 is too
    # a screen without probabilities gives no confidence to trust: audited
    plan, unknown = _rejection(0.1)
    unknown.joint = None
    assert _audited(s, _pipeline(nfc), (plan, unknown)) == [0.1]


def test_the_floor_is_a_fraction_of_the_screens_own_threshold(tmp_path):
    screen = nfc_factory(CheckerContext(load_scene(str(DOMAINS / "unpack" / "scene.yaml")), {"beta": 0.8}, 0))
    try:
        got = _audited(Idtmp(STATE, 0), _pipeline(screen), _rejection(0.45), _rejection(0.35))
        assert got == [0.45]                # floor 0.5 x beta 0.8 = 0.4
    finally:
        screen.close()


def test_a_screen_that_rejects_nearly_everything_is_audited_in_full(nfc):
    s = Idtmp(STATE, 0)
    confident = (_rejection(1e-9), _rejection(0.01))
    assert _audited(s, _pipeline(nfc, calls=100, rejected=90), *confident) == []       # 90 %: not more than
    assert s.suspect_screens(_pipeline(nfc, calls=100, rejected=91)) == ["nfc"]
    assert _audited(s, _pipeline(nfc, calls=100, rejected=91), *confident) == [1e-9, 0.01]
    # abstentions are not answers: 46 rejections of 50 answered is 92 %
    assert _audited(s, _pipeline(nfc, calls=100, rejected=46, abstained=50), *confident) == [1e-9, 0.01]
    # two of two queries rejected is suspect too: little evidence, and an audit is cheap where little was asked
    assert s.suspect_screens(_pipeline(nfc, calls=2, rejected=2)) == ["nfc"]
    assert s.suspect_screens(_pipeline(nfc, calls=0, rejected=0)) == []
    assert Idtmp({**STATE, "screen_suspect": 1.0}, 0).suspect_screens(_pipeline(nfc, calls=10, rejected=10)) == []


def test_once_an_audit_falsified_a_screen_every_rejection_is_audited(nfc):
    s = Idtmp(STATE, 0)
    confident = (_rejection(0.3), _rejection(0.001))
    assert _audited(s, _pipeline(nfc), *confident) == [0.3]
    s._audits["confirmed"] = 5
    assert _audited(s, _pipeline(nfc), *confident) == [0.3]           # confirmations earn no audits
    s._audits["falsified"] = 1
    assert _audited(s, _pipeline(nfc), *confident) == [0.3, 0.001]


def test_under_relevant_every_rejection_stays_a_candidate(nfc):
    # a confirmed audit there teaches the refiner's lesson by cause, wider than the screen's premise
    got = _audited(Idtmp({"generalisation": "relevant"}, 0), _pipeline(nfc), _rejection(0.3), _rejection(1e-6))
    assert got == [0.3, 1e-6]


def test_floor_zero_is_the_policy_before_the_floor(nfc):
    got = _audited(Idtmp({**STATE, "screen_audit_floor": 0}, 0), _pipeline(nfc), _rejection(0.3), _rejection(1e-6),
                   _rejection(0.2, 0.1))
    assert got == [0.3, 1e-6, 0.2]


@pytest.mark.parametrize("key,value", [("screen_audit_floor", 1.5), ("screen_audit_floor", -0.1),
                                       ("screen_audit_floor", True), ("screen_suspect", "high")])
def test_bad_audit_settings_name_the_key(key, value):
    with pytest.raises(InputError) as e:
        Idtmp({**STATE, key: value}, 0)
    assert f"strategy.{key}" in str(e.value)


def test_a_confident_screen_is_not_audited_where_it_is_right():
    # Unpack at 0.06 m under `state`: the shipped screen's confident rejections (green, hemmed in,
    # picked where it stands, among them) are ones the refiner confirms under the old policy
    problem = api.load_problem("unpack", resolution=0.06, seed=0)
    new = api.solve(problem, checkers=["nfc", "motion"], settings=STATE, seed=0)
    old = api.solve(problem, checkers=["nfc", "motion"], settings={**STATE, "screen_audit_floor": 0}, seed=0)
    assert new.solved and old.solved and len(new.steps) == len(old.steps) == 6
    assert old.stats.screen_falsified == new.stats.screen_falsified == 0
    assert new.stats.screen_audits < old.stats.screen_audits
    assert new.stats.plans_refined <= old.stats.plans_refined
    assert any("none audited" in n and "screen_audit_floor" in n for n in new.notes)
    assert not any("none audited" in n for n in old.notes)
    # under `relevant` the default is the policy before the floor
    rel = [api.solve(problem, checkers=["nfc", "motion"], settings={"screen_audit_floor": f}, seed=0)
           for f in (0.5, 0.0)]
    assert [r.stats.screen_audits for r in rel] == [rel[1].stats.screen_audits] * 2 and rel[1].stats.screen_audits > 0
    assert rel[0].stats.plans_refined == rel[1].stats.plans_refined


def test_every_audit_is_told_with_the_screens_verdict_and_the_refiners():
    # Regrasp at 0.02 m: the shipped NFC rejects a side grasp the refiner finds feasible (a falsified
    # audit), and its confident rejections of put-downs between the walls are confirmed
    problem = api.load_problem("regrasp", resolution=0.02, seed=0)
    events = []
    result = api.solve(problem, checkers=["nfc", "motion"], seed=0, progress=events.append)
    assert result.solved
    audits = [e for e in events if e["outcome"] == "audited"]
    assert len(audits) == result.stats.screen_audits > 0
    verdicts = [e["verdict"] for e in audits]
    assert verdicts.count("falsified") == result.stats.screen_falsified > 0 and "confirmed" in verdicts
    for e in audits:
        assert e["checker"] == "nfc" and 0.0 <= e["probability"] < 0.5 and e["failed"] == e["plan"][e["step"]]
        at = e["refiner_step"]
        if e["verdict"] == "confirmed":
            assert at == e["step"] and e["refiner_reason"]
        elif e["verdict"] == "inconclusive":
            assert at < e["step"] and e["refiner_reason"]
        else:
            assert at is None or at > e["step"]
    screened = [e for e in events if e["outcome"] == "screened"]
    assert screened and all(e["checker"] == "nfc" and 0.0 <= e["probability"] < 0.5 for e in screened)
    refined = [e for e in events if e["outcome"] == "infeasible"]
    assert refined and all(e["checker"] == "motion" and e["probability"] in (None, 0.0) for e in refined)


SIDE_SCENE = """
robot: {urdf: iiwa_gripper, base_position: [0.0, 0.0, 0.6]}
bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3]}
  - {name: board, size: [0.3, 0.4, 0.02], position: [0.59, 0.25, 0.84]}
  - {name: post_left, size: [0.03, 0.03, 0.23], position: [0.725, 0.065, 0.715]}
  - {name: post_right, size: [0.03, 0.03, 0.23], position: [0.725, 0.435, 0.715]}
  - {name: parcel, size: [0.05, 0.05, 0.16], position: [0.5, 0.25, 0.68], movable: true}
regions:
  - {name: start, support: table, center: [0.5, 0.25], size: [0.1, 0.1]}
  - {name: bench, support: table, center: [0.45, -0.2], size: [0.2, 0.2]}
bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]
  body_facts: ["(at {body} {location})"]
  directions: {px: "+x", nx: "-x", py: "+y", ny: "-y", pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
"""

SIDE_PROBLEM = """(define (problem side-grasp) (:domain regrasp)
  (:objects parcel - box start bench - region px nx py ny pz - direction)
  (:init (handempty))
  (:goal (exists (?l - location) (and (in ?l bench) (at parcel ?l)))))
"""


def test_a_wrong_sibling_rejection_is_audited_before_the_search_deepens(tmp_path):
    # Regrasp's parcel under its board, to be put down in the open (2 actions): the screen rejects
    # the top grasp the planner proposes, rightly, and with it every side grasp, learned as
    # siblings. No plan ever proposes a sibling; audited only among proposed plans, the wrong side
    # grasps stood until the last horizon (103 solver calls at seed 2, plain IDTMP 7)
    (tmp_path / "domain.pddl").write_text((DOMAINS / "regrasp" / "domain.pddl").read_text())
    (tmp_path / "problem.pddl").write_text(SIDE_PROBLEM)
    (tmp_path / "scene.yaml").write_text(SIDE_SCENE)
    problem = api.load_problem(str(tmp_path), resolution=0.04, seed=2)
    events = []
    nfc = api.solve(problem, checkers=["nfc", "motion"], seed=2, progress=events.append)
    plain = api.solve(problem, checkers=["motion"], seed=2)
    assert nfc.solved and plain.solved and len(nfc.steps) == len(plain.steps) == 2
    audited = [e for e in events if e["outcome"] == "audited"]
    assert any(e["verdict"] == "falsified" and e["failed"].startswith("(pick-up parcel") for e in audited)
    assert nfc.stats.solver_calls <= 3 * plain.stats.solver_calls, (nfc.stats.solver_calls, plain.stats.solver_calls)
    assert not any("exhausted" in n for n in nfc.notes)


def test_a_step_an_audit_found_feasible_is_the_refiners_and_counts_once():
    # Clutter at 0.04 m, seed 1: the shipped NFC wrongly rejects a put-down of e; found feasible,
    # it was screened, audited and counted against the screen again in the next plans, and the
    # screens were switched off for two wrong verdicts counted three times
    problem = api.load_problem("clutter", resolution=0.04, seed=1)
    events = []
    result = api.solve(problem, checkers=["nfc", "motion"], seed=1, progress=events.append)
    assert result.solved and len(result.steps) == 10
    wrong = [e["failed"] for e in events if e["outcome"] == "audited" and e["verdict"] == "falsified"]
    assert wrong and len(wrong) == len(set(wrong)) == result.stats.screen_falsified, wrong


@pytest.mark.parametrize("scene_seed,index", [(5, 0), (9, 15)])
def test_one_wrong_verdict_re_admits_the_uncertain_rejections_and_keeps_the_rest(tmp_path, scene_seed, index):
    # Random Unpack scenes at 0.04 m, `state`: the shipped NFC rightly rejects picking green beside
    # blue in state after state (the same view each time), and confidently (p ~ 0) the put-downs of
    # red out of reach; one audit finds a put-down of red it rejected at p ~ 0.3-0.4 feasible.
    # Re-admitting every verdict of the horizon for that left the refiner 69 plans to refine in
    # scene 0 of seed 5 (plain IDTMP: 77). In scene 15 of seed 9 no audit had confirmed green's pick
    # by then, and its verdicts (p 0.24) were re-admitted with the wrong one: 48 plans refined
    # (plain: 80) until a later confirmation restored them. The ground encoding is the one these
    # searches were seen under: the factored one proposes the plans in another order
    from tampkit.experiments.random_scenes import generate, write_pack

    pack = write_pack(generate(scene_seed, index), tmp_path / "scene")
    problem = api.load_problem(str(pack), resolution=0.04, seed=0)
    events = []
    settings = {**STATE, "encoding": "ground"}
    nfc = api.solve(problem, checkers=["nfc", "motion"], settings=settings, seed=0, progress=events.append)
    plain = api.solve(problem, checkers=["motion"], settings=settings, seed=0)
    assert nfc.solved and plain.solved and len(nfc.steps) == len(plain.steps) == 6
    wrong = [e for e in events if e["outcome"] == "audited" and e["verdict"] == "falsified"]
    assert wrong and nfc.stats.screen_falsified == len(wrong)
    assert any("re-admitted" in n and "kept (strategy.screen_keep)" in n for n in nfc.notes), nfc.notes
    assert plain.stats.plans_refined >= 50 and nfc.stats.plans_refined <= plain.stats.plans_refined / 4, (
        nfc.stats.plans_refined, plain.stats.plans_refined)
