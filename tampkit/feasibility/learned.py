"""The learned feasibility checkers `nfc` and `dvh`: screens that answer with a network's probability.

A query becomes a view with the same function the training data uses (`images.view_of_scene`): the
target at its pick pose, or the held body at its placing pose (a put-down is asked as the pick-up
that would undo it, in the direction the body is held), among the bodies of the world state. The
verdict is "feasible" when the probability for the query's direction exceeds `beta`. Every step of
a candidate plan is scored in one batched forward pass (`check_batch`).

The culprits of a rejection are the movable bodies inside the image's window: the network saw
nothing else that can move, so while the target and those bodies stay where they are it would
answer the same, which is what IDTMP's `relevant` generalisation needs.

A place whose placing pose meets another body (deeper than OCCUPIED_DEPTH) is not the network's
to answer: it is infeasible whatever the robot does, the motion checker refuses it outright and the
datasets label it so without planning ("occupied"). The checker answers it by geometry, with the
refiner's typed failure (stage and kind `occupied`, the bodies met), which the planner confirms
and then learns as it learns the refiner's (docs/learning.md).

The network runs in numpy (tampkit/feasibility/inference.py) on the checkpoint's arrays: loading a
checker imports no torch. A query outside the ranges the model card records (tampkit/feasibility/
domain.py) is not screened: the answer is "feasible" with `details["abstained"]` set, so the refiner
decides it. A checkpoint whose card marks it degenerate (one class everywhere, or a ROC AUC under
the floor) is refused unless `allow_degenerate` is set.

Settings: `checkers.nfc.checkpoint` (default: the NFC shipped with tampkit), `checkers.nfc.beta`,
`checkers.nfc.threads`, `checkers.nfc.abstain`, `checkers.nfc.occupancy`, `checkers.nfc.allow_degenerate`; the
same for `dvh`
(default: the 0.8 x 0.6 m DVH of the nfc_vs_dvh experiment; `tampkit run +experiment=train_dvh` trains others).
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from tampkit.core.errors import InputError
from tampkit.feasibility import images, symmetry
from tampkit.feasibility.sampler import NEIGHBOUR, TARGET
from tampkit.core.failure import Failure, FailureKind, Stage
from tampkit.core.feasibility import CheckerContext, FeasibilityQuery, FeasibilityResult
from tampkit.core.geometry import Box, penetration
from tampkit.core.pose import Pose, quat_from_euler
from tampkit.core.settings import build, defaults_of
from tampkit.feasibility.settings import MAX_THREADS, LearnedSettings  # noqa: F401 - MAX_THREADS: its old home
from tampkit.world.scene import DIRECTIONS

CHECKPOINTS = Path(__file__).resolve().parent / "checkpoints"
# the DVH: Table I's 0.8 x 0.6 m baseline (checkpoints/dvh.md); dvh_wide.safetensors beside it is the 1.6 x 1.2 m one
SHIPPED = {"nfc": CHECKPOINTS / "nfc.safetensors", "dvh": CHECKPOINTS / "dvh.safetensors"}
CENTRES = {"nfc": "target", "dvh": "support"}
# a placing pose that meets a body deeper than this is occupied: coarser than the motion checker's
# default collision tolerance, so the rule refuses no pose that checker would accept
OCCUPIED_DEPTH = 1e-4


DEFAULTS = defaults_of(LearnedSettings)   # deprecated: LearnedSettings holds the defaults (kept for older code)


def checker_settings(name: str, settings: LearnedSettings | Mapping[str, Any] | None) -> LearnedSettings:
    """The settings of checker name (nfc or dvh): an instance, or a mapping over the defaults, checked
    (InputError naming checkers.NAME.KEY)."""
    return build(LearnedSettings, settings, f"checkers.{name}")


def resolve_checkpoint(name: str, path: str) -> Path:
    """The checkpoint file a setting names (empty: the shipped one)."""
    if path:
        return Path(path).expanduser()
    if name not in SHIPPED:
        raise InputError(f"no {name} checkpoint ships with tampkit: train one (tampkit run +experiment=train_{name}) "
                         f"and pass it as checkers.{name}.checkpoint=PATH", source=f"checkers.{name}.checkpoint")
    return SHIPPED[name]


class LearnedChecker:
    """A screen backed by a feasibility network checkpoint (see the module docstring)."""

    refines = False

    def __init__(self, name: str, context: CheckerContext):
        from tampkit.feasibility.checkpoint import check_robot, read_checkpoint
        from tampkit.feasibility.domain import TrainedDomain
        from tampkit.feasibility.inference import NumpyNet

        t0 = time.perf_counter()
        self.name = name
        self.settings = checker_settings(name, context.settings)
        key = f"checkers.{name}.checkpoint"
        self.ckpt = read_checkpoint(resolve_checkpoint(name, self.settings.checkpoint), key=key)
        want = CENTRES.get(name)
        if want and self.ckpt.arch.image.centre != want:
            raise InputError(f"checkpoint {self.ckpt.path} is a {self.ckpt.arch.name} network on {self.ckpt.arch.image.name} "
                             f"images (centred on the {self.ckpt.arch.image.centre}); {name} needs images centred on "
                             f"the {want}", source=key)
        degenerate = self.ckpt.card.get("degenerate")
        if degenerate and not self.settings.allow_degenerate:
            raise InputError(f"checkpoint {self.ckpt.path} is marked degenerate in its card ({degenerate}): it would "
                             f"screen out feasible steps wholesale; set checkers.{name}.allow_degenerate=true to use "
                             "it anyway", source=key)
        self.scene = context.scene
        check_robot(self.ckpt, self.scene, key)
        self.beta = float(self.settings.beta)
        self.base = self.scene.robot.base_pose
        self.views = images.ViewBuilder(self.scene)
        self.net = NumpyNet(self.ckpt.arch, self.ckpt.tensors)
        domain = self.ckpt.card.get("trained_domain")
        self.domain = TrainedDomain.from_json(domain) if domain and self.settings.abstain else None
        self.threads = int(self.settings.threads)
        self.abstained = 0
        # the same view gives the same answer: IDTMP asks the same steps again in every plan that shares them
        # view -> (why outside, probabilities, rows the target meets)
        self._answers: dict[tuple, tuple[str, np.ndarray, tuple[int, ...]]] = {}
        self.load_time = time.perf_counter() - t0

    def close(self) -> None:
        """Nothing to release (the network lives in this process)."""

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        """Answer one query (a batch of one)."""
        return self.check_batch([query])[0]

    CHUNK = 64      # queries per forward pass: larger batches fall out of the CPU caches
    MAX_ANSWERS = 200_000

    def check_batch(self, queries: Sequence[FeasibilityQuery]) -> list[FeasibilityResult]:
        """Answer queries with one forward pass per CHUNK of them (those outside the trained ranges abstained)."""
        out: list[FeasibilityResult] = []
        with _blas_threads(self.threads):
            for k in range(0, len(queries), self.CHUNK):
                out += self._check_chunk(queries[k:k + self.CHUNK])
        return out

    def _check_chunk(self, queries: Sequence[FeasibilityQuery]) -> list[FeasibilityResult]:
        t0 = time.perf_counter()
        if not queries:
            return []
        views, dirs, names = [], [], []
        for q in queries:
            if q.kind not in ("pick", "place"):
                raise InputError(f"{self.name}: unknown action kind {q.kind!r} (expected pick or place)",
                                 source=q.action or None)
            boxes, roles, who = self.view(q)
            views.append((boxes, roles))
            names.append(who)
            dirs.append(DIRECTIONS.index(self.direction(q)))
        keys = [(b.tobytes(), r.tobytes()) for b, r in views]
        # a new view: whether it lies outside the trained ranges, and else the network's answer
        answers = [self._answers.get(key) for key in keys]
        new = list({keys[k]: k for k, a in enumerate(answers) if a is None}.values())
        if new:
            boxes, roles = images.stack_views([views[k] for k in new])
            met = occupied_rows(boxes, roles) if self.settings.occupancy else [()] * len(new)
            why = (self.domain.outside_batch(boxes, roles, self.base.position) if self.domain is not None
                   else [""] * len(new))
            # the network answers every view inside its ranges, occupied ones too: a cached view may
            # be asked again as a pick, which the occupancy rule does not decide
            inside = [i for i, w in enumerate(why) if not w]
            p = np.zeros((len(new), len(DIRECTIONS)), np.float64)
            if inside:
                arch = self.ckpt.arch
                if len(inside) < len(new):
                    boxes, roles = boxes[inside], roles[inside]
                img, feat, g = images.network_inputs(boxes, roles, arch.image, self.base, arch.canonical,
                                                     channels_last=False)
                p[inside] = _sigmoid(self.net(img, feat))
                if g is not None:
                    p[inside] = symmetry.to_original(p[inside], g)
            fresh = {keys[k]: (why[i], p[i], met[i]) for i, k in enumerate(new)}
            if len(self._answers) > self.MAX_ANSWERS:
                self._answers.clear()
            self._answers.update(fresh)
            answers = [a if a is not None else fresh[key] for a, key in zip(answers, keys)]
        dt = (time.perf_counter() - t0) / len(queries)
        out = []
        for k, q in enumerate(queries):
            direction = DIRECTIONS[dirs[k]]
            why, probs, met = answers[k]
            if met and q.kind == "place":
                out.append(self._occupied(q, direction, [names[k][r] for r in met], views[k][1], met, dt))
                continue
            if why:
                self.abstained += 1
                out.append(FeasibilityResult(True, self.name, time=dt,
                                             reason=f"{self.name} abstained: {why}",
                                             details={"direction": direction, "abstained": why}))
                continue
            p = float(probs[dirs[k]])
            ok = p > self.beta
            culprits = () if ok else self._in_window(views[k], names[k])
            out.append(FeasibilityResult(
                ok, self.name, probability=p, culprits=culprits, time=dt,
                reason="" if ok else f"{self.name}: p(feasible) = {p:.3f} <= beta {self.beta:g}",
                details={"direction": direction}))
        return out

    def _occupied(self, q: FeasibilityQuery, direction: str, met: list[str], roles: np.ndarray,
                  rows: tuple[int, ...], dt: float) -> FeasibilityResult:
        """The answer for a placing pose that meets bodies: infeasible, with the refiner's typed failure."""
        movable = tuple(sorted(n for n, r in zip(met, rows) if roles[r] == NEIGHBOUR))
        return FeasibilityResult(False, self.name, probability=0.0, culprits=movable, time=dt,
                                 reason=f"{self.name}: the placing pose of {q.body} meets {', '.join(sorted(met))}",
                                 details={"direction": direction, "occupied": sorted(met)},
                                 failure=Failure(Stage.OCCUPIED, FailureKind.OCCUPIED, None, tuple(sorted(met))))

    def direction(self, q: FeasibilityQuery) -> str:
        """The grasp direction asked about: a place uses the direction the body is held with."""
        if q.kind == "place" and q.state.grasp is not None:
            return q.state.grasp.direction
        if q.direction not in DIRECTIONS:
            raise InputError(f"{self.name}: unknown grasp direction {q.direction!r}", source=q.action or None)
        return q.direction

    def view(self, q: FeasibilityQuery) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The query's view (boxes, roles, body names): its target at the pick or place pose among the world state's bodies."""
        held = [q.state.held] if q.state.held and q.state.held != q.body else []
        return self.views.view(q.body, q.target_pose, q.state.poses, exclude=held)

    def _in_window(self, view: tuple[np.ndarray, np.ndarray], names: list[str]) -> tuple[str, ...]:
        """The view's movable bodies (not the target) whose footprint meets the image window (either orientation)."""
        boxes, roles = view
        spec = self.ckpt.arch.image
        centre = images.window_centre(boxes, roles, spec)
        hw = hh = max(spec.size) / 2
        if not self.ckpt.arch.canonical:
            hw, hh = spec.size[0] / 2, spec.size[1] / 2
        r = np.hypot(boxes[:, 3], boxes[:, 4])        # a turned body's footprint lies within this radius
        meets = ((roles == NEIGHBOUR) & (np.abs(boxes[:, 0] - centre[0]) <= hw + r)
                 & (np.abs(boxes[:, 1] - centre[1]) <= hh + r))
        return tuple(sorted(names[k] for k in np.flatnonzero(meets).tolist()))


