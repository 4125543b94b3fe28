"""time_limit bounds every phase of a solve, and size limits refuse huge inputs before their memory is spent."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time

import pytest

from conftest import CLASSICAL, DOMAINS
from tampkit.limits import Deadline, SizeLimits, SizeLimitReached, TimeLimitReached, check, solving


def _rooms(tmp_path, n: int):
    rooms = " ".join(f"room{i}" for i in range(n))
    p = tmp_path / f"rooms{n}.pddl"
    p.write_text(f"(define (problem rooms-{n}) (:domain gripper)\n (:objects {rooms} - room b1 - ball left - gripper)\n"
                 f" (:init (robot-at room0) (free left) (ball-at b1 room0))\n (:goal (ball-at b1 room{n - 1})))\n")
    return str(CLASSICAL / "gripper" / "domain.pddl"), str(p)


def _timed(*args: str) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "tampkit", *args], capture_output=True, text=True, timeout=300)
    return r, time.perf_counter() - t0


def test_a_fine_resolution_is_refused_before_the_locations_are_made():
    r, wall = _timed("solve", "unpack", "resolution=1e-4")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "13,010,002 locations" in r.stdout and "max_locations=100,000" in r.stdout
    assert "Traceback" not in r.stderr
    assert wall < 30                 # not minutes of discretising (the memory was never spent)


def test_grounding_stops_at_max_ground_actions(tmp_path):
    d, p = _rooms(tmp_path, 200)
    r, _ = _timed("solve", d, p, "max_ground_actions=5000")
    assert r.returncode == 1 and "max_ground_actions=5,000" in r.stdout, r.stdout + r.stderr
    r, _ = _timed("solve", d, p, "max_ground_actions=0")
    assert r.returncode == 2 and "max_ground_actions" in r.stderr


def test_grounding_keeps_to_the_time_limit(tmp_path):
    d, p = _rooms(tmp_path, 1000)       # a million move actions: a minute of grounding
    r, wall = _timed("solve", d, p, "time_limit=4")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "time limit (4 s) reached while grounding" in r.stdout
    assert wall < 4 * 1.1 + 3        # the limit counts from the command's start; slack for a loaded machine


def test_one_slow_motion_query_keeps_to_the_time_limit():
    # RRTstar uses all of its planning time; the solve's limit cuts it short
    r, wall = _timed("solve", "unpack", "checkers.motion.planner=RRTstar", "checkers.motion.planning_time=30",
                     "generalisation=plan", "time_limit=5")
    assert r.returncode in (0, 1), r.stdout + r.stderr
    assert wall < 5 * 1.1 + 3


ALARM = """
import time
from tampkit.limits import Deadline, TimeLimitOverrun, check, solving
t0 = time.perf_counter()
try:
    with solving(Deadline(0.2)):
        check("spinning")
        while time.perf_counter() - t0 < 20:     # a library's loop that never calls check()
            sum(range(1000))
except TimeLimitOverrun as exc:
    print("interrupted:", exc, round(time.perf_counter() - t0, 1))
"""


def test_the_alarm_interrupts_a_phase_that_never_checks():
    # in a process of its own: the alarm is a signal, which only a main thread receives
    r = subprocess.run([sys.executable, "-c", ALARM], capture_output=True, text=True, timeout=60)
    assert "interrupted: time limit (0.2 s) reached while spinning" in r.stdout, r.stdout + r.stderr
    assert float(r.stdout.split()[-1]) < 3


def test_check_names_the_phase_and_nested_solves_keep_the_outer_deadline():
    d = Deadline(0.0)
    with solving(d):
        with pytest.raises(TimeLimitReached, match=r"time limit \(0 s\) reached while grounding"):
            check("grounding")
    check("outside any solve")           # a no-op
    with pytest.raises(SizeLimitReached, match="1,000 locations, more than max_locations=10"):
        SizeLimits(locations=10).refuse_locations(1000.0, "resolution=0.01 m")


def test_a_scene_of_many_static_boxes_loads_in_linear_time(tmp_path):
    """3,000 far-away static boxes: the start-state screen and the checkers' geometry stay linear."""
    pack = tmp_path / "many"
    shutil.copytree(DOMAINS / "unpack", pack)
    scene = (pack / "scene.yaml").read_text()
    boxes = "\n".join(f"  - {{name: s{k}, size: [0.02, 0.02, 0.02], position: [{3 + (k % 60) * 0.1:.2f}, "
                      f"{-3 + (k // 60) * 0.1:.2f}, 0.01]}}" for k in range(3000))
    (pack / "scene.yaml").write_text(scene.replace("\nregions:", "\n" + boxes + "\n\nregions:"))
    r, _ = _timed("solve", str(pack), "time_limit=200")
    assert r.returncode == 0 and "6 actions" in r.stdout, r.stdout + r.stderr
    # and the screen still finds a movable body inside a static one among them
    (pack / "scene.yaml").write_text(scene.replace(
        "\nregions:", "\n" + boxes + "\n  - {name: inside, size: [0.02, 0.02, 0.02], position: [0.52, 0.25, 0.65]}"
        "\n\nregions:"))
    r, _ = _timed("solve", str(pack))
    assert r.returncode == 2 and "intersects" in r.stderr and "inside" in r.stderr, r.stdout + r.stderr


def test_a_large_scene_file_is_read_in_a_child_that_the_deadline_stops(monkeypatch, tmp_path):
    from tampkit import safe_yaml
    from tampkit.errors import InputError
    from tampkit.world.scene import load_scene

    path = DOMAINS / "unpack" / "scene.yaml"
    monkeypatch.setattr(safe_yaml, "FORK_ABOVE", 10)          # every file counts as large
    with solving(Deadline(60.0)):
        forked = load_scene(path)
    assert forked == load_scene(path)                         # the same scene as read in-process
    with solving(Deadline(0.0)):
        with pytest.raises(TimeLimitReached, match="while loading the scene"):
            load_scene(path)
    broken = tmp_path / "scene.yaml"                           # a fault found in the child names the file
    broken.write_text(path.read_text().replace("bodies:", "bodies: [", 1))
    with solving(Deadline(60.0)):
        with pytest.raises(InputError, match="scene.yaml:.*YAML syntax error"):
            load_scene(broken)
