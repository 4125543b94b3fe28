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
