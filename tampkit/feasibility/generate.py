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
A killed run resumes where it stopped: shards whose file matches its summary's checksum, that were
made from the same settings (each records their checksum) and hold the scenes of this dataset's
seed, are kept; any other is made again.

Ctrl-C or SIGTERM stops a job at once: the parent kills its workers (which ignore both signals, so
that the parent alone decides) and keeps the shards already written. Workers die with the parent even
when it is SIGKILLed (PR_SET_PDEATHSIG). The sizes are bounded before anything is written.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from tampkit.core.errors import InputError
from tampkit.feasibility import dataset as ds
from tampkit.feasibility.labels import Labeller
from tampkit.feasibility.sampler import check_sampler, robot_setup, sample_scene, scene_arrays
from tampkit.io import read_json, write_json

MAX_RESAMPLES = 1000     # start-colliding scenes resampled per scene before giving up
MAX_WORKERS = 1024       # local worker processes (each loads the robot into its own pybullet world)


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
    def settings_sha256(self) -> str:
        """What every shard records it was made from (the checksum of seed and config)."""
        plan = json.loads(json.dumps(self.to_json()))
        return ds.settings_sha256(plan["seed"], plan["config"])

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
    from dataclasses import asdict

    from tampkit.feasibility.motion import _validate

    for key in ("size", "seed", "shard_size", "workers", "part", "parts"):
        v = dataset[key]
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputError(f"expected a whole number, got {v!r}", source=f"dataset.{key}")
    check_size(dataset["size"], dataset["shard_size"])
    if not 0 <= dataset["seed"] < 2 ** 63:
        raise InputError(f"expected a seed from 0 to 2**63 - 1, got {dataset['seed']}", source="dataset.seed")
    if dataset["parts"] < 1 or not 0 <= dataset["part"] < dataset["parts"]:
        raise InputError(f"expected 0 <= part < parts, got part={dataset['part']} parts={dataset['parts']}",
                         source="dataset.part")
    if not 0 <= dataset["workers"] <= MAX_WORKERS:
        raise InputError(f"expected 0 (one per core) to {MAX_WORKERS}, got {dataset['workers']}",
                         source="dataset.workers")
    if dataset["parts"] > ds.MAX_SHARDS:
        raise InputError(f"expected at most {ds.MAX_SHARDS} parts (one per shard at most), got {dataset['parts']}",
                         source="dataset.parts")
    sampler = check_sampler(dict(dataset["sampler"]))
    robot = dict(dataset["robot"])
    robot_setup(robot)
    settings = asdict(_validate(dict(motion or {})))
    settings["culprit_analysis"] = False          # never changes a verdict (see labels.py)
    return GenerationPlan(int(dataset["size"]), int(dataset["seed"]), int(dataset["shard_size"]), robot,
                          {k: list(v) if isinstance(v, tuple) else v for k, v in sampler.items()}, settings)


def _bytes_text(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} bytes"


def check_size(size: int, shard_size: int) -> None:
    """Refuse a dataset size or shard size beyond the bounds (InputError naming the key, with the bound and why)."""
    per_scene = ds.row_bytes(ds.ARRAYS)
    if size < 1:
        raise InputError(f"expected at least 1 scene, got {size}", source="dataset.size")
    if size > ds.MAX_SCENES:
        raise InputError(f"{size:,} scenes is more than the maximum {ds.MAX_SCENES:,}: training holds every scene in "
                         f"memory ({per_scene} bytes each), so this many would need {_bytes_text(size * per_scene)} "
                         f"of memory, and up to as much disk; the maximum needs {_bytes_text(ds.MAX_SCENES * per_scene)}",
                         source="dataset.size")
    if shard_size < 1:
        raise InputError(f"expected at least 1, got {shard_size}", source="dataset.shard_size")
    if shard_size > ds.MAX_SHARD_SIZE:
        raise InputError(f"{shard_size:,} scenes per shard is more than the maximum {ds.MAX_SHARD_SIZE:,} (a worker "
                         f"holds a shard in memory, {per_scene} bytes a scene)", source="dataset.shard_size")
    shards = (size + shard_size - 1) // shard_size
    if shards > ds.MAX_SHARDS:
        raise InputError(f"{size:,} scenes in shards of {shard_size:,} make {shards:,} shards, more than the maximum "
                         f"{ds.MAX_SHARDS:,} (each is two files); raise dataset.shard_size to at least "
                         f"{(size + ds.MAX_SHARDS - 1) // ds.MAX_SHARDS:,}", source="dataset.shard_size")


