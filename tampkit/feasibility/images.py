"""Depth images of box scenes for the learned checkers: one code path for training and for planning.

A scene view is a set of boxes, as rows [x, y, z, hx, hy, hz, yaw] with a role code (sampler.ROLES:
static, support, target, neighbour): `view_of_scene` builds it from a dataset scene or from a
planning query (the target at its pick or place pose, the other bodies where the world state puts
them), and the renderers turn a batch of views into images. The training data and the checker plugins
call the same functions.

Image conventions (every ImageSpec):
* a top-down orthographic view of a `size` (metres, x by y) window at `pixels` (columns by rows);
  row i, column j is the point x = x0 + (j + 0.5) * size_x / columns, y = y0 + (i + 0.5) * size_y / rows
  (x0, y0: the window's low corner), so row 0 is the window's -y edge;
* two channels, heights relative to the target's bottom face (its support's top), divided by
  `height_scale`: channel 0 the target alone (0 where it is not), channel 1 every other body seen from
  above with the target removed (the support under it reads 0; where nothing is, or anything lies more
  than `floor_clip` below, it reads -floor_clip / height_scale);
* the NFC image (`OBJECT_IMAGE`) is centred on the target; the desktop images of the DVH baseline
  (`DESK_IMAGE`, `WIDE_DESK_IMAGE`) on the support's centre, moved just enough to keep the whole
  target in view.
The feature vector is the target's bottom centre in the robot base's frame (x, y, z).

Two renderers: `render` rasterises boxes analytically (exact for this camera: one ray per pixel
centre; boxes may turn about z) and is batched in numpy; `BulletRenderer` uses pybullet's camera with
an orthographic projection (the general path, for any shape pybullet draws). They agree to a pixel at
edges and to micrometres in height (tests/test_datasets.py).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

from tampkit.feasibility.sampler import EMPTY, NEIGHBOUR, STATIC, SUPPORT, TARGET
from tampkit.core.pose import Pose

_SUPPORT_TOLERANCE = 0.005    # metres between a body's top and the target's bottom for it to be the support


@dataclass(frozen=True)
class ImageSpec:
    """What an image shows: window size (m), pixels (columns, rows), centring, height encoding."""

    name: str
    size: tuple[float, float]
    pixels: tuple[int, int]
    centre: str = "target"          # "target" | "support"
    height_scale: float = 0.5       # metres per unit of pixel value
    floor_clip: float = 0.1         # metres below the target's bottom that still read as height

    def to_json(self) -> dict:
        """Plain form (checkpoints record it; a mismatch is an error)."""
        d = asdict(self)
        d["size"], d["pixels"] = list(self.size), list(self.pixels)
        return d

    @staticmethod
    def from_json(data: Mapping) -> "ImageSpec":
        """Inverse of to_json."""
        return ImageSpec(str(data["name"]), tuple(float(v) for v in data["size"]),  # type: ignore[arg-type]
                         tuple(int(v) for v in data["pixels"]), str(data.get("centre", "target")),  # type: ignore[arg-type]
                         float(data.get("height_scale", 0.5)), float(data.get("floor_clip", 0.1)))


OBJECT_IMAGE = ImageSpec("object", (0.5, 0.5), (100, 100), "target")          # the paper's NFC
# the same window at 64 x 64 (7.8 mm pixels): fewer pixels for the renderer and the convolutions
COARSE_OBJECT_IMAGE = ImageSpec("object_64", (0.5, 0.5), (64, 64), "target")
DESK_IMAGE = ImageSpec("desk", (0.8, 0.6), (160, 120), "support")              # DVH, Table I
WIDE_DESK_IMAGE = ImageSpec("wide_desk", (1.6, 1.2), (320, 240), "support")    # DVH, Table I
IMAGES = {s.name: s for s in (OBJECT_IMAGE, COARSE_OBJECT_IMAGE, DESK_IMAGE, WIDE_DESK_IMAGE)}


# ---------------------------------------------------------------------------------------------
# Views: boxes with roles


class ViewBuilder:
    """Views of one scene's queries; the static bodies' rows are built once."""

    def __init__(self, scene):
        self.scene = scene
        self._static = [(b.name, _row(b.pose, b.half_extents)) for b in scene.bodies if not b.movable]
        self._movable = [(b.name, b.half_extents) for b in scene.bodies if b.movable]
        self._static_list = [r for _, r in self._static]
        self._static_names = [n for n, _ in self._static]

    def view(self, target: str, target_pose: Pose, poses: Mapping[str, Pose] | None = None,
             exclude: Sequence[str] = ()) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """(boxes, roles, names) of target at target_pose among the other bodies (see view_of_scene)."""
        if poses is None:
            poses = {b.name: b.pose for b in self.scene.movable}
        rows, roles, names = [], [], []
        for name, he in self._movable:
            if name == target:
                pose = target_pose
            elif name in exclude or name not in poses:
                continue                      # held, or not in the world state
            else:
                pose = poses[name]
            rows.append(_row(pose, he))
            roles.append(TARGET if name == target else NEIGHBOUR)
            names.append(name)
        if TARGET not in roles:
            static = {n for n, _ in self._static}
            raise ValueError(f"images: the target {target!r} is {'a static body' if target in static else 'no body'}")
        rows = self._static_list + rows
        role = [STATIC] * len(self._static) + roles
        s = _support_index(rows, role, len(self._static) + roles.index(TARGET))
        if s is not None:
            role[s] = SUPPORT
        boxes = np.array(rows, np.float64).reshape(-1, 7)
        names = self._static_names + names
        return boxes, np.array(role, np.int8), names


def view_of_scene(scene, target: str, target_pose: Pose, poses: Mapping[str, Pose] | None = None,
                  exclude: Sequence[str] = ()) -> tuple[np.ndarray, np.ndarray]:
    """The view (boxes (K, 7), roles (K,)) of target at target_pose among the scene's other bodies.

    poses: where the movable bodies stand (default: the scene's poses); bodies in exclude (the
    held body, for instance) are left out. The support is the static body whose top is within
    5 mm below the target's bottom under its centre.
    """
    boxes, roles, _ = ViewBuilder(scene).view(target, target_pose, poses, exclude)
    return boxes, roles


def _row(pose: Pose, he) -> list[float]:
    x, y, z, w = pose.orientation
    tilt = 1.0 - 2.0 * (x * x + y * y)        # cosine of the angle between the body's z axis and the world's
    if tilt < 1.0 - 1e-9:
        raise ValueError("images: boxes must stand upright (rotated about z only)")
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [*pose.position, *he, yaw]


def _support_index(boxes: list, roles: list, t: int) -> int | None:
    tb = boxes[t]
    bottom = tb[2] - tb[5]
    best = None
    for k, (b, r) in enumerate(zip(boxes, roles)):
        if k == t or r != STATIC:
            continue
        top = b[2] + b[5]
        if not (bottom - _SUPPORT_TOLERANCE <= top <= bottom + _SUPPORT_TOLERANCE):
            continue
        lx, ly = (tb[0] - b[0], tb[1] - b[1]) if b[6] == 0.0 else _local(tb[0] - b[0], tb[1] - b[1], b[6])
        if abs(lx) <= b[3] and abs(ly) <= b[4] and (best is None or top > boxes[best][2] + boxes[best][5]):
            best = k
    return best


def _local(dx, dy, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return c * dx + s * dy, -s * dx + c * dy


def stack_views(views: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Views of different sizes as one batch (boxes (N, K, 7), roles (N, K)), padded with EMPTY rows."""
    k = max(len(r) for _, r in views)
    boxes = np.zeros((len(views), k, 7), np.float64)
    roles = np.zeros((len(views), k), np.int8)
    for n, (b, r) in enumerate(views):
        boxes[n, :len(r)] = b
        roles[n, :len(r)] = r
    return boxes, roles


