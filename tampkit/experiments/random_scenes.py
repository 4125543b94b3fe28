"""Random Unpack scenes (the paper's Fig. 6): the two regions on tables at random places and heights.

A scene is the Unpack problem moved: a start table carrying region1 with the Unpack arrangement
(the green target, a 15 cm box on one side and a 20 cm box on another, 5 mm from it, blocking its
top grasp), and a goal table carrying region2, each at a random bearing and distance from the robot's
base and a random height. Scenes come from (seed, index) alone, so scene 17 of seed 0 is the same
scene on every machine and in every part of a split run; each is written as a pack folder
(domain.pddl, problem.pddl, scene.yaml, README.md) that `tampkit solve` takes.

The ranges are the settings `experiment.generator.*` (conf/experiment/random_unpack.yaml), checked
by `ranges_from`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from tampkit.core.errors import InputError
from tampkit.io import write_atomic

# The Unpack arrangement relative to region1's centre, in metres (domains/unpack/scene.yaml):
# name, footprint x/y, height, offset x/y, colour.
ARRANGEMENT = (("green", 0.05, 0.05, 0.10, 0.02, 0.0, (0.1, 0.75, 0.2)),
               ("blue", 0.05, 0.05, 0.15, -0.035, 0.0, (0.15, 0.35, 0.9)),
               ("red", 0.05, 0.05, 0.20, -0.01, -0.055, (0.9, 0.15, 0.15)))
START_REGION = (0.2, 0.2)          # region1's sides (the paper's start region)
GOAL_REGION = (0.3, 0.3)           # region2's sides
PEDESTAL = (0.2, 0.2, 0.6)         # the robot's mount, centred under the base
BASE_HEIGHT = 0.6


@dataclass(frozen=True)
class SceneRanges:
    """The generator's ranges: [low, high] pairs are sampled uniformly."""

    distance: tuple[float, float] = (0.42, 0.72)    # m: a table centre's horizontal distance from the base
    bearing: tuple[float, float] = (-135.0, 135.0)  # degrees from the robot's +x axis (its front)
    height: tuple[float, float] = (0.45, 0.8)       # m: a table top's height above the floor
    start_table: tuple[float, float] = (0.3, 0.3)   # m: the start table's top, x and y sides
    goal_table: tuple[float, float] = (0.4, 0.4)    # m: the goal table's top
    clearance: float = 0.05                         # m: kept between the two tables and from the mount
    max_tries: int = 200                            # placement tries for the goal table, per scene


def ranges_from(settings: Mapping[str, Any] | None, key: str = "experiment.generator") -> SceneRanges:
    """SceneRanges from settings, every value checked (InputError naming key.NAME)."""
    settings = dict(settings or {})
    known = {f.name for f in fields(SceneRanges)}
    unknown = sorted(set(settings) - known)
    if unknown:
        raise InputError(f"unknown setting {unknown[0]!r} (known: {', '.join(sorted(known))})",
                         source=f"{key}.{unknown[0]}")
    out: dict[str, Any] = {}
    for f in fields(SceneRanges):
        if f.name not in settings:
            continue
        v, where = settings[f.name], f"{key}.{f.name}"
        if f.name in ("clearance", "max_tries"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise InputError(f"expected a non-negative number, got {v!r}", source=where)
            if f.name == "max_tries" and (int(v) != v or v < 1):
                raise InputError(f"expected a whole number >= 1, got {v!r}", source=where)
            out[f.name] = int(v) if f.name == "max_tries" else float(v)
            continue
        if (not isinstance(v, (list, tuple)) or len(v) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)):
            raise InputError(f"expected two numbers, got {v!r}", source=where)
        lo, hi = float(v[0]), float(v[1])
        if f.name in ("start_table", "goal_table"):
            if lo <= 0 or hi <= 0:
                raise InputError(f"expected positive sides, got {v!r}", source=where)
        elif lo > hi:
            raise InputError(f"expected [low, high] with low <= high, got {v!r}", source=where)
        if f.name == "distance" and lo <= 0:
            raise InputError(f"expected positive distances, got {v!r}", source=where)
        if f.name == "height" and lo <= 0:
            raise InputError(f"expected heights above the floor, got {v!r}", source=where)
        out[f.name] = (lo, hi)
    r = SceneRanges(**out)
    if r.start_table[0] < START_REGION[0] or r.start_table[1] < START_REGION[1]:
        raise InputError(f"the start table must hold region1 ({START_REGION[0]} x {START_REGION[1]} m)",
                         source=f"{key}.start_table")
    if r.goal_table[0] < GOAL_REGION[0] or r.goal_table[1] < GOAL_REGION[1]:
        raise InputError(f"the goal table must hold region2 ({GOAL_REGION[0]} x {GOAL_REGION[1]} m)",
                         source=f"{key}.goal_table")
    return r


@dataclass(frozen=True)
class RandomScene:
    """One generated scene: where its tables stand, and its scene.yaml contents."""

    index: int
    seed: int
    start: tuple[float, float, float]    # the start table top's centre (x, y, height)
    goal: tuple[float, float, float]
    data: dict                           # the scene file's contents


def _table_at(rng: np.random.Generator, r: SceneRanges) -> tuple[float, float, float]:
    d = rng.uniform(*r.distance)
    b = math.radians(rng.uniform(*r.bearing))
    return (d * math.cos(b), d * math.sin(b), float(rng.uniform(*r.height)))


def _apart(a_centre, a_size, b_centre, b_size, gap: float) -> bool:
    """Whether two axis-aligned footprints are at least gap apart along x or along y."""
    return (abs(a_centre[0] - b_centre[0]) >= (a_size[0] + b_size[0]) / 2 + gap
            or abs(a_centre[1] - b_centre[1]) >= (a_size[1] + b_size[1]) / 2 + gap)


