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
    boxes    float32 (n, 18, 7)   one row per body: x y z hx hy hz yaw (metres, radians; world frame)
    roles    int8 (n, 18)         0 empty, 1 static (the robot's mount, a table under a shelf, a board
                                  overhead, its posts, walls), 2 support, 3 target, 4 neighbour
                                  (datasets of earlier samplers: 6 or 14 rows, read and padded with
                                  empty rows)
    feasible uint8 (n, 5)         the labels, directions +x -x +y -y +z
    failure  uint8 (n, 5)         why not (labels.FAILURES: 0 feasible, 1 reach, 2 ik, 3 collision,
                                  4 approach, 5 path, 6 other, 7 occupied)
    hits     uint8 (n, 5)         what IK answers collided with (labels.HIT_BITS: 1 support, 2 neighbour,
                                  4 target, 8 robot, 16 static)
Images are not stored: they are rendered from the rows when needed (tampkit.feasibility.images), so
a scene costs 553 bytes in memory and less on disk (compressed).

manifest.json keys: format, format_version, size, seed, shard_size, config (robot, sampler, motion:
the settings that produced it), settings_sha256 (of seed and config), shapes (each array's dtype and
shape after the scene axis), directions, feasible_rate (one value per direction), feasible_any,
failures, hits, neighbours, shards (file, sha256, size, first), arrays, tampkit_version, generation.

A dataset is checked before it is trusted (`verify`, and every load for training or evaluation):
the manifest's keys and types; seed and config against settings_sha256, which each shard also
records (its zip comment), so a shard of another dataset, or an edited manifest, is refused; every
scene's seed against its derivation from the manifest's seed; and each array's declared shape and
size against the manifest and the file's size before any array is read, so a small file cannot
make a reader allocate gigabytes.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from tampkit.core.errors import InputError
from tampkit.feasibility.labels import FAILURES, FAILURE_TEXT, HIT_BITS
from tampkit.feasibility.sampler import EMPTY, MAX_BODIES, NEIGHBOUR, ROLES, TARGET, RobotSetup
from tampkit.io import read_json, write_atomic
from tampkit.world.scene import DIRECTIONS

FORMAT = "tampkit-feasibility-dataset"
FORMAT_VERSION = 2          # 2: settings_sha256 and shapes (version 1 datasets are still read)
READ_VERSIONS = (1, 2)
V1_BODIES = 6               # body rows of version 1 (at most three neighbours)
# Bounds a dataset's numbers must respect. Training holds every scene in memory (about 440 bytes
# a scene with images rendered on demand) and a shard is made in one worker's memory.
MAX_SCENES = 100_000_000
MAX_SHARD_SIZE = 1_000_000
MAX_SHARDS = 100_000            # each shard is two files
SHARD_COMMENT = b"tampkit-shard settings_sha256="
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


Shapes = dict[str, tuple[str, tuple[int, ...]]]
BODY_AXIS = ("boxes", "roles")       # arrays whose first axis after the scene axis is the body