scene_seed = ds.scene_seed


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
PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """Have the kernel kill this worker when its parent dies (Linux), so a SIGKILLed command leaves no workers."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):      # not Linux: the parent's own cleanup has to do
        pass
    if os.getppid() != parent:            # the parent died before prctl took effect
        os._exit(1)


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _init_worker(plan: GenerationPlan, queue, parent: int) -> None:
    # Ctrl-C (and a scheduler's SIGTERM) reach the whole process group: the parent alone decides, and
    # stops the workers. They were started with these signals blocked, so one that came while this
    # process was starting is dropped here, not raised as a traceback
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    _die_with_parent(parent)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER["maker"] = ShardMaker(plan)
    _WORKER["queue"] = queue


def _worker_shard(folder: str, index: int) -> dict:
    maker: ShardMaker = _WORKER["maker"]
    queue = _WORKER["queue"]
    arrays, extra = maker.make(index, (lambda n: queue.put(n)) if queue is not None else None)
    return ds.write_shard(Path(folder), index, arrays, extra, maker.plan.settings_sha256)


# ---------------------------------------------------------------------------------------------
# A job: some or all shards, then the manifest when every shard is there


def available_cores() -> int:
    """The cores this process may use (a cluster allocation, not the whole node)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def existing_summary(folder: Path, index: int, plan: GenerationPlan | None = None,
                     note: Callable[[str], None] | None = None) -> dict | None:
    """The summary of shard index if its file is present and matches the summary's checksum; with plan,
    only if the shard was also made from the plan's settings and holds its scenes (else note says why)."""
    spath = folder / ds.shard_name(index).replace(".npz", ".json")
    dpath = folder / ds.shard_name(index)
    if not (spath.is_file() and dpath.is_file()):
        return None
    try:
        summary = json.loads(spath.read_text())
        data = dpath.read_bytes()
        if not isinstance(summary, dict) or summary.get("sha256") != ds.sha256(data):
            return None
    except (OSError, ValueError, UnicodeDecodeError, RecursionError):
        return None
    if plan is None:
        return summary
    first, count = plan.shard_range(index)
    try:
        made = ds.shard_settings(data)
        legacy = made is None and summary.get("settings_sha256") is None     # made before shards recorded it
        if not legacy and (made != plan.settings_sha256 or summary.get("settings_sha256") != made):
            raise InputError("made from other settings", source=str(dpath))
        arrays = ds.read_shard(dpath, count)
        ds.check_shard(arrays, first, str(dpath), plan.seed)
        if summary != {**summary, **ds.shard_summary(arrays), "first": first, "file": ds.shard_name(index)}:
            raise InputError("its summary does not match its contents", source=str(dpath))
    except InputError as exc:
        if note is not None:
            note(f"{exc}: not kept, made again")
        return None
    if legacy:     # its scenes are this plan's (the folder's generation.json and the seeds say so): keep them
        extra = {k: summary[k] for k in ("rejected", "wall_clock_limited", "seconds") if k in summary}
        summary = ds.write_shard(folder, index, arrays, extra, plan.settings_sha256)
    return summary


def claim(folder: Path, plan: GenerationPlan, write: bool = True) -> bool:
    """Record the plan in generation.json, or refuse a folder made with other settings; True if this call
    wrote it (write=False: only the check)."""
    gpath = folder / "generation.json"
    want = plan.to_json()
    if gpath.is_file():
        have = read_json(gpath, "generation record")
        diff = _differences(have, json.loads(json.dumps(want)))
        if diff:
            raise InputError("this folder holds a dataset made with other settings (differing: "
                             f"{', '.join(diff[:6])}); choose another dataset.path", source=str(gpath))
        return False
    if folder.exists() and not folder.is_dir():
        raise InputError("is a file, not a folder; choose another dataset.path", source=str(folder))
    if folder.exists() and any(p.name not in (".", "..") for p in folder.iterdir()):
        if not (folder / ds.SHARDS).is_dir():
            raise InputError("the folder exists and is not a dataset; choose another dataset.path",
                             source=str(folder))
    if not write:
        return False
    write_json(gpath, want)
    return True


def release(folder: Path, made_folder: bool) -> None:
    """Undo a claim that no shard came of: generation.json (and the folders, if this job made them) go."""
    shards = folder / ds.SHARDS
    if shards.is_dir() and any(shards.glob("shard-*.npz")):
        return
    (folder / "generation.json").unlink(missing_ok=True)
    for d in ([shards, folder] if made_folder else [shards]):
        try:
            d.rmdir()
        except OSError:
            pass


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
             progress: Callable[[int, int], None] | None = None,
             note: Callable[[str], None] | None = None) -> dict | None:
    """Make this job's missing shards, then the manifest if every shard exists; returns it (or None).

    progress(done, total) is called as scenes are labelled (done counts the scenes already on disk);
    note(text) gets what a resume did not keep. An interrupt (KeyboardInterrupt) stops the workers at
    once; the shards already written stay. A claim that no shard came of is released on any failure.
    """
    folder = Path(folder)
    made_folder = not folder.exists()
    claimed = claim(folder, plan)
    try:
        return _generate(plan, folder, workers, part, parts, progress, note)
    except BaseException:
        if claimed:
            release(folder, made_folder)
        raise


