"""The symmetries of the robot set-up, for training on them and for canonical inputs.

The shipped set-up looks the same after a quarter turn about the robot's base axis and after a
mirror in the base's x-z plane: the iiwa's first joint turns the whole arm about that axis, the arm
and the hand are mirror symmetric, the home configuration is mirror symmetric (its odd joints are 0)
and the mount is square. So a scene turned or mirrored (with axis-aligned boxes) has the same labels,
with the grasp directions renamed: a quarter turn moves the box's +x face to +y, +y to -x, -x to -y
and -y to +x; the mirror swaps +y and -y. Relabelling 200 transformed scenes with the motion checker
disagreed with the renamed labels on 0.2-0.3 % of them, as often as relabelling the same scenes with
another seed does (IK restarts are random); `tests/test_learned.py` checks it on fresh scenes.

The eight transformations g = 0..7: (g % 4) quarter turns counter-clockwise, then the mirror y -> -y
if g >= 4. `canonical` picks, per view, the one that brings the target into the sector
0 <= angle <= 45 degrees around the base; a network trained on canonical views learns an eighth of
the workspace, and its answers are renamed back (`to_original`).
"""

from __future__ import annotations

import math

import numpy as np

from tampkit.feasibility.sampler import TARGET

# Direction orders are those of DIRECTIONS: +x -x +y -y +z. After transformation g, the label of
# direction k is the original label of direction SOURCE[g][k].
_QUARTER = (3, 2, 0, 1, 4)      # after a quarter turn: new +x was -y, new -x was +y, new +y was +x, new -y was -x
_MIRROR = (0, 1, 3, 2, 4)


def _compose(first: tuple[int, ...], then: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(first[then[k]] for k in range(5))


SOURCE: list[tuple[int, ...]] = []
for _g in range(8):
    perm = (0, 1, 2, 3, 4)
    for _ in range(_g % 4):
        perm = _compose(perm, _QUARTER)
    if _g >= 4:
        perm = _compose(perm, _MIRROR)
    SOURCE.append(perm)


def transform_boxes(boxes: np.ndarray, g: np.ndarray, centre) -> np.ndarray:
    """Boxes (N, K, 7) (axis-aligned rows) with view n turned and mirrored by g[n] about centre (x, y)."""
    b = np.asarray(boxes, np.float64).copy()
    cx, cy = float(centre[0]), float(centre[1])
    g = np.asarray(g)
    for n in range(len(b)):
        turns = int(g[n]) % 4
        x, y = b[n, :, 0] - cx, b[n, :, 1] - cy
        if turns == 1:
            x, y = -y, x
        elif turns == 2:
            x, y = -x, -y
        elif turns == 3:
            x, y = y, -x
        if turns % 2:
            b[n, :, 3], b[n, :, 4] = b[n, :, 4].copy(), b[n, :, 3].copy()
        if g[n] >= 4:
            y = -y
        b[n, :, 0], b[n, :, 1] = cx + x, cy + y
    return b


def transform_labels(labels: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Labels (N, 5) of views transformed by g: new[k] = old[SOURCE[g][k]]."""
    return np.stack([np.asarray(labels[n])[list(SOURCE[int(g[n])])] for n in range(len(labels))]) \
        if len(labels) else np.asarray(labels)


def apply(boxes: np.ndarray, labels: np.ndarray, g: np.ndarray, centre) -> tuple[np.ndarray, np.ndarray]:
    """Boxes and labels of views transformed by g (training on the symmetries)."""
    return transform_boxes(boxes, g, centre).astype(np.asarray(boxes).dtype), transform_labels(labels, g)


def canonical(boxes: np.ndarray, roles: np.ndarray, centre) -> np.ndarray:
    """Per view, the g that brings its target into the sector 0 <= angle <= 45 degrees about centre."""
    t = np.argmax(np.asarray(roles) == TARGET, axis=1)
    out = np.zeros(len(boxes), np.int64)
    for n in range(len(boxes)):
        x = float(boxes[n, t[n], 0]) - float(centre[0])
        y = float(boxes[n, t[n], 1]) - float(centre[1])
        angle = math.atan2(y, x) % (2 * math.pi)
        turns = (4 - int((angle + math.pi / 4) // (math.pi / 2)) % 4) % 4   # turn the target into |angle| <= 45
        for _ in range(turns):
            x, y = -y, x
        out[n] = turns + (4 if y < 0 else 0)
    return out


def to_original(values: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Per-direction values (N, 5) answered for views transformed by g, renamed to the original directions."""
    out = np.empty_like(values)
    for n in range(len(values)):
        src = SOURCE[int(g[n])]
        for k in range(5):
            out[n, src[k]] = values[n, k]
    return out
