"""Learned screens as users get them: torch-free inference, abstention, degenerate models, audits, time accounted."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tampkit.errors import InputError
from tampkit.feasibility import images, learned
from dataclasses import replace

from tampkit.feasibility.architecture import DVH, NFC
from tampkit.feasibility.checkpoint import read_checkpoint
from tampkit.feasibility.domain import TrainedDomain, trained_domain
from tampkit.feasibility.evaluation import degenerate
from tampkit.feasibility.inference import NumpyNet
from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState
from tampkit.world.scene import load_scene

from conftest import DOMAINS

UNPACK = DOMAINS / "unpack" / "scene.yaml"


def _shipped_tensors():
    with __import__("safetensors").safe_open(str(learned.SHIPPED["nfc"]), framework="numpy") as f:
        return f.metadata(), {k: f.get_tensor(k) for k in f.keys()}


def _write(path, tensors, meta):
    from safetensors.numpy import save_file

    save_file(tensors, str(path), metadata=meta)
    return path


@pytest.mark.parametrize("which", ["shipped", "dvh"])
def test_numpy_forward_pass_equals_torch_on_1000_samples(which):
    torch = pytest.importorskip("torch")
    from tampkit.feasibility.models import FeasibilityNet

    if which == "shipped":
        data = read_checkpoint(learned.SHIPPED["nfc"])
        arch, tensors = data.arch, data.tensors
        model = FeasibilityNet(arch)
        model.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in tensors.items()})
    else:
        arch = DVH                                   # 160 x 120: another image shape, other flattened size
        torch.manual_seed(0)
        model = FeasibilityNet(arch)
        tensors = {k: v.detach().numpy() for k, v in model.state_dict().items()}
    model.eval()
    rng = np.random.default_rng(0)
    w, h = arch.image.pixels
    n = 1000
    # images like the renderer's: piecewise-constant heights over a floor
    img = np.full((n, h, w, 2), -0.3, np.float32)
    img[..., 0] = 0.0
    for k in range(n):
        for _ in range(rng.integers(1, 5)):
            i0, j0 = rng.integers(0, h - 5), rng.integers(0, w - 5)
            img[k, i0:i0 + rng.integers(3, 30), j0:j0 + rng.integers(3, 30), rng.integers(2)] = rng.uniform(-0.2, 0.6)
    feat = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    x = img.transpose(0, 3, 1, 2)                    # the renderer's layout: a channels-last buffer
    net = NumpyNet(arch, tensors)
    ours = 1 / (1 + np.exp(-net(x, feat).astype(np.float64)))
    with torch.inference_mode():
        ref = torch.sigmoid(model(torch.from_numpy(np.ascontiguousarray(x)), torch.from_numpy(feat))).numpy()
    assert ours.shape == ref.shape == (n, 5)
    assert np.abs(ours - ref).max() <= 1e-5


def test_loading_a_learned_checker_imports_no_torch():
    code = ("import sys, time\n"
            "from tampkit.world.scene import load_scene\n"
            "from tampkit.feasibility.protocol import CheckerContext\n"
            f"scene = load_scene({str(UNPACK)!r})\n"
            "from tampkit.feasibility.learned import LearnedChecker\n"
            "c = LearnedChecker('nfc', CheckerContext(scene, {}, 0))\n"
            "print(c.load_time, 'torch' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    load, torch_loaded = out.stdout.split()
    assert torch_loaded == "False"
    assert float(load) < 5.0          # a few milliseconds here; the bound only catches a model rebuilt per call


def test_checkpoints_are_checked_before_anything_large_is_read(tmp_path):
    meta, tensors = _shipped_tensors()
    big = tmp_path / "big.safetensors"
    with open(big, "wb") as f:                       # sparse: 300 MiB on paper, nothing on disk
        f.truncate(300 * 2**20)
    with pytest.raises(InputError, match="MiB"):
        read_checkpoint(big)
    card = json.loads(meta["card"])
    card["architecture"]["hidden"] = [100000, 100000]   # would be 40 GB of weights if allocated
    edited = _write(tmp_path / "edited.safetensors", tensors, {**meta, "card": json.dumps(card)})
    with pytest.raises(InputError, match="tensor"):
        read_checkpoint(edited)
    bad = dict(tensors)
    bad["dense.0.bias"] = bad["dense.0.bias"].astype(np.float64)
    with pytest.raises(InputError, match="float32"):
        read_checkpoint(_write(tmp_path / "f64.safetensors", bad, meta))


def test_the_threads_setting_is_bounded():
    with pytest.raises(InputError, match="checkers.nfc.threads"):
        learned.checker_settings("nfc", {"threads": 100000})
    with pytest.raises(InputError, match="checkers.nfc.abstain"):
        learned.checker_settings("nfc", {"abstain": "sometimes"})


def test_a_forked_sweep_run_does_not_reset_its_blas():
    """A sweep keeps its BLAS to one thread before forking runs, and a run's checker then sets
    nothing (in a forked process, any setting rebuilds OpenBLAS's pool, whose new worker spins on
    the other core); an explicit threads request is still honoured."""
    code = """if True:
        import contextlib, os
        from tampkit.feasibility import learned
        limit = learned._blas_threads(1)          # a single solve's process (2 threads): a real limit
        with limit:
            print(not isinstance(limit, contextlib.nullcontext))
        learned.keep_blas_single_threaded()
        pid = os.fork()
        if pid == 0:
            one = learned._blas_threads(1)
            with one:
                ok = all(lib.num_threads == 1 for lib in learned._BLAS.lib_controllers)
            two = learned._blas_threads(2)            # checkers.nfc.threads=2: honoured
            with two:
                ok = ok and isinstance(one, contextlib.nullcontext) and not isinstance(two, contextlib.nullcontext)
            print(ok, flush=True)
            os._exit(0)
        os.waitpid(pid, 0)
    """
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env={**env, "OPENBLAS_NUM_THREADS": "2"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["True", "True"], r.stdout


def test_degenerate_models_are_flagged():
    rng = np.random.default_rng(1)
    labels = (rng.uniform(size=(2000, 5)) < 0.15).astype(np.uint8)
    assert "infeasible" in degenerate(np.full(labels.shape, 0.01), labels)      # 85 % accurate, says nothing
    assert "feasible" in degenerate(np.full(labels.shape, 0.99), labels)
    assert "ROC AUC" in degenerate(rng.uniform(size=labels.shape), labels)       # chance ranking
    good = np.where(labels == 1, 0.8, 0.2) + rng.normal(0, 0.05, labels.shape)
    assert degenerate(good, labels) == ""


def test_a_checkpoint_marked_degenerate_is_refused_unless_allowed(tmp_path):
    meta, tensors = _shipped_tensors()
    card = json.loads(meta["card"])
    card["degenerate"] = "it answers 'infeasible' to 100.0 % of the samples"
    path = _write(tmp_path / "degenerate.safetensors", tensors, {**meta, "card": json.dumps(card)})
    scene = load_scene(UNPACK)
    with pytest.raises(InputError, match="allow_degenerate"):
        learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(path)}, 0))
    ok = learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(path), "allow_degenerate": True}, 0))
    assert ok.net is not None


def test_queries_outside_the_trained_ranges_are_passed_on_unscreened(tmp_path):
    scene = load_scene(UNPACK)
    views = images.ViewBuilder(scene)
    state = WorldState({b.name: b.pose for b in scene.movable}, scene.robot.initial_configuration)
    q = FeasibilityQuery("pick", "green", "+z", state.poses["green"], state, "(pick-up green ...)")
    boxes, roles, _ = views.view("green", q.target_pose, state.poses)
    domain = trained_domain(boxes[None], roles[None], scene.robot.base_pose.position, 0.5)
    assert domain.outside(boxes, roles, scene.robot.base_pose.position) == ""     # its own data is inside
    narrow = TrainedDomain.from_json({**domain.to_json(), "neighbours_max": 0})
    assert "neighbours" in narrow.outside(boxes, roles, scene.robot.base_pose.position)
    far = TrainedDomain.from_json({**domain.to_json(), "reach": [0.0, 0.2]})
    assert "reach" in far.outside(boxes, roles, scene.robot.base_pose.position)
    # a checkpoint whose card records the narrow ranges abstains on this query, and counts it
    meta, tensors = _shipped_tensors()
    card = json.loads(meta["card"])
    card["trained_domain"] = narrow.to_json()
    path = _write(tmp_path / "narrow.safetensors", tensors, {**meta, "card": json.dumps(card)})
    checker = learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(path)}, 0))
    res = checker.check(q)
    assert res.feasible and "neighbours" in res.details["abstained"] and checker.abstained == 1
    off = learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(path), "abstain": False}, 0))
    assert "abstained" not in off.check(q).details


def test_the_batched_domain_check_gives_each_views_own_answer():
    scene = load_scene(UNPACK)
    base = scene.robot.base_pose.position
    domain = read_checkpoint(learned.SHIPPED["nfc"]).card["trained_domain"]
    domain = TrainedDomain.from_json(domain)
    views = images.ViewBuilder(scene)
    poses = {b.name: b.pose for b in scene.movable}
    rng = np.random.default_rng(3)
    batch = []
    for k in range(400):          # views moved, resized, turned, stacked and emptied until every test fails somewhere
        boxes, roles, _ = views.view(("green", "blue", "red")[k % 3], poses[("green", "blue", "red")[k % 3]], poses)
        boxes = boxes.copy()
        movable = np.flatnonzero(roles >= 3)
        pick = rng.choice(movable, size=rng.integers(1, len(movable) + 1), replace=False)
        kind = k % 7
        if kind == 6:
            boxes[roles == 3, :3] += rng.normal(0, 0.4, 3)
        elif kind == 1:
            boxes[pick, :2] += rng.normal(0, 0.15, (len(pick), 2))
        elif kind == 2:
            boxes[pick, 3:6] *= rng.uniform(0.5, 1.6, (len(pick), 3))
        elif kind == 3:
            boxes[pick, 6] = rng.uniform(-0.1, 0.1, len(pick))
        elif kind == 4:
            t = int(np.flatnonzero(roles == 3)[0])
            boxes[pick, 2] = boxes[t, 2] + rng.uniform(-0.05, 0.3, len(pick))
            boxes[pick, :2] = boxes[t, :2] + rng.normal(0, 0.03, (len(pick), 2))
        elif kind == 5:
            roles = roles.copy()
            roles[roles == 2] = 1                      # no support (maybe on a box)
        batch.append((boxes, roles))
    singles = [domain.outside(b, r, base) for b, r in batch]
    boxes, roles = images.stack_views(batch)
    assert domain.outside_batch(boxes, roles, base) == singles
    reasons = {" ".join(w for w in s.split()[:3] if not w[0].isdigit()) for s in singles if s}
    assert len(reasons) >= 5 and "" in singles, reasons      # inside and outside, for several reasons


def test_the_occupancy_rule_agrees_with_pybullets_contacts():
    """occupied_rows against pybullet's penetration depths, boxes upright and turned, near touching."""
    import pybullet as pb
    from tampkit.core.pose import quat_from_euler

    client = pb.connect(pb.DIRECT)
    try:
        rng = np.random.default_rng(5)
        rows, agree, hits = [], 0, 0
        for k in range(400):
            ha, hb = rng.uniform(0.01, 0.08, 3), rng.uniform(0.01, 0.08, 3)
            d = (ha + hb) * rng.choice([-1, 1], 3) + rng.uniform(-0.02, 0.005, 3) * rng.choice([-1, 1], 3)
            d[2] = rng.uniform(-1, 1) * (ha[2] + hb[2])           # level with each other, mostly
            yaw = [0.0, 0.0] if k % 3 else list(rng.uniform(-0.8, 0.8, 2) * (rng.uniform(size=2) < 0.7))
            ids = [pb.createMultiBody(1, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=h.tolist(),
                                                                 physicsClientId=client),
                                      basePosition=p, baseOrientation=quat_from_euler(0, 0, y), physicsClientId=client)
                   for h, p, y in ((ha, [0, 0, 1], yaw[0]), (hb, [d[0], d[1], 1 + d[2]], yaw[1]))]
            pb.performCollisionDetection(physicsClientId=client)
            depth = -min([c[8] for c in pb.getContactPoints(ids[0], ids[1], physicsClientId=client)], default=1.0)
            for i in ids:
                pb.removeBody(i, physicsClientId=client)
            if abs(depth - learned.OCCUPIED_DEPTH) < 2e-4:
                continue                                 # too close to the threshold to call
            boxes = np.array([[0, 0, 1, *ha, yaw[0]], [d[0], d[1], 1 + d[2], *hb, yaw[1]]])
            said = learned.occupied_rows(boxes[None], np.array([[3, 4]], np.int8))[0] == (1,)
            agree += said == (depth > learned.OCCUPIED_DEPTH)
            hits += said
            rows.append(k)
        assert agree == len(rows) and 0.15 * len(rows) < hits < 0.85 * len(rows), (agree, hits, len(rows))
    finally:
        pb.disconnect(client)