def _generate(plan: GenerationPlan, folder: Path, workers: int, part: int, parts: int,
              progress: Callable[[int, int], None] | None, note: Callable[[str], None] | None) -> dict | None:
    from tampkit import interrupts

    (folder / ds.SHARDS).mkdir(parents=True, exist_ok=True)
    mine = range(part, plan.shard_count, parts)
    summaries: dict[int, dict] = {}
    todo = []
    for i in mine:
        s = existing_summary(folder, i, plan, note)
        if s is None:
            todo.append(i)
            _remove_temporaries(folder, i)       # a run killed while writing shard i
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
                    if interrupts.requested():
                        raise KeyboardInterrupt
                    if progress is not None:
                        progress(done, total)
                arrays, extra = maker.make(i, tick)
                summaries[i] = ds.write_shard(folder, i, arrays, extra, plan.settings_sha256)
        finally:
            maker.close()
    elif todo:
        done = _run_pool(plan, folder, todo, workers, summaries, done, total, progress)
    return finish(plan, folder)


def _run_pool(plan: GenerationPlan, folder: Path, todo: list[int], workers: int, summaries: dict[int, dict],
              done: int, total: int, progress: Callable[[int, int], None] | None) -> int:
    """Make shards todo in a pool of worker processes (into summaries); returns the scenes done."""
    from tampkit import interrupts

    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(plan, queue, os.getpid()))
    interrupted = False
    manager = None
    try:
        # the workers inherit the blocked mask, so no signal can reach them before they ignore it
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            futures = {pool.submit(_worker_shard, str(folder), i): i for i in todo}
            manager = getattr(pool, "_executor_manager_thread", None)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        pending = set(futures)
        while pending:
            if interrupts.requested():      # one swallowed where Python ignores exceptions
                raise KeyboardInterrupt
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
        pool.shutdown(wait=True)
    except KeyboardInterrupt:
        # re-raised below, after the cleanup: its traceback (whose frames hold the queues) goes now
        interrupted = True
    except BaseException:
        _stop_pool(pool)
        _remove_unfinished(folder, todo, summaries)
        raise
    if interrupted:
        _stop_pool(pool)
        _remove_unfinished(folder, todo, summaries)
    queue.close()
    queue.join_thread()
    del pool, queue
    if manager is not None and not manager.is_alive():     # else its queues outlive the tracker: leave it be
        del manager
        _stop_resource_tracker()
    if interrupted:
        raise KeyboardInterrupt
    if progress is not None:
        progress(done, total)
    return done


def _remove_unfinished(folder: Path, todo: list[int], summaries: dict[int, dict]) -> None:
    for i in todo:
        if i not in summaries and not (folder / ds.shard_name(i)).is_file():
            _remove_temporaries(folder, i)


def _remove_temporaries(folder: Path, index: int) -> None:
    for stale in (folder / ds.SHARDS).glob(f".shard-{index:05d}.*.tmp"):
        stale.unlink(missing_ok=True)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: queued shards are cancelled, running ones killed (their shards are not written)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)       # shutdown forgets it
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.kill()                  # they ignore SIGTERM (see _init_worker); a shard is written whole or not
    for p in procs:
        p.join(2.0)
    if manager is not None:
        manager.join(2.0)             # it lets go of the pool's queues once it sees the workers gone


def _stop_resource_tracker() -> None:
    """End multiprocessing's resource tracker once the pool's semaphores are gone, so that no process of
    this command outlives it (the tracker would otherwise end only after this process has)."""
    import gc
    from multiprocessing import resource_tracker

    gc.collect()                      # the pool's queues: their semaphores unregister now, not at exit
    tracker = resource_tracker._resource_tracker
    try:
        tracker._stop()
    except Exception:                 # noqa: BLE001 - a tracker already gone, or another Python's internals
        pass


def finish(plan: GenerationPlan, folder: Path) -> dict | None:
    """Write manifest.json once every shard is present (from the shard summaries); None while some are missing."""
    summaries = []
    for i in range(plan.shard_count):
        s = existing_summary(folder, i, plan)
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

