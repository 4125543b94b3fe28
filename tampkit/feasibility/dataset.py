"""Feasibility datasets on disk: a manifest, shards of compact scene rows and labels, checks and summaries.

A dataset is a folder:

    manifest.json            what the dataset is (keys below); written last, so its presence means complete
    generation.json          the settings every generation job of this dataset agrees on (written first)
    shards/shard-00000.npz   numpy archives (no pickle), byte-identical for the same settings and seed
    shards/shard-00000.json  the shard's summary (its checksum, label counts), for assembling the manifest

A shard holds, per scene i (arrays of its `size` rows):
    index    int64 (n,)           the scene's index in the dataset
    seed     int64 (n,)           the motion checker's run seed for this scene (`tampkit check ... seed=S`
                                  reproduces its labels)
    boxes    float32 (n, 14, 7)   one row per body: x y z hx hy hz yaw (metres, radians; world frame)
    roles    int8 (n, 14)         0 empty, 1 static (the robot's mount, a table under a shelf, a board
                                  overhead), 2 support, 3 target, 4 neighbour (format version 1: 6 rows)
    feasible uint8 (n, 5)         the labels, directions +x -x +y -y +z
    failure  uint8 (n, 5)         why not (labels.FAILURES: 0 feasible, 1 reach, 2 ik, 3 collision,
                                  4 approach, 5 path, 6 other, 7 occupied)
    hits     uint8 (n, 5)         what IK answers collided with (labels.HIT_BITS: 1 support, 2 neighbour,
                                  4 target, 8 robot, 16 static)
Images are not stored: they are rendered from the rows when needed (tampkit.feasibility.images), so
a scene costs 437 bytes in memory (format version 1: 205) and less on disk (compressed).

manifest.json keys: format, format_version, size, seed, shard_size, config (robot, sampler, motion:
the settings that produced it), directions, feasible_rate (one value per direction), feasible_any,
failures, hits, neighbours, shards (file, sha256, size, first), arrays, tampkit_version, generation.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from tampkit.errors import InputError
from tampkit.feasibility.labels import FAILURES, FAILURE_TEXT, HIT_BITS
from tampkit.feasibility.sampler import EMPTY, MAX_BODIES, NEIGHBOUR, ROLES, TARGET, RobotSetup
from tampkit.io import read_json, write_atomic
from tampkit.world.scene import DIRECTIONS

FORMAT = "tampkit-feasibility-dataset"
FORMAT_VERSION = 2
# bodies per scene row in each format version (version 1: at most three neighbours); older shards are
# read and padded with empty rows, so datasets of every version train and evaluate alike
BODIES = {1: 6, 2: MAX_BODIES}
# name: (dtype, shape after the scene axis)
ARRAYS: dict[str, tuple[str, tuple[int, ...]]] = {
    "index": ("int64", ()), "seed": ("int64", ()), "boxes": ("float32", (MAX_BODIES, 7)),
    "roles": ("int8", (MAX_BODIES,)), "feasible": ("uint8", (len(DIRECTIONS),)),
    "failure": ("uint8", (len(DIRECTIONS),)), "hits": ("uint8", (len(DIRECTIONS),)),
}
ARRAY_TEXT = {
    "index": "the scene's index in the dataset", "seed": "the motion checker's run seed of the scene",
    "boxes": "x y z hx hy hz yaw per body (m, rad)", "roles": "body roles: " + ", ".join(
        f"{i} {r}" for i, r in enumerate(ROLES)),
    "feasible": "labels per direction " + " ".join(DIRECTIONS),
    "failure": "why not: " + ", ".join(f"{i} {f}" for i, f in enumerate(FAILURES)),
    "hits": "collided with: " + ", ".join(f"{b} {n}" for n, b in HIT_BITS.items()),
}
PAPER_FEASIBLE = {"+x": 0.175, "-x": 0.166, "+y": 0.172, "-y": 0.177, "+z": 0.382}   # the paper's 240,000 scenes
SHARDS = "shards"


def shard_name(index: int) -> str:
    """The file name of shard `index` inside the dataset folder."""
    return f"{SHARDS}/shard-{index:05d}.npz"


# ---------------------------------------------------------------------------------------------
# Shards


def shard_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """A .npz archive of arrays, the same bytes for the same arrays (fixed entry order and dates)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in ARRAYS:
            data = io.BytesIO()
            np.lib.format.write_array(data, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            zf.writestr(info, data.getvalue(), compresslevel=6)
    return buf.getvalue()


def sha256(data: bytes) -> str:
    """Hex SHA-256 of data."""
    return hashlib.sha256(data).hexdigest()


def read_shard(path: Path, expected: int | None = None, version: int = FORMAT_VERSION) -> dict[str, np.ndarray]:
    """A shard's arrays, each checked for its dtype and shape; InputError naming the file otherwise.

    A shard of an older format version (fewer body rows) comes back padded to MAX_BODIES rows.
    """
    src = str(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            missing = [n for n in ARRAYS if n not in names]
            if missing:
                raise InputError(f"shard has no array {missing[0]!r}", source=src)
            arrays = {n: z[n] for n in ARRAYS}
    except InputError:
        raise
    except FileNotFoundError:
        raise InputError("shard file not found", source=src) from None
    except Exception as exc:    # a damaged zip or npy header: numpy and zipfile raise many kinds
        raise InputError(f"unreadable shard ({type(exc).__name__}: {exc})", source=src) from None
    n = len(arrays["index"])
    bodies = BODIES[version]
    for name, (dtype, shape) in ARRAYS.items():
        a = arrays[name]
        if name in ("boxes", "roles"):
            shape = (bodies, *shape[1:])
        if str(a.dtype) != dtype or a.shape != (n, *shape):
            raise InputError(f"array {name!r} is {a.dtype} {a.shape}, expected {dtype} {(n, *shape)}", source=src)
    if expected is not None and n != expected:
        raise InputError(f"shard holds {n} scenes, the manifest says {expected}", source=src)
    if bodies < MAX_BODIES:
        pad = MAX_BODIES - bodies
        arrays["boxes"] = np.concatenate([arrays["boxes"], np.zeros((n, pad, 7), np.float32)], axis=1)
        arrays["roles"] = np.concatenate([arrays["roles"], np.zeros((n, pad), np.int8)], axis=1)
    return arrays


def check_shard(arrays: dict[str, np.ndarray], first: int, src: str) -> None:
    """The values a generator writes: indices first.., one target per scene, labels matching failures."""
    n = len(arrays["index"])
    if not np.array_equal(arrays["index"], np.arange(first, first + n)):
        raise InputError(f"scene indices are not {first}..{first + n - 1}", source=src)
    roles = arrays["roles"]
    if roles.min(initial=0) < EMPTY or roles.max(initial=0) > NEIGHBOUR:
        raise InputError("unknown body role codes", source=src)
    bad = np.flatnonzero((roles == TARGET).sum(axis=1) != 1)
    if len(bad):
        raise InputError(f"scene {first + int(bad[0])} has no single target", source=src)
    feasible, failure = arrays["feasible"], arrays["failure"]
    if feasible.max(initial=0) > 1 or failure.max(initial=0) >= len(FAILURES):
        raise InputError("labels or failure codes out of range", source=src)
    clash = np.argwhere((feasible == 1) != (failure == 0))
    if len(clash):
        i, d = clash[0]
        raise InputError(f"scene {first + int(i)} direction {DIRECTIONS[d]}: label and failure code disagree",
                         source=src)
    boxes = arrays["boxes"]
    if not np.isfinite(boxes).all():
        raise InputError("non-finite numbers in boxes", source=src)
    used = roles != EMPTY
    if (boxes[..., 3:6][used] <= 0).any():
        raise InputError("a body with a non-positive size", source=src)


def shard_summary(arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """Label counts of a shard (what the manifest adds up)."""
    feasible, failure, hits = arrays["feasible"], arrays["failure"], arrays["hits"]
    neighbours = (arrays["roles"] == NEIGHBOUR).sum(axis=1)
    return {
        "size": int(len(feasible)),
        "feasible": {d: int(feasible[:, k].sum()) for k, d in enumerate(DIRECTIONS)},
        "feasible_any": int(feasible.any(axis=1).sum()),
        "failures": {d: {f: int((failure[:, k] == c).sum()) for c, f in enumerate(FAILURES)}
                     for k, d in enumerate(DIRECTIONS)},
        "hits": {name: int(((hits & bit) != 0).sum()) for name, bit in HIT_BITS.items()},
        "neighbours": {str(c): int((neighbours == c).sum()) for c in range(MAX_BODIES)},
    }


def merge_summaries(summaries: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The sum of shard summaries."""
    total: dict[str, Any] = {"size": 0, "feasible": {d: 0 for d in DIRECTIONS}, "feasible_any": 0,
                             "failures": {d: {f: 0 for f in FAILURES} for d in DIRECTIONS},
                             "hits": {n: 0 for n in HIT_BITS}, "neighbours": {}}
    for s in summaries:
        total["size"] += s["size"]
        total["feasible_any"] += s["feasible_any"]
        for d in DIRECTIONS:
            total["feasible"][d] += s["feasible"][d]
            for f in FAILURES:
                total["failures"][d][f] += s["failures"][d][f]
        for n in HIT_BITS:
            total["hits"][n] += s["hits"][n]
        for c, v in s["neighbours"].items():
            total["neighbours"][c] = total["neighbours"].get(c, 0) + v
    total["neighbours"] = {c: v for c, v in sorted(total["neighbours"].items()) if v}
    return total


# ---------------------------------------------------------------------------------------------
# The manifest


def read_manifest(path: str | Path) -> dict[str, Any]:
    """The manifest of a dataset folder, its keys checked; InputError naming the file and key otherwise."""
    folder = Path(path)
    if not folder.is_dir():
        raise InputError("dataset folder not found", source=str(folder))
    mpath = folder / "manifest.json"
    if not mpath.is_file():
        hint = " (generation.json is there: the generation has not finished; run it again to resume)" \
            if (folder / "generation.json").is_file() else ""
        raise InputError("no manifest.json: not a (complete) tampkit dataset" + hint, source=str(folder))
    m = read_json(mpath, "manifest")
    src = str(mpath)
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise InputError(f"format: expected {FORMAT!r}", source=src)
    if m.get("format_version") not in BODIES or isinstance(m.get("format_version"), bool):
        raise InputError(f"format_version: expected one of {', '.join(map(str, BODIES))} (this tampkit reads "
                         f"those), got {m.get('format_version')!r}", source=src)
    for key, kind in (("size", int), ("seed", int), ("config", dict), ("feasible_rate", dict),
                      ("shards", list), ("tampkit_version", str)):
        if not isinstance(m.get(key), kind) or isinstance(m.get(key), bool):
            raise InputError(f"{key}: missing or not a {kind.__name__}", source=src)
    if set(m["feasible_rate"]) != set(DIRECTIONS):
        raise InputError(f"feasible_rate: expected one value per direction {', '.join(DIRECTIONS)}", source=src)
    first = 0
    for i, sh in enumerate(m["shards"]):
        key = f"shards[{i}]"
        if not isinstance(sh, dict) or not {"file", "sha256", "size", "first"} <= set(sh):
            raise InputError(f"{key}: expected file, sha256, size and first", source=src)
        f = str(sh["file"])
        if Path(f).is_absolute() or ".." in Path(f).parts:
            raise InputError(f"{key}.file: must be a path inside the dataset folder, got {f!r}", source=src)
        if sh["first"] != first or not isinstance(sh["size"], int) or sh["size"] < 0:
            raise InputError(f"{key}: shards must cover the scenes in order (expected first={first})", source=src)
        first += sh["size"]
    if first != m["size"]:
        raise InputError(f"size: {m['size']}, but the shards hold {first} scenes", source=src)
    return m


def robot_setup_of(manifest: dict[str, Any], source: str = "manifest.json") -> RobotSetup:
    """The RobotSetup a dataset was generated for."""
    from tampkit.feasibility.sampler import robot_setup

    robot = manifest.get("config", {}).get("robot")
    if not isinstance(robot, dict):
        raise InputError("config.robot: missing", source=source)
    return robot_setup(robot, key=f"{source}: config.robot")


def load_shard(folder: Path, entry: dict[str, Any], check: bool = True, version: int = FORMAT_VERSION
               ) -> dict[str, np.ndarray]:
    """The arrays of the manifest's shard entry; with check, its checksum and contents are verified first."""
    p = folder / entry["file"]
    if check:
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(f"cannot read the shard ({exc.strerror or exc})", source=str(p)) from None
        if sha256(data) != entry["sha256"]:
            raise InputError(f"checksum mismatch (the manifest's sha256 {entry['sha256'][:12]}..., the file's "
                             f"{sha256(data)[:12]}...): the shard is damaged or was replaced", source=str(p))
    arrays = read_shard(p, entry["size"], version)
    if check:
        check_shard(arrays, entry["first"], str(p))
    return arrays


def verify(path: str | Path) -> list[str]:
    """Every problem of a dataset folder (manifest, each shard's checksum and contents, totals); [] if none."""
    folder = Path(path)
    try:
        m = read_manifest(folder)
    except InputError as exc:
        return [str(exc)]
    problems = []
    summaries = []
    for sh in m["shards"]:
        try:
            summaries.append(shard_summary(load_shard(folder, sh, version=m["format_version"])))
        except InputError as exc:
            problems.append(str(exc))
    if not problems:
        total = merge_summaries(summaries)
        for d in DIRECTIONS:
            rate = total["feasible"][d] / max(total["size"], 1)
            if abs(rate - float(m["feasible_rate"][d])) > 1e-9:
                problems.append(f"{folder / 'manifest.json'}: feasible_rate.{d} is {m['feasible_rate'][d]}, "
                                f"the shards give {rate}")
    return problems


def manifest_for(plan: dict[str, Any], shards: list[dict[str, Any]], summaries: list[dict[str, Any]],
                 generation: dict[str, Any]) -> dict[str, Any]:
    """The manifest of a finished generation (plan as generation.json holds it)."""
    from tampkit import __version__

    total = merge_summaries(summaries)
    n = max(total["size"], 1)
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "size": total["size"], "seed": plan["seed"], "shard_size": plan["shard_size"],
        "config": plan["config"],
        "directions": list(DIRECTIONS),
        "feasible_rate": {d: total["feasible"][d] / n for d in DIRECTIONS},
        "feasible_any": total["feasible_any"] / n,
        "failures": {"codes": list(FAILURES), "counts": total["failures"]},
        "hits": {"bits": dict(HIT_BITS), "counts": total["hits"]},
        "neighbours": total["neighbours"],
        "shards": shards,
        "arrays": {name: f"{dtype} (n{''.join(f', {s}' for s in shape)}): {ARRAY_TEXT[name]}"
                   for name, (dtype, shape) in ARRAYS.items()},
        "tampkit_version": __version__,
        "generation": generation,
    }


def write_shard(folder: Path, index: int, arrays: dict[str, np.ndarray], extra: dict[str, Any]) -> dict[str, Any]:
    """Write shard `index` and its summary atomically; returns the summary (with file and sha256)."""
    data = shard_bytes(arrays)
    summary = {"file": shard_name(index), "sha256": sha256(data), "first": int(arrays["index"][0]),
               **shard_summary(arrays), **extra}
    write_atomic(folder / shard_name(index), data)
    write_atomic(folder / shard_name(index).replace(".npz", ".json"), json.dumps(summary, indent=1) + "\n")
    return summary


# ---------------------------------------------------------------------------------------------
# Reading a dataset for training and evaluation


@dataclass
class FeasibilityDataset:
    """A dataset in memory: its manifest and the concatenated shard arrays (437 bytes a scene)."""

    path: Path
    manifest: dict[str, Any]
    arrays: dict[str, np.ndarray]

    @staticmethod
    def open(path: str | Path, check: bool = True) -> "FeasibilityDataset":
        """Load a dataset folder; with check, every shard's checksum and contents are verified first."""
        folder = Path(path)
        m = read_manifest(folder)
        parts = [load_shard(folder, sh, check, m["format_version"]) for sh in m["shards"]]
        if not parts:
            raise InputError("the dataset holds no scenes", source=str(folder))
        joined = {n: np.concatenate([a[n] for a in parts]) for n in ARRAYS}
        return FeasibilityDataset(folder, m, joined)

    def __len__(self) -> int:
        return len(self.arrays["index"])

    @property
    def setup(self) -> RobotSetup:
        """The robot set-up of its scenes."""
        return robot_setup_of(self.manifest, str(self.path / "manifest.json"))

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays in memory."""
        return int(sum(a.nbytes for a in self.arrays.values()))

    def checksum(self) -> str:
        """SHA-256 of manifest.json (what a model card records about its data)."""
        return sha256((self.path / "manifest.json").read_bytes())

    def scene(self, i: int):
        """Scene i as a tampkit Scene."""
        from tampkit.feasibility.sampler import scene_from_arrays

        return scene_from_arrays(self.arrays["boxes"][i], self.arrays["roles"][i], self.setup)


# ---------------------------------------------------------------------------------------------
# Summaries for people


def info_text(path: str | Path) -> str:
    """`tampkit dataset info`: size, feasible rate per direction beside the paper's, failure reasons."""
    m = read_manifest(path)
    n = m["size"]
    lines = [f"dataset {path}: {n} scenes, seed {m['seed']}, {len(m['shards'])} shards, "
             f"tampkit {m['tampkit_version']}"]
    gen = m.get("generation", {})
    if gen.get("seconds"):
        lines.append(f"generated in {gen['seconds']:.0f} s of worker time ({gen.get('scenes_per_worker_second', 0):.1f} "
                     f"scenes per worker-second), {gen.get('rejected', 0)} start-colliding scenes resampled")
    labels = sum(m["feasible_rate"].values()) / len(DIRECTIONS)
    lines.append(f"feasible labels: {100 * labels:.1f} % (paper: 21.4 %); scenes feasible in at least one "
                 f"direction: {100 * m.get('feasible_any', 0):.1f} %")
    lines.append("")
    counts = m.get("failures", {}).get("counts", {})
    head = f"{'direction':9s} {'feasible':>9s} {'paper':>7s}  " + "  ".join(f"{f:>9s}" for f in FAILURES[1:])
    lines += [head, "-" * len(head)]
    for d in DIRECTIONS:
        c = counts.get(d, {})
        cells = "  ".join(f"{100 * c.get(f, 0) / max(n, 1):8.1f}%" for f in FAILURES[1:])
        lines.append(f"{d:9s} {100 * m['feasible_rate'][d]:8.1f}% {100 * PAPER_FEASIBLE[d]:6.1f}%  {cells}")
    lines.append("")
    lines.append("failure kinds: " + "; ".join(f"{f}: {FAILURE_TEXT[f]}" for f in FAILURES[1:]))
    hits = m.get("hits", {}).get("counts", {})
    if hits:
        total = 5 * max(n, 1)
        lines.append("failed labels whose IK answers hit: " + ", ".join(
            f"{name} {100 * v / total:.1f} %" for name, v in hits.items()) + " (of all labels)")
    nb = m.get("neighbours", {})
    if nb:
        lines.append("scenes by number of neighbours: " + ", ".join(f"{k}: {v}" for k, v in nb.items()))
    return "\n".join(lines)
