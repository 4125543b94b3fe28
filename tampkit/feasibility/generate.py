"""Generating a feasibility dataset: independent shards, in parallel on local cores or as cluster jobs.

The dataset of (size, seed, settings) is cut into shards of `shard_size` scenes. Scene i is a
function of (seed, i) alone: its random generator is seeded from both, so a shard's bytes do not
depend on which process makes it, in which order, or how many workers there are. A shard is written
to a temporary name and renamed, with a small summary beside it; generation.json, written before
the first shard, records the settings, and a run on a folder made with other settings is refused.

Work is split two ways, which combine:
* `workers` local processes (a process pool) share the shards of one job;
* `parts` jobs (Hydra multirun, e.g. on SLURM with hydra-submitit-launcher) each make the shards
  whose index % parts == part; whichever job finds every shard present writes manifest.json.
A killed run resumes where it stopped: shards whose file matches its summary's checksum are kept.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from tampkit.errors import InputError
from tampkit.feasibility import dataset as ds
from tampkit.feasibility.labels import Labeller
from tampkit.feasibility.sampler import check_sampler, robot_setup, sample_scene, scene_arrays
from tampkit.io import read_json, write_json

MAX_RESAMPLES = 1000     # start-colliding scenes resampled per scene before giving up


@dataclass(frozen=True)
class GenerationPlan:
    """What every job of one dataset agrees on: size, seed, shard size and the settings."""

    size: int
    seed: int
    shard_size: int
    robot: dict
    sampler: dict
    motion: dict

    def to_json(self) -> dict:
        """generation.json's content."""
        return {"size": self.size, "seed": self.seed, "shard_size": self.shard_size,
                "config": {"robot": self.robot, "sampler": self.sampler, "motion": self.motion}}

    @property
    def shard_count(self) -> int:
        """Number of shards."""
        return (self.size + self.shard_size - 1) // self.shard_size

    def shard_range(self, index: int) -> tuple[int, int]:
        """(first scene, number of scenes) of shard index."""
        first = index * self.shard_size
        return first, min(self.shard_size, self.size - first)


def plan_from_settings(dataset: Mapping[str, Any], motion: Mapping[str, Any]) -> GenerationPlan:
    """The plan of the `dataset.*` settings and the `checkers.motion.*` settings (labels use planning's)."""
    from tampkit.feasibility.motion import DEFAULTS, _validate

    for key in ("size", "seed", "shard_size", "workers", "part", "parts"):
        v = dataset[key]
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputError(f"expected a whole number, got {v!r}", source=f"dataset.{key}")
    if dataset["size"] < 1:
        raise InputError(f"expected at least 1 scene, got {dataset['size']}", source="dataset.size")
    if dataset["shard_size"] < 1:
        raise InputError(f"expected at least 1, got {dataset['shard_size']}", source="dataset.shard_size")
    if dataset["seed"] < 0:
        raise InputError(f"expected a non-negative seed, got {dataset['seed']}", source="dataset.seed")
    if dataset["parts"] < 1 or not 0 <= dataset["part"] < dataset["parts"]:
        raise InputError(f"expected 0 <= part < parts, got part={dataset['part']} parts={dataset['parts']}",
                         source="dataset.part")
    if dataset["workers"] < 0:
        raise InputError(f"expected 0 (one per core) or more, got {dataset['workers']}", source="dataset.workers")
    sampler = check_sampler(dict(dataset["sampler"]))
    robot = dict(dataset["robot"])
    robot_setup(robot)
    settings = {**DEFAULTS, **dict(motion or {})}
    _validate(settings)
    settings["culprit_analysis"] = False          # never changes a verdict (see labels.py)
    return GenerationPlan(int(dataset["size"]), int(dataset["seed"]), int(dataset["shard_size"]), robot,
                          {k: list(v) if isinstance(v, tuple) else v for k, v in sampler.items()}, settings)