def occupied_rows(boxes: np.ndarray, roles: np.ndarray, depth: float = OCCUPIED_DEPTH) -> list[tuple[int, ...]]:
    """Per view of a batch (boxes (N, K, 7), roles (N, K)), the rows whose body the target meets deeper than depth."""
    n = len(boxes)
    t = np.argmax(roles == TARGET, axis=1)
    target = boxes[np.arange(n), t]                                    # (N, 7)
    overlap = target[:, None, 3:6] + boxes[:, :, 3:6] - np.abs(boxes[:, :, 0:3] - target[:, None, 0:3])
    level = (target[:, None, 6] == 0.0) & (boxes[:, :, 6] == 0.0)
    # upright boxes turned about z alone: for two unturned ones the smallest overlap is the depth;
    # a turned one is tested exactly (separating axes) where its bounding circle comes near
    reach = np.hypot(target[:, None, 3], target[:, None, 4]) + np.hypot(boxes[:, :, 3], boxes[:, :, 4])
    near = (np.hypot(*(boxes[:, :, 0:2] - target[:, None, 0:2]).transpose(2, 0, 1)) < reach) & (overlap[:, :, 2] > depth)
    hit = np.where(level, overlap.min(axis=2) > depth, near)
    hit &= (roles != 0)
    hit[np.arange(n), t] = False
    out: list[tuple[int, ...]] = [()] * n
    for v in np.flatnonzero(hit.any(axis=1)).tolist():        # most views meet nothing
        rows = np.flatnonzero(hit[v])
        if not level[v, rows].all():
            rows = [r for r in rows if level[v, r] or penetration(_box(target[v]), _box(boxes[v, r])) > depth]
        out[v] = tuple(int(r) for r in rows)
    return out