def test_a_pair_found_at_one_location_is_never_proposed_together_again():
    """Unpack at 0.04 m, seed 1: the NFC finds blue's put-down where red stands; the planner must not
    then put the two together at one location after another (it did so 23 times, one lesson each)."""
    import re
    from tampkit import api

    problem = api.load_problem("unpack", resolution=0.04, seed=1)
    events = []
    result = api.solve(problem, checkers=["nfc", "motion"], seed=1, progress=events.append)
    assert result.solved
    shared = []
    for e in events:
        m = re.match(r"\(put-down (\w+) (\S+) ", e.get("failed") or "")
        if e.get("outcome") == "infeasible" and m and "meets" in (e.get("reason") or ""):
            together = [a for a in e["plan"] if a.startswith("(put-down ") and a.split()[2] == m.group(2)
                        and a.split()[1] != m.group(1)]
            shared.extend((m.group(1), a.split()[1]) for a in together)
    assert len(shared) == len(set(shared)), shared       # each pair at most once at a shared location


def _reject_all(tmp_path):
    meta, tensors = _shipped_tensors()
    last = max(int(k.split(".")[1]) for k in tensors if k.startswith("dense."))
    tensors[f"dense.{last}.weight"] = np.zeros_like(tensors[f"dense.{last}.weight"])
    tensors[f"dense.{last}.bias"] = np.full_like(tensors[f"dense.{last}.bias"], -20.0)
    return _write(tmp_path / "reject.safetensors", tensors, meta)