def scene_seed(seed: int, index: int) -> int:
    """The 63-bit seed of scene index of a dataset with seed (its sampler and its motion checker use it)."""
    state = np.random.SeedSequence([int(seed), int(index)]).generate_state(2, np.uint32)
    return int((int(state[0]) << 32 | int(state[1])) >> 1)


# ---------------------------------------------------------------------------------------------
# One shard (in whatever process)


class ShardMaker:
    """Makes shards of one plan; keeps one labeller (one pybullet world) for all of them."""

    def __init__(self, plan: GenerationPlan):
        self.plan = plan
        self.setup = robot_setup(plan.robot)
        self.sampler = check_sampler(plan.sampler)
        self.labeller = Labeller(self.setup, plan.motion)

    def make(self, index: int, tick: Callable[[int], None] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        """The arrays of shard index and its statistics (resampled scenes, worker seconds)."""
        first, count = self.plan.shard_range(index)
        out = {name: np.zeros((count, *shape), dtype) for name, (dtype, shape) in ds.ARRAYS.items()}
        rejected = wall = 0
        t0 = time.perf_counter()
        for k in range(count):
            i = first + k
            seed = scene_seed(self.plan.seed, i)
            rng = np.random.default_rng(seed)
            for _ in range(MAX_RESAMPLES):
                scene = sample_scene(rng, self.sampler, self.setup)
                if self.labeller.start_valid(scene):
                    break
                rejected += 1
            else:
                raise InputError(f"scene {i}: {MAX_RESAMPLES} sampled scenes in a row collide with the robot's "
                                 "initial configuration; change the ranges", source="dataset.sampler")
            labels = self.labeller.label(scene, seed)
            boxes, roles = scene_arrays(scene)
            out["index"][k], out["seed"][k] = i, seed
            out["boxes"][k], out["roles"][k] = boxes, roles
            out["feasible"][k] = labels.feasible
            out["failure"][k] = labels.failures
            out["hits"][k] = labels.hits
            wall += labels.wall_clock_limited
            if tick is not None:
                tick(1)
        return out, {"rejected": rejected, "wall_clock_limited": wall, "seconds": time.perf_counter() - t0}

    def close(self) -> None:
        """Release the labeller."""
        self.labeller.close()


_WORKER: dict[str, Any] = {}


def _init_worker(plan: GenerationPlan, queue) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER["maker"] = ShardMaker(plan)
    _WORKER["queue"] = queue


def _worker_shard(folder: str, index: int) -> dict:
    maker: ShardMaker = _WORKER["maker"]
    queue = _WORKER["queue"]
    arrays, extra = maker.make(index, (lambda n: queue.put(n)) if queue is not None else None)
    return ds.write_shard(Path(folder), index, arrays, extra)


# ---------------------------------------------------------------------------------------------
# A job: some or all shards, then the manifest when every shard is there


def available_cores() -> int:
    """The cores this process may use (a cluster allocation, not the whole node)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def existing_summary(folder: Path, index: int) -> dict | None:
    """The summary of shard index if its file is present and matches the summary's checksum."""
    spath = folder / ds.shard_name(index).replace(".npz", ".json")
    dpath = folder / ds.shard_name(index)
    if not (spath.is_file() and dpath.is_file()):
        return None
    try:
        summary = json.loads(spath.read_text())
        return summary if summary.get("sha256") == ds.sha256(dpath.read_bytes()) else None
    except (OSError, ValueError, UnicodeDecodeError, RecursionError):
        return None


def claim(folder: Path, plan: GenerationPlan) -> None:
    """Record the plan in generation.json, or refuse a folder made with other settings."""
    gpath = folder / "generation.json"
    want = plan.to_json()
    if gpath.is_file():
        have = read_json(gpath, "generation record")
        diff = _differences(have, json.loads(json.dumps(want)))
        if diff:
            raise InputError("this folder holds a dataset made with other settings (differing: "
                             f"{', '.join(diff[:6])}); choose another dataset.path", source=str(gpath))
        return
    if folder.exists() and any(p.name not in (".", "..") for p in folder.iterdir()):
        if not (folder / ds.SHARDS).is_dir():
            raise InputError("the folder exists and is not a dataset; choose another dataset.path",
                             source=str(folder))
    write_json(gpath, want)


def _differences(a: Any, b: Any, prefix: str = "") -> list[str]:
    """The setting keys (as written on the command line) whose values differ between two plans."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _differences(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    if a == b:
        return []
    key = prefix.rstrip(".")
    if key.startswith("config.motion."):
        return ["checkers.motion." + key[len("config.motion."):]]
    return ["dataset." + key.removeprefix("config.")]


def generate(plan: GenerationPlan, folder: str | Path, *, workers: int = 0, part: int = 0, parts: int = 1,
             progress: Callable[[int, int], None] | None = None) -> dict | None:
    """Make this job's missing shards, then the manifest if every shard exists; returns it (or None).

    progress(done, total) is called as scenes are labelled (done counts the scenes already on disk).
    """
    folder = Path(folder)
    claim(folder, plan)
    (folder / ds.SHARDS).mkdir(parents=True, exist_ok=True)
    mine = [i for i in range(plan.shard_count) if i % parts == part]
    summaries: dict[int, dict] = {}
    todo = []
    for i in mine:
        s = existing_summary(folder, i)
        if s is None:
            todo.append(i)
            for stale in (folder / ds.SHARDS).glob(f".shard-{i:05d}.*.tmp"):
                stale.unlink(missing_ok=True)       # a run killed while writing shard i
        else:
            summaries[i] = s
    total = sum(plan.shard_range(i)[1] for i in mine)
    done = total - sum(plan.shard_range(i)[1] for i in todo)
    if progress is not None:
        progress(done, total)
    workers = workers or available_cores()
    workers = max(1, min(workers, len(todo)))
    if todo and workers == 1:
        maker = ShardMaker(plan)
        try:
            for i in todo:
                def tick(n: int) -> None:
                    nonlocal done
                    done += n
                    if progress is not None:
                        progress(done, total)
                arrays, extra = maker.make(i, tick)
                summaries[i] = ds.write_shard(folder, i, arrays, extra)
        finally:
            maker.close()
    elif todo:
        ctx = mp.get_context("spawn")
        queue = ctx.Queue()
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                 initargs=(plan, queue)) as pool:
            futures = {pool.submit(_worker_shard, str(folder), i): i for i in todo}
            pending = set(futures)
            while pending:
                while not queue.empty():
                    done += queue.get()
                if progress is not None:
                    progress(done, total)
                finished = {f for f in pending if f.done()}
                for f in finished:
                    summaries[futures[f]] = f.result()      # a worker's error surfaces here
                pending -= finished
                if pending:
                    time.sleep(0.1)
            while not queue.empty():
                done += queue.get()
        if progress is not None:
            progress(done, total)
    return finish(plan, folder)


def finish(plan: GenerationPlan, folder: Path) -> dict | None:
    """Write manifest.json once every shard is present (from the shard summaries); None while some are missing."""
    summaries = []
    for i in range(plan.shard_count):
        s = existing_summary(folder, i)
        if s is None:
            return None
        summaries.append(s)
    shards = [{"file": s["file"], "sha256": s["sha256"], "size": s["size"], "first": s["first"]} for s in summaries]
    seconds = sum(float(s.get("seconds", 0.0)) for s in summaries)
    generation = {"seconds": round(seconds, 3),
                  "scenes_per_worker_second": round(plan.size / seconds, 3) if seconds else None,
                  "rejected": int(sum(s.get("rejected", 0) for s in summaries)),
                  "wall_clock_limited": int(sum(s.get("wall_clock_limited", 0) for s in summaries))}
    manifest = ds.manifest_for(plan.to_json(), shards, summaries, generation)
    write_json(folder / "manifest.json", manifest)
    return manifest