def _box(row: np.ndarray) -> Box:
    return Box(tuple(float(v) for v in row[3:6]),
               Pose(tuple(float(v) for v in row[0:3]), quat_from_euler(0.0, 0.0, float(row[6]))))


def _sigmoid(x: np.ndarray) -> np.ndarray:
    """The logistic function without overflow warnings for large logits."""
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(x, np.float64)))


_BLAS = None
_BLAS_KEPT = None      # the limit keep_blas_single_threaded set (held: not restored)


def _blas_threads(n: int):
    """A context that limits the BLAS library's threads to n while the network runs.

    More threads than the work needs only contend for the cores on a loaded machine; the
    controller (threadpoolctl) is made once per process, each limit then costs microseconds.
    Where the BLAS libraries already run n threads, nothing is set: in a forked process (a
    sweep's run) OpenBLAS rebuilds its thread pool at the first setting, and a worker of the new
    pool spins on the other core for about a tenth of a second.
    """
    global _BLAS
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController().select(user_api="blas")
    if all(lib.num_threads == n for lib in _BLAS.lib_controllers):
        return contextlib.nullcontext()
    return _BLAS.limit(limits=n)


def keep_blas_single_threaded() -> None:
    """Limit this process's BLAS libraries to one thread from now on.

    For a process that forks runs (a sweep): each run is one solve on one core, and a run that
    inherits one thread does not reset its BLAS (see _blas_threads).
    """
    global _BLAS_KEPT
    if _BLAS_KEPT is None:
        from threadpoolctl import threadpool_limits

        _BLAS_KEPT = threadpool_limits(limits=1, user_api="blas")


def nfc_factory(context: CheckerContext) -> LearnedChecker:
    """The NFC checker."""
    return LearnedChecker("nfc", context)


def dvh_factory(context: CheckerContext) -> LearnedChecker:
    """The DVH baseline checker."""
    return LearnedChecker("dvh", context)