def settings_sha256(seed: int, config: Any) -> str:
    """SHA-256 of what decides every scene and label: the dataset's seed and its config block."""
    text = json.dumps({"seed": seed, "config": config}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return sha256(text.encode())


def scene_seed(seed: int, index: int) -> int:
    """The 63-bit seed of scene index of a dataset with seed (its sampler and its motion checker use it)."""
    state = np.random.SeedSequence([int(seed), int(index)]).generate_state(2, np.uint32)
    return int((int(state[0]) << 32 | int(state[1])) >> 1)


def row_bytes(shapes: Shapes) -> int:
    """Bytes of one scene's rows in all arrays."""
    return int(sum(np.dtype(dt).itemsize * int(np.prod(shape, dtype=np.int64)) for dt, shape in shapes.values()))


def max_shard_file_bytes(n: int, shapes: Shapes) -> int:
    """An upper bound on the size of a shard file of n scenes (stored data, npy and zip headers, comment)."""
    raw = n * row_bytes(shapes)
    # deflate adds at most 5 bytes per 16 kB block to incompressible data; headers are small
    return raw + raw // 1000 + 4096 * (len(shapes) + 1)


def shard_bytes(arrays: dict[str, np.ndarray], settings: str | None = None) -> bytes:
    """A .npz archive of arrays, the same bytes for the same arrays (fixed entry order and dates).

    settings (a settings_sha256) is recorded as the archive's comment: what the shard was made from.
    """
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
        if settings is not None:
            zf.comment = SHARD_COMMENT + settings.encode()
    return buf.getvalue()


def sha256(data: bytes) -> str:
    """Hex SHA-256 of data."""
    return hashlib.sha256(data).hexdigest()


def _read_member(zf: zipfile.ZipFile, name: str, dtype: str, shape: tuple[int, ...], src: str) -> np.ndarray:
    """One array, its npy header checked against dtype and shape before its data is read."""
    try:
        info = zf.getinfo(f"{name}.npy")
    except KeyError:
        raise InputError(f"shard has no array {name!r}", source=src) from None
    nbytes = np.dtype(dtype).itemsize * int(np.prod(shape, dtype=np.int64))
    if info.file_size > nbytes + 4096:
        raise InputError(f"array {name!r} declares {info.file_size} bytes; {shape} {dtype} needs {nbytes}: "
                         "not read", source=src)
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            got_shape, fortran, got_dtype = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            got_shape, fortran, got_dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise InputError(f"array {name!r}: npy format version {version} is not read", source=src)
        if str(got_dtype) != dtype or tuple(got_shape) != tuple(shape) or fortran:
            raise InputError(f"array {name!r} is {got_dtype} {tuple(got_shape)}, expected {dtype} {tuple(shape)}",
                             source=src)
        data = f.read(nbytes + 1)
    if len(data) != nbytes:
        raise InputError(f"array {name!r} holds {len(data)} bytes, its header declares {nbytes}", source=src)
    return np.frombuffer(data, dtype=dtype).reshape(shape).copy()


def read_shard(path: Path, expected: int | None = None, shapes: Shapes | None = None) -> dict[str, np.ndarray]:
    """A shard's arrays, each checked for its dtype and shape; InputError naming the file otherwise.

    expected: the number of scenes the manifest gives the shard; shapes: the manifest's per-scene
    shapes (default: this version's). Every array header is checked before its data is read.
    """
    src = str(path)
    shapes = shapes or ARRAYS
    try:
        with zipfile.ZipFile(path) as zf:
            n = expected
            if n is None:           # the scene count of the index array's header, bounded
                with zf.open(zf.getinfo("index.npy")) as f:
                    version = np.lib.format.read_magic(f)
                    reader = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                              else np.lib.format.read_array_header_2_0)
                    got = reader(f)[0]
                if len(got) != 1 or not 0 <= got[0] <= MAX_SHARD_SIZE:
                    raise InputError(f"array 'index' has shape {got}", source=src)
                n = int(got[0])
            arrays = {name: _read_member(zf, name, dt, (n, *shape), src) for name, (dt, shape) in shapes.items()}
    except InputError:
        raise
    except FileNotFoundError:
        raise InputError("shard file not found", source=src) from None
    except Exception as exc:    # a damaged zip or npy header: numpy and zipfile raise many kinds
        raise InputError(f"unreadable shard ({type(exc).__name__}: {str(exc)[:80]})", source=src) from None
    return arrays


def shard_settings(data: bytes) -> str | None:
    """The settings_sha256 a shard's bytes record (None for a shard made before version 2)."""
    try:
        comment = zipfile.ZipFile(io.BytesIO(data)).comment
    except Exception:           # noqa: BLE001 - a damaged archive records nothing
        return None
    return comment[len(SHARD_COMMENT):].decode("ascii", "replace") if comment.startswith(SHARD_COMMENT) else None


def check_shard(arrays: dict[str, np.ndarray], first: int, src: str, seed: int | None = None) -> None:
    """The values a generator writes: indices first.., one target per scene, labels matching failures;
    with seed (the dataset's), every scene's seed derived from it."""
    n = len(arrays["index"])
    if not np.array_equal(arrays["index"], np.arange(first, first + n)):
        raise InputError(f"scene indices are not {first}..{first + n - 1}", source=src)
    if seed is not None:
        for k in range(n):
            if int(arrays["seed"][k]) != scene_seed(seed, first + k):
                raise InputError(f"scene {first + k}: its seed {int(arrays['seed'][k])} is not the one dataset "
                                 f"seed {seed} gives it: the shard belongs to another dataset", source=src)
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
        "neighbours": {str(c): int((neighbours == c).sum()) for c in range(arrays["roles"].shape[1])},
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