def test_a_screen_that_rejects_everything_is_audited_and_switched_off(tmp_path, tampkit_cli):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=nfc",
                    f"checkers.nfc.checkpoint={_reject_all(tmp_path)}", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    s = doc["stats"]
    assert len(doc["plan"]) == 6                    # plain IDTMP's length: no deepening past a wrong verdict
    assert s["screen_audits"] > 0 and s["screen_falsified"] > 0
    assert any("rejected" in n and "nfc" in n for n in doc["notes"])      # the >90 % warning names it
    assert s["cleared_constraints"] == 0


def _inverted(tmp_path):
    """The shipped NFC with its answers turned round: p(feasible) becomes 1 - p."""
    meta, tensors = _shipped_tensors()
    last = max(int(k.split(".")[1]) for k in tensors if k.startswith("dense."))
    for part in ("weight", "bias"):
        tensors[f"dense.{last}.{part}"] = -tensors[f"dense.{last}.{part}"]
    return _write(tmp_path / "inverted.safetensors", tensors, meta)


def test_a_screen_wrong_everywhere_does_not_deepen_the_search_to_the_last_horizon(tmp_path, tampkit_cli):
    # Unpack at 0.04 m under `state`: the inverted NFC's verdicts, kept as confident or as not yet
    # audited, made every horizon past 4 unsatisfiable with no plan proposed there to audit; the
    # search deepened to horizon 100 before lifting them (199 solver calls, 60 s; plain: 86, 3 s)
    docs = {}
    for name, extra in (("plain", []), ("inverted", ["feasibility=nfc", f"checkers.nfc.checkpoint={_inverted(tmp_path)}"])):
        out = tmp_path / f"{name}.json"
        r = tampkit_cli("solve", "unpack", "resolution=0.04", "generalisation=state", *extra, "--json", str(out))
        assert r.returncode == 0, r.stdout + r.stderr
        docs[name] = json.loads(out.read_text())
    inv, plain = docs["inverted"], docs["plain"]
    assert len(inv["plan"]) == len(plain["plan"]) == 6
    assert inv["stats"]["screen_falsified"] > 0
    assert not any("exhausted" in n for n in inv["notes"]), inv["notes"]
    assert inv["stats"]["solver_calls"] <= 1.5 * plain["stats"]["solver_calls"], (
        inv["stats"]["solver_calls"], plain["stats"]["solver_calls"])


def test_total_time_is_the_sum_of_its_phases(tmp_path, tampkit_cli):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.06", "feasibility=nfc", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads(out.read_text())["stats"]
    phases = ("parse_time", "ground_time", "setup_time", "encode_time", "solve_time", "upper_bound_time",
              "feasibility_time",
              "interface_time", "learn_time", "validation_time", "verify_time")
    measured = sum(s[p] for p in phases)
    assert s["encode_time"] + s["solve_time"] + s["upper_bound_time"] == pytest.approx(s["task_time"], abs=1e-5)
    assert measured <= s["total_time"] * 1.0001
    assert s["other_time"] <= 0.05 * s["total_time"], {p: s[p] for p in (*phases, "other_time", "total_time")}
    assert sum(s[p] for p in (*phases, "other_time")) == pytest.approx(s["total_time"], rel=1e-4, abs=1e-5)


def test_architecture_module_needs_no_torch():
    code = ("import sys\nfrom tampkit.feasibility import architecture, inference, domain, checkpoint\n"
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr
    assert replace(NFC, hidden=(8,)).hidden == (8,)
