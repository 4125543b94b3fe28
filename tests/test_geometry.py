"""Box overlap without a physics engine: the upright fast path agrees with the general separating axis test."""

from __future__ import annotations

import math
import random

import pytest

from tampkit.core.geometry import Box, _penetration, penetration
from tampkit.core.pose import Pose


def _upright(rng: random.Random) -> Box:
    yaw = rng.uniform(-math.pi, math.pi) if rng.random() < 0.7 else rng.choice([0.0, math.pi / 2, math.pi])
    return Box(tuple(rng.uniform(0.01, 0.2) for _ in range(3)),
               Pose(tuple(rng.uniform(-0.3, 0.3) for _ in range(3)), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))


def test_upright_boxes_overlap_as_the_general_test_says():
    rng = random.Random(0)
    overlapping = 0
    for _ in range(5000):
        a, b = _upright(rng), _upright(rng)
        fast, general = penetration(a, b), _penetration(a, b)
        assert (fast > 0) == (general > 0)
        if general > 0:
            overlapping += 1
            assert fast == pytest.approx(general, abs=1e-12)
    assert overlapping > 500


def test_a_tilted_box_takes_the_general_test():
    tilt = math.radians(30)
    a = Box((0.1, 0.1, 0.1), Pose((0.0, 0.0, 0.0), (math.sin(tilt / 2), 0.0, 0.0, math.cos(tilt / 2))))
    b = Box((0.1, 0.1, 0.1), Pose((0.0, 0.0, 0.21), (0.0, 0.0, 0.0, 1.0)))
    # upright, b would sit 1 cm above a; tilted by 30 degrees, a's edge reaches up into b
    assert penetration(a, b) == _penetration(a, b) > 0.0
    assert penetration(Box(a.half_extents, Pose()), b) < 0.0


def test_boxes_that_intersect_are_within_their_radii():
    # the occupied-target lessons skip the exact test at grid locations farther from the other box
    # than the two boxes' radii (idtmp_learning._within): sound only if no such pair ever intersects
    from tampkit.strategies.idtmp_learning import _radius

    rng = random.Random(3)
    met = 0
    for _ in range(5000):
        boxes = []
        for _ in range(2):
            he = tuple(rng.uniform(0.005, 0.15) for _ in range(3))
            q = [rng.gauss(0, 1) for _ in range(4)]
            n = math.sqrt(sum(v * v for v in q))
            pos = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0, 0.2))
            boxes.append(Box(he, Pose(pos, tuple(v / n for v in q))))
        a, b = boxes
        if penetration(a, b) > 0:
            met += 1
            dx, dy = (a.pose.position[i] - b.pose.position[i] for i in range(2))
            assert math.hypot(dx, dy) < _radius(a.half_extents) + _radius(b.half_extents)
    assert met > 300