def _whole(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _brief(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def manifest_shapes(m: dict[str, Any], src: str = "manifest.json") -> Shapes:
    """The per-scene shapes of a manifest's arrays (version 1: this version's), checked."""
    declared = m.get("shapes")
    if declared is None and m.get("format_version") == 1:
        return {**ARRAYS, "boxes": ("float32", (V1_BODIES, 7)), "roles": ("int8", (V1_BODIES,))}
    if not isinstance(declared, dict) or set(declared) != set(ARRAYS):
        raise InputError(f"shapes: expected the arrays {', '.join(ARRAYS)}, got {_brief(declared)}", source=src)
    out: Shapes = {}
    for name, (dtype, shape) in ARRAYS.items():
        d = declared[name]
        ok = (isinstance(d, list) and len(d) == 2 and d[0] == dtype and isinstance(d[1], list)
              and len(d[1]) == len(shape) and all(_whole(x) for x in d[1]))
        if ok:
            got = tuple(d[1])
            # the body count may differ between versions of the sampler; every other size is fixed
            for axis, (g, want) in enumerate(zip(got, shape)):
                ok = ok and (1 <= g <= want if (name in BODY_AXIS and axis == 0) else g == want)
        if not ok:
            raise InputError(f"shapes.{name}: expected [{dtype!r}, {list(shape)}] (at most {shape[:1]} bodies), "
                             f"got {_brief(d)}", source=src)
        out[name] = (dtype, got)
    if out["boxes"][1][0] != out["roles"][1][0]:
        raise InputError("shapes: boxes and roles give different body counts", source=src)
    return out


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
    if mpath.stat().st_size > 64 * 1024 * 1024:
        raise InputError(f"{mpath.stat().st_size} bytes: far more than a manifest of {MAX_SHARDS} shards", source=str(mpath))
    m = read_json(mpath, "manifest")
    src = str(mpath)
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise InputError(f"format: expected {FORMAT!r}", source=src)
    if not _whole(m.get("format_version")) or m["format_version"] not in READ_VERSIONS:
        raise InputError(f"format_version: expected one of {list(READ_VERSIONS)}, got "
                         f"{_brief(m.get('format_version'))}", source=src)
    for key, kind in (("size", int), ("seed", int), ("shard_size", int), ("config", dict), ("feasible_rate", dict),
                      ("shards", list), ("tampkit_version", str)):
        if not isinstance(m.get(key), kind) or isinstance(m.get(key), bool):
            raise InputError(f"{key}: missing or not a {kind.__name__} (got {_brief(m.get(key))})", source=src)
    for key, low, high in (("size", 1, MAX_SCENES), ("seed", 0, 2 ** 63 - 1), ("shard_size", 1, MAX_SHARD_SIZE)):
        if not low <= m[key] <= high:
            raise InputError(f"{key}: expected {low} to {high}, got {m[key]}", source=src)
    for key in ("robot", "sampler", "motion"):
        if not isinstance(m["config"].get(key), dict):
            raise InputError(f"config.{key}: missing or not a mapping (got {_brief(m['config'].get(key))})", source=src)
    if m["format_version"] >= 2:
        want = m.get("settings_sha256")
        try:
            have = settings_sha256(m["seed"], m["config"])
        except (TypeError, ValueError):
            raise InputError("config: not plain JSON values", source=src) from None
        if not isinstance(want, str) or want != have:
            raise InputError(f"settings_sha256: {_brief(want)} is not the checksum of the manifest's seed and config "
                             f"({have[:12]}...): the manifest was edited after generation", source=src)
    manifest_shapes(m, src)
    if set(m["feasible_rate"]) != set(DIRECTIONS) or not all(
            _number(v) and 0 <= v <= 1 for v in m["feasible_rate"].values()):
        raise InputError(f"feasible_rate: expected one share from 0 to 1 per direction {', '.join(DIRECTIONS)}",
                         source=src)
    if "directions" in m and m["directions"] != list(DIRECTIONS):
        raise InputError(f"directions: expected {list(DIRECTIONS)}, got {_brief(m['directions'])}", source=src)
    if "feasible_any" in m and not (_number(m["feasible_any"]) and 0 <= m["feasible_any"] <= 1):
        raise InputError(f"feasible_any: expected a share from 0 to 1, got {_brief(m['feasible_any'])}", source=src)
    _check_counts(m, src)
    expected_shards = (m["size"] + m["shard_size"] - 1) // m["shard_size"]
    if expected_shards > MAX_SHARDS or len(m["shards"]) != expected_shards:
        raise InputError(f"shards: {len(m['shards'])} entries; {m['size']} scenes in shards of {m['shard_size']} "
                         f"make {expected_shards}", source=src)
    for i, sh in enumerate(m["shards"]):
        key = f"shards[{i}]"
        if not isinstance(sh, dict) or not {"file", "sha256", "size", "first"} <= set(sh):
            raise InputError(f"{key}: expected file, sha256, size and first", source=src)
        f = sh["file"]
        if not isinstance(f, str) or Path(f).is_absolute() or ".." in Path(f).parts or not f.strip():
            raise InputError(f"{key}.file: must be a path inside the dataset folder, got {_brief(f)}", source=src)
        if not isinstance(sh["sha256"], str) or len(sh["sha256"]) != 64:
            raise InputError(f"{key}.sha256: expected 64 hex digits, got {_brief(sh['sha256'])}", source=src)
        first = i * m["shard_size"]
        size = min(m["shard_size"], m["size"] - first)
        for field_, want in (("first", first), ("size", size)):
            if not _whole(sh[field_]) or sh[field_] != want:
                raise InputError(f"{key}.{field_}: expected {want} (shards of {m['shard_size']} cover the "
                                 f"{m['size']} scenes in order), got {_brief(sh[field_])}", source=src)
    return m


def _check_counts(m: dict[str, Any], src: str) -> None:
    """The summary keys people read (failures, hits, neighbours, generation): types only."""
    failures = m.get("failures", {})
    counts = failures.get("counts", {}) if isinstance(failures, dict) else None
    if not isinstance(counts, dict) or not all(
            isinstance(c, dict) and all(_whole(v) for v in c.values()) for c in counts.values()):
        raise InputError("failures.counts: expected whole numbers per direction and kind", source=src)
    hits = m.get("hits", {})
    hcounts = hits.get("counts", {}) if isinstance(hits, dict) else None
    if not isinstance(hcounts, dict) or not all(_whole(v) for v in hcounts.values()):
        raise InputError("hits.counts: expected whole numbers", source=src)
    nb = m.get("neighbours", {})
    if not isinstance(nb, dict) or not all(_whole(v) for v in nb.values()):
        raise InputError("neighbours: expected whole numbers", source=src)
    gen = m.get("generation", {})
    if not isinstance(gen, dict) or not all(v is None or _number(v) for v in gen.values()):
        raise InputError("generation: expected numbers", source=src)


def robot_setup_of(manifest: dict[str, Any], source: str = "manifest.json") -> RobotSetup:
    """The RobotSetup a dataset was generated for."""
    from tampkit.feasibility.sampler import robot_setup

    robot = manifest.get("config", {}).get("robot")
    if not isinstance(robot, dict):
        raise InputError("config.robot: missing", source=source)
    return robot_setup(robot, key=f"{source}: config.robot")


def load_shard(folder: Path, entry: dict[str, Any], check: bool = True,
               manifest: dict[str, Any] | None = None) -> dict[str, np.ndarray]:
    """The arrays of the manifest's shard entry; with check, its file size, checksum, settings and
    contents are verified first (against manifest: the seed, settings and shapes it gives)."""
    p = folder / entry["file"]
    shapes = manifest_shapes(manifest) if manifest is not None else ARRAYS
    if check:
        try:
            if not p.is_file():
                raise InputError("shard file not found (or not a regular file)", source=str(p))
            limit = max_shard_file_bytes(entry["size"], shapes)
            if p.stat().st_size > limit:
                raise InputError(f"{p.stat().st_size} bytes, more than {entry['size']} scenes can take ({limit}): "
                                 "not read", source=str(p))
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(f"cannot read the shard ({exc.strerror or exc})", source=str(p)) from None
        if sha256(data) != entry["sha256"]:
            raise InputError(f"checksum mismatch (the manifest's sha256 {entry['sha256'][:12]}..., the file's "
                             f"{sha256(data)[:12]}...): the shard is damaged or was replaced", source=str(p))
        if manifest is not None:
            made = shard_settings(data)
            want = settings_sha256(manifest["seed"], manifest["config"])
            if made is not None and made != want:
                raise InputError(f"made from other settings (settings_sha256 {made[:12]}..., the manifest's "
                                 f"{want[:12]}...): the shard belongs to another dataset", source=str(p))
            if made is None and manifest["format_version"] >= 2:
                raise InputError("the shard records no settings: not made for this dataset", source=str(p))
    arrays = pad_bodies(read_shard(p, entry["size"], shapes))
    if check:
        check_shard(arrays, entry["first"], str(p), None if manifest is None else manifest["seed"])
    return arrays


def pad_bodies(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A shard of an earlier sampler (fewer body rows) padded with empty rows, so every dataset trains alike."""
    n, bodies = arrays["roles"].shape
    if bodies < MAX_BODIES:
        pad = MAX_BODIES - bodies
        arrays["boxes"] = np.concatenate([arrays["boxes"], np.zeros((n, pad, 7), np.float32)], axis=1)
        arrays["roles"] = np.concatenate([arrays["roles"], np.zeros((n, pad), np.int8)], axis=1)
    return arrays


def verify(path: str | Path) -> list[str]:
    """Every problem of a dataset folder (manifest, each shard's checksum and contents, totals); [] if none."""
    folder = Path(path)
    try:
        m = read_manifest(folder)
        robot_setup_of(m, str(folder / "manifest.json"))
    except InputError as exc:
        return [str(exc)]
    problems = []
    summaries = []
    for sh in m["shards"]:
        try:
            summaries.append(shard_summary(load_shard(folder, sh, manifest=m)))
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
    config = json.loads(json.dumps(plan["config"]))
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "size": total["size"], "seed": plan["seed"], "shard_size": plan["shard_size"],
        "config": config,
        "settings_sha256": settings_sha256(plan["seed"], config),
        "shapes": {name: [dtype, list(shape)] for name, (dtype, shape) in ARRAYS.items()},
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


def write_shard(folder: Path, index: int, arrays: dict[str, np.ndarray], extra: dict[str, Any],
                settings: str | None = None) -> dict[str, Any]:
    """Write shard `index` (recording settings, a settings_sha256) and its summary atomically; returns the summary."""
    data = shard_bytes(arrays, settings)
    summary = {"file": shard_name(index), "sha256": sha256(data), "first": int(arrays["index"][0]),
               "settings_sha256": settings, **shard_summary(arrays), **extra}
    write_atomic(folder / shard_name(index), data)
    write_atomic(folder / shard_name(index).replace(".npz", ".json"), json.dumps(summary, indent=1) + "\n")
    return summary


# ---------------------------------------------------------------------------------------------
# Reading a dataset for training and evaluation


@dataclass
class FeasibilityDataset:
    """A dataset in memory: its manifest and the concatenated shard arrays (553 bytes a scene)."""

    path: Path
    manifest: dict[str, Any]
    arrays: dict[str, np.ndarray]

    @staticmethod
    def open(path: str | Path, check: bool = True) -> "FeasibilityDataset":
        """Load a dataset folder; with check, every shard's checksum and contents are verified first."""
        folder = Path(path)
        m = read_manifest(folder)
        parts = [load_shard(folder, sh, check, m) for sh in m["shards"]]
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
        lines.append(f"generated in {gen['seconds']:.0f} s of worker time ({gen.get('scenes_per_worker_second') or 0:.1f} "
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