def generate(seed: int, index: int, ranges: SceneRanges = SceneRanges()) -> RandomScene | None:
    """Scene `index` of `seed` (None when no goal table fits within ranges.max_tries)."""
    rng = np.random.default_rng([int(seed), int(index), 0x5EED])
    mount = (PEDESTAL[0], PEDESTAL[1])
    start = goal = None
    for _ in range(ranges.max_tries):
        start = _table_at(rng, ranges)
        if _apart(start, ranges.start_table, (0.0, 0.0), mount, ranges.clearance):
            break
    else:
        return None
    for _ in range(ranges.max_tries):
        goal = _table_at(rng, ranges)
        if (_apart(goal, ranges.goal_table, (0.0, 0.0), mount, ranges.clearance)
                and _apart(goal, ranges.goal_table, start, ranges.start_table, ranges.clearance)):
            break
    else:
        return None
    return RandomScene(index, seed, start, goal, _scene_data(seed, index, start, goal, ranges))


def _r(v: float) -> float:
    return round(float(v), 4)      # tenths of a millimetre: the file stays readable, the scene the same


def _scene_data(seed: int, index: int, start, goal, r: SceneRanges) -> dict:
    bodies = [{"name": "pedestal", "size": list(PEDESTAL), "position": [0.0, 0.0, PEDESTAL[2] / 2],
               "color": [0.35, 0.35, 0.38]}]
    # heights rounded first, and every z derived from the rounded ones: a table's top and the boxes'
    # bottoms meet exactly (the scene loader refuses bodies that overlap by more than 5 um)
    for name, (x, y, h), (sx, sy), colour in (("start_table", start, r.start_table, [0.76, 0.6, 0.42]),
                                              ("goal_table", goal, r.goal_table, [0.62, 0.5, 0.4])):
        h = _r(h)
        bodies.append({"name": name, "size": [_r(sx), _r(sy), h], "position": [_r(x), _r(y), h / 2],
                       "color": colour})
    x, y, h = start
    for name, sx, sy, sz, dx, dy, colour in ARRANGEMENT:
        bodies.append({"name": name, "size": [sx, sy, sz],
                       "position": [_r(x + dx), _r(y + dy), round(_r(h) + sz / 2, 6)],
                       "movable": True, "color": list(colour)})
    return {
        "description": (f"Random Unpack scene {index} of seed {seed} (tampkit +experiment=random_unpack): the "
                        "Unpack arrangement on a start table, the goal region on another, both at random "
                        "places and heights around the robot."),
        "robot": {"urdf": "iiwa_gripper", "base_position": [0.0, 0.0, BASE_HEIGHT]},
        "bodies": bodies,
        "regions": [{"name": "region1", "support": "start_table", "center": [_r(start[0]), _r(start[1])],
                     "size": list(START_REGION)},
                    {"name": "region2", "support": "goal_table", "center": [_r(goal[0]), _r(goal[1])],
                     "size": list(GOAL_REGION)}],
        "bindings": {
            "location_type": "location",
            "location_facts": ["(in {location} {region})"],
            "body_facts": ["(at {body} {location})"],
            "directions": {"pz": "+z"},
            "actions": {"pick-up": {"kind": "pick", "body": "b", "location": "l", "direction": "d"},
                        "put-down": {"kind": "place", "body": "b", "location": "l", "direction": "d"}},
        },
    }


def write_pack(scene: RandomScene, folder: str | Path) -> Path:
    """Write scene as a pack folder: Unpack's domain and problem, the scene file, a README; returns it.

    Every file is written atomically, so a pack interrupted half-way is completed by writing it again.
    """
    import yaml

    from tampkit.domain_pack import shipped_domains_root

    out = Path(folder)
    unpack = shipped_domains_root() / "unpack"
    write_atomic(out / "domain.pddl", (unpack / "domain.pddl").read_text())
    write_atomic(out / "problem.pddl", (unpack / "problem.pddl").read_text())
    write_atomic(out / "scene.yaml", yaml.safe_dump(scene.data, sort_keys=False, default_flow_style=None, width=110))
    write_atomic(out / "README.md",
                 f"# Random Unpack scene {scene.index} (seed {scene.seed})\n\n"
                 f"Start table top at ({scene.start[0]:.3f}, {scene.start[1]:.3f}) m, {scene.start[2]:.3f} m high; "
                 f"goal table top at ({scene.goal[0]:.3f}, {scene.goal[1]:.3f}) m, {scene.goal[2]:.3f} m high.\n\n"
                 "    tampkit solve . resolution=0.04                  # plain IDTMP\n"
                 "    tampkit solve . resolution=0.04 feasibility=nfc  # IDTMP-NFC\n")
    return out


def plot_scenes(packs: list[Path], path: Path, columns: int = 5, size: tuple[int, int] = (320, 240)) -> Path:
    """A grid of renders (pybullet's TinyRenderer, no display) of the scenes in packs, like the paper's Fig. 6."""
    from tampkit.io import pyplot, save_png
    from tampkit.world.replay import render_still, scene_document
    from tampkit.world.scene import load_scene

    columns = max(1, min(columns, len(packs)))
    rows = max(1, math.ceil(len(packs) / columns))
    fig, axes = pyplot().subplots(rows, columns, figsize=(2.6 * columns, 2.1 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, pack in zip(axes.flat, packs):
        doc = {"scene": scene_document(load_scene(pack / "scene.yaml")), "plan": []}
        ax.imshow(render_still(doc, size))
        ax.set_title(pack.name.replace("_", " "), fontsize=8)
    fig.tight_layout()
    return save_png(fig, path, dpi=100)