def _batch(boxes, roles) -> tuple[np.ndarray, np.ndarray, bool]:
    boxes = np.asarray(boxes, np.float64)
    roles = np.asarray(roles)
    single = boxes.ndim == 2
    if single:
        boxes, roles = boxes[None], roles[None]
    if ((roles == TARGET).sum(axis=1) != 1).any():
        raise ValueError("images: every view needs exactly one target")
    return boxes, roles, single


def features(boxes, roles, base: Pose) -> np.ndarray:
    """The feature vectors (N, 3) float32: each target's bottom centre in the robot base frame."""
    boxes, roles, single = _batch(boxes, roles)
    t = boxes[np.arange(len(boxes)), (roles == TARGET).argmax(axis=1)]
    inv = base.inverse()
    # the base stands upright: its inverse is a turn about z and a shift
    _, _, qz, qw = inv.orientation
    yaw = 2.0 * math.atan2(qz, qw)
    c, s = math.cos(yaw), math.sin(yaw)
    px, py, pz = t[:, 0], t[:, 1], t[:, 2] - t[:, 5]
    out = np.stack([c * px - s * py + inv.position[0], s * px + c * py + inv.position[1],
                    pz + inv.position[2]], axis=1).astype(np.float32)
    return out[0] if single else out


def network_inputs(boxes, roles, spec: ImageSpec, base: Pose, canonical: bool = False, channels_last: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(images, features, g) of a batch of views: what a network reads, for training and for queries alike.

    With canonical, each view is first turned and mirrored (g, see symmetry.py) about the robot base
    so that its target lies in the canonical sector; the network's answers are then in the
    transformed directions (symmetry.to_original renames them back). g is None otherwise.
    channels_last: the images' memory layout (see render).
    """
    from tampkit.feasibility import symmetry

    boxes, roles, _ = _batch(boxes, roles)
    g = None
    if canonical:
        g = symmetry.canonical(boxes, roles, base.position[:2])
        boxes = symmetry.transform_boxes(boxes, g, base.position[:2])
    return render(boxes, roles, spec, channels_last), features(boxes, roles, base), g


def window_centres(boxes, roles, spec: ImageSpec) -> np.ndarray:
    """The window centre (N, 2) of each view: the target, or the support moved to keep the target in view."""
    boxes, roles, _ = _batch(boxes, roles)
    return np.array([_centre(b, r, spec) for b, r in zip(boxes.tolist(), roles.tolist())], np.float64)


def window_centre(boxes: np.ndarray, roles: np.ndarray, spec: ImageSpec) -> tuple[float, float]:
    """The window centre of one view (see window_centres)."""
    return _centre(boxes.tolist(), roles.tolist(), spec)


def _centre(boxes: list, roles: list, spec: ImageSpec) -> tuple[float, float]:
    t = boxes[roles.index(TARGET)]
    if spec.centre == "target" or SUPPORT not in roles:
        return t[0], t[1]
    s = boxes[roles.index(SUPPORT)]
    # the target's footprint (its bounding square when it is turned) must lie inside the window
    c, sn = abs(math.cos(t[6])), abs(math.sin(t[6]))
    out = []
    for axis, half in ((0, spec.size[0] / 2), (1, spec.size[1] / 2)):
        reach = c * t[3 + axis] + sn * t[4 - axis]
        slack = max(half - reach, 0.0)
        out.append(min(max(s[axis], t[axis] - slack), t[axis] + slack))
    return out[0], out[1]


# ---------------------------------------------------------------------------------------------
# The analytic renderer


def render(boxes, roles, spec: ImageSpec = OBJECT_IMAGE, channels_last: bool = True) -> np.ndarray:
    """Images (N, 2, rows, columns) float32 of a batch of views (or (2, rows, columns) of one view).

    With channels_last, the array is a channels-last buffer seen in (N, 2, rows, columns) order:
    torch reads it without a copy as a channels_last tensor, the layout its CPU convolutions (and
    so training) are fastest in. Otherwise it is contiguous, each channel a plane, which paints
    faster (a box fills rows of adjacent floats) and which the numpy forward pass reads as fast.
    """
    boxes, roles, single = _batch(boxes, roles)
    cols, rows = spec.pixels
    shape = (len(boxes), rows, cols, 2) if channels_last else (len(boxes), 2, rows, cols)
    buf = np.empty(shape, np.float32)
    buf[:] = _blank(spec, channels_last)          # a whole image at a time: numpy copies it at memory speed
    pixels = buf if channels_last else buf.transpose(0, 2, 3, 1)      # (N, rows, columns, 2) either way
    for v, (bl, rl) in enumerate(zip(boxes.tolist(), roles.tolist())):
        _paint_view(pixels[v], bl, rl, spec)
    out = pixels.transpose(0, 3, 1, 2)
    return out[0] if single else out


_BLANKS: dict[tuple[ImageSpec, bool], np.ndarray] = {}


def _blank(spec: ImageSpec, channels_last: bool = True) -> np.ndarray:
    """An empty image (rows, columns, 2), or (2, rows, columns): channel 0 nothing, channel 1 the floor
    (nothing there, or far below)."""
    img = _BLANKS.get((spec, channels_last))
    if img is None:
        img = np.empty((2, spec.pixels[1], spec.pixels[0]), np.float32)
        img[0] = 0.0
        img[1] = -spec.floor_clip / spec.height_scale
        if channels_last:
            img = np.ascontiguousarray(img.transpose(1, 2, 0))
        img.setflags(write=False)
        _BLANKS[(spec, channels_last)] = img
    return img


def _paint_view(out: np.ndarray, boxes: list, roles: list, spec: ImageSpec) -> None:
    """Paint one view's boxes into out (rows, columns, 2): a box fills the pixels whose centres it covers.

    Boxes are painted lowest top first, each overwriting what is under it, which is the top-most
    surface (the maximum) at every pixel.
    """
    cols, rows = spec.pixels
    px, py = spec.size[0] / cols, spec.size[1] / rows
    cx, cy = _centre(boxes, roles, spec)
    x0, y0 = cx - spec.size[0] / 2, cy - spec.size[1] / 2
    t = boxes[roles.index(TARGET)]
    ref = t[2] - t[5]                                    # heights above the target's bottom
    floor = -spec.floor_clip / spec.height_scale
    order = sorted((max((b[2] + b[5] - ref) / spec.height_scale, floor), k)
                   for k, (b, r) in enumerate(zip(boxes, roles)) if r != EMPTY)
    for value, k in order:
        box = boxes[k]
        channel = 0 if roles[k] == TARGET else 1
        if abs(math.sin(box[6])) > 1e-9:
            _paint_turned(out[:, :, channel], box, value, x0, y0, px, py)
            continue
        # the pixel centres x0 + (j + 0.5) px inside [x - hx, x + hx] are the columns j0 <= j < j1
        j0 = max(math.ceil((box[0] - box[3] - x0) / px - 0.5 - 1e-9), 0)
        j1 = min(math.floor((box[0] + box[3] - x0) / px - 0.5 + 1e-9) + 1, cols)
        i0 = max(math.ceil((box[1] - box[4] - y0) / py - 0.5 - 1e-9), 0)
        i1 = min(math.floor((box[1] + box[4] - y0) / py - 0.5 + 1e-9) + 1, rows)
        if i0 < i1 and j0 < j1:
            out[i0:i1, j0:j1, channel] = value


def _paint_turned(img: np.ndarray, box, h: float, x0: float, y0: float, px: float, py: float) -> None:
    rows, cols = img.shape
    xs = x0 + (np.arange(cols) + 0.5) * px - box[0]
    ys = y0 + (np.arange(rows) + 0.5) * py - box[1]
    lx, ly = _local(xs[None, :], ys[:, None], box[6])
    inside = (np.abs(lx) <= box[3] + 1e-12) & (np.abs(ly) <= box[4] + 1e-12)
    img[inside] = np.maximum(img[inside], h)


# ---------------------------------------------------------------------------------------------
# pybullet's camera


class BulletRenderer:
    """The same images from pybullet's camera, straight down, depth buffer to heights.

    pybullet's camera takes no orthographic projection (it derives near and far from a perspective
    matrix), so the camera stands `CAMERA_DISTANCE` (200 m) above the target's bottom with a frustum
    that spans the window there: within the window's half diagonal (0.35 m for the NFC image) a
    surface 0.3 m above or below that plane is seen less than 0.6 mm from where an orthographic
    camera sees it, a tenth of a pixel. Depth comes back as the perspective depth buffer, converted
    to metres along the (vertical) optical axis. One DIRECT client; each view's bodies are created for
    its two passes (the target alone, then everything else) and removed afterwards.
    """

    CAMERA_DISTANCE = 200.0
    DEPTH_RANGE = 5.0       # metres above and below the target's bottom that the camera sees

    def __init__(self):
        from tampkit.world.bullet import pb

        self.pb = pb
        self.client = pb.connect(pb.DIRECT)

    def close(self) -> None:
        """Disconnect the pybullet client."""
        if self.client >= 0:
            self.pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> "BulletRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def render(self, boxes, roles, spec: ImageSpec = OBJECT_IMAGE) -> np.ndarray:
        """Images like `render`'s, from the camera."""
        boxes, roles, single = _batch(boxes, roles)
        centres = window_centres(boxes, roles, spec)
        out = np.zeros((len(boxes), 2, spec.pixels[1], spec.pixels[0]), np.float32)
        for v in range(len(boxes)):
            t = int(np.argmax(roles[v] == TARGET))
            ref = boxes[v, t, 2] - boxes[v, t, 5]
            keep = [k for k in range(len(roles[v])) if roles[v, k] != EMPTY]
            target = self._heights([boxes[v, t]], centres[v], ref, spec)
            others = self._heights([boxes[v, k] for k in keep if k != t], centres[v], ref, spec)
            out[v, 0] = np.where(target > -spec.floor_clip, target, 0.0) / spec.height_scale
            out[v, 1] = np.maximum(others, -spec.floor_clip) / spec.height_scale
        return out[0] if single else out

    def _heights(self, rows, centre, ref: float, spec: ImageSpec) -> np.ndarray:
        """Heights above ref of the top-most surface under each pixel centre (far below where nothing is)."""
        pb, c = self.pb, self.client
        ids = []
        for row in rows:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[float(v) for v in row[3:6]], physicsClientId=c)
            q = pb.getQuaternionFromEuler([0.0, 0.0, float(row[6])])
            ids.append(pb.createMultiBody(0.0, -1, vis, [float(v) for v in row[:3]], q, physicsClientId=c))
        cols, nrows = spec.pixels
        dist = self.CAMERA_DISTANCE
        near, far = dist - self.DEPTH_RANGE, dist + self.DEPTH_RANGE
        eye_z = ref + dist
        view = pb.computeViewMatrix([float(centre[0]), float(centre[1]), eye_z],
                                    [float(centre[0]), float(centre[1]), ref], [0.0, 1.0, 0.0])
        # the frustum spans the window at the target's bottom, dist below the eye
        hw, hh = spec.size[0] / 2 * near / dist, spec.size[1] / 2 * near / dist
        proj = pb.computeProjectionMatrix(-hw, hw, -hh, hh, near, far)
        _, _, _, depth, _ = pb.getCameraImage(cols, nrows, view, proj, renderer=pb.ER_TINY_RENDERER,
                                              physicsClientId=c)
        for i in ids:
            pb.removeBody(i, physicsClientId=c)
        d = np.asarray(depth, np.float64).reshape(nrows, cols)
        metres = far * near / (far - (far - near) * d)       # the perspective depth buffer, linearised
        # image row 0 is the window's +y edge
        return (eye_z - metres - ref)[::-1]
