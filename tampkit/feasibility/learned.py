"""The learned feasibility checkers `nfc` and `dvh`: screens that answer with a network's probability.

A query becomes a view with the same function the training data uses (`images.view_of_scene`): the
target at its pick pose, or the held body at its placing pose (a put-down is asked as the pick-up
that would undo it, in the direction the body is held), among the bodies of the world state. The
verdict is "feasible" when the probability for the query's direction exceeds `beta`. Every step of
a candidate plan is scored in one batched forward pass (`check_batch`).

The culprits of a rejection are the movable bodies inside the image's window: the network saw
nothing else that can move, so while the target and those bodies stay where they are it would
answer the same, which is what IDTMP's `relevant` generalisation needs.

Settings: `checkers.nfc.checkpoint` (default: the NFC shipped with tampkit), `checkers.nfc.beta`,
`checkers.nfc.threads`; the same for `dvh` (no DVH checkpoint ships: train one with
`tampkit run +experiment=train_dvh` and pass its path).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from tampkit.errors import InputError
from tampkit.feasibility import images, symmetry
from tampkit.feasibility.sampler import NEIGHBOUR
from tampkit.feasibility.protocol import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.world.scene import DIRECTIONS

CHECKPOINTS = Path(__file__).resolve().parent / "checkpoints"
SHIPPED = {"nfc": CHECKPOINTS / "nfc.safetensors"}
DEFAULTS: dict[str, Any] = {
    "checkpoint": "",        # a .safetensors file; empty: the shipped one
    "beta": 0.5,             # feasible when the predicted probability exceeds beta
    "threads": 1,            # torch CPU threads for the forward pass
}
CENTRES = {"nfc": "target", "dvh": "support"}


def checker_settings(name: str, settings: Mapping[str, Any]) -> dict[str, Any]:
    """The settings of checker name (nfc or dvh) with defaults, each checked (InputError naming checkers.NAME.KEY)."""
    unknown = sorted(set(settings) - set(DEFAULTS))
    if unknown:
        raise InputError(f"unknown setting (expected one of: {', '.join(DEFAULTS)})", source=f"checkers.{name}.{unknown[0]}")
    s = {**DEFAULTS, **settings}
    beta = s["beta"]
    if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not 0.0 <= beta <= 1.0:
        raise InputError(f"expected a probability from 0 to 1, got {beta!r}", source=f"checkers.{name}.beta")
    if isinstance(s["threads"], bool) or not isinstance(s["threads"], int) or s["threads"] < 1:
        raise InputError(f"expected a positive whole number, got {s['threads']!r}", source=f"checkers.{name}.threads")
    if not isinstance(s["checkpoint"], str):
        raise InputError(f"expected a file path, got {s['checkpoint']!r}", source=f"checkers.{name}.checkpoint")
    return s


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
        import torch    # imported here: registering the checker must not cost torch's import (a second)

        from tampkit.feasibility.checkpoint import check_robot, load_checkpoint

        self.name = name
        self.settings = checker_settings(name, dict(context.settings or {}))
        key = f"checkers.{name}.checkpoint"
        self.ckpt = load_checkpoint(resolve_checkpoint(name, self.settings["checkpoint"]), key=key)
        want = CENTRES.get(name)
        if want and self.ckpt.arch.image.centre != want:
            raise InputError(f"checkpoint {self.ckpt.path} is a {self.ckpt.arch.name} network on {self.ckpt.arch.image.name} "
                             f"images (centred on the {self.ckpt.arch.image.centre}); {name} needs images centred on "
                             f"the {want}", source=key)
        self.scene = context.scene
        check_robot(self.ckpt, self.scene, key)
        self.beta = float(self.settings["beta"])
        self.base = self.scene.robot.base_pose
        self.views = images.ViewBuilder(self.scene)
        torch.set_num_threads(int(self.settings["threads"]))
        # images come channels-last (images.render): the layout torch's CPU convolutions are fastest in
        self.ckpt.model.to(memory_format=torch.channels_last)
        self._torch = torch

    def close(self) -> None:
        """Nothing to release (the network lives in this process)."""

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        """Answer one query (a batch of one)."""
        return self.check_batch([query])[0]

    CHUNK = 64      # queries per forward pass: larger batches fall out of the CPU caches

    def check_batch(self, queries: Sequence[FeasibilityQuery]) -> list[FeasibilityResult]:
        """Answer queries with one forward pass per CHUNK of them."""
        out: list[FeasibilityResult] = []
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
        boxes, roles = images.stack_views(views)
        arch = self.ckpt.arch
        img, feat, g = images.network_inputs(boxes, roles, arch.image, self.base, arch.canonical)
        torch = self._torch
        with torch.inference_mode():
            probs = torch.sigmoid(self.ckpt.model(torch.from_numpy(img), torch.from_numpy(feat))).numpy()
        if g is not None:
            probs = symmetry.to_original(probs, g)
        dt = (time.perf_counter() - t0) / len(queries)
        out = []
        for k, q in enumerate(queries):
            p = float(probs[k, dirs[k]])
            ok = p > self.beta
            culprits = () if ok else self._in_window(views[k], names[k])
            out.append(FeasibilityResult(
                ok, self.name, probability=p, culprits=culprits, time=dt,
                reason="" if ok else f"{self.name}: p(feasible) = {p:.3f} <= beta {self.beta:g}",
                details={"direction": DIRECTIONS[dirs[k]]}))
        return out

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
        out = []
        for row, role, name in zip(boxes, roles, names):
            r = float(np.hypot(row[3], row[4]))        # a turned body's footprint lies within this radius
            if role == NEIGHBOUR and abs(row[0] - centre[0]) <= hw + r and abs(row[1] - centre[1]) <= hh + r:
                out.append(name)
        return tuple(sorted(out))


def nfc_factory(context: CheckerContext) -> LearnedChecker:
    """The NFC checker."""
    return LearnedChecker("nfc", context)


def dvh_factory(context: CheckerContext) -> LearnedChecker:
    """The DVH baseline checker."""
    return LearnedChecker("dvh", context)


NFC_SPEC = CheckerSpec(
    name="nfc", factory=nfc_factory, refines=False,
    description="neural feasibility classifier on the object-centred depth image (the paper's NFC); "
                "screens steps in one batched forward pass",
    defaults=dict(DEFAULTS))
DVH_SPEC = CheckerSpec(
    name="dvh", factory=dvh_factory, refines=False,
    description="deep visual heuristic baseline on the desktop depth image (needs checkers.dvh.checkpoint)",
    defaults=dict(DEFAULTS))
