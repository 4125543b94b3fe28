"""The bounds of `tampkit replay` and `tampkit view` (document size, waypoints, time, frames, the
address view listens on) and of a robot file before pybullet reads it."""

from __future__ import annotations

import json
import re
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import run_tampkit
from tampkit.errors import InputError
from tampkit.world import replay, robots


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("plan") / "plan.json"
    r = run_tampkit("solve", "unpack", "resolution=0.1", "--quiet", "--json", str(out), cwd=out.parent)
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


def long_plan(doc: dict, waypoints: int) -> dict:
    """doc with its first step's trajectory prefixed by waypoints that rock joint 1 by 0.04 rad
    (within every limit, so only the size of the plan is at stake)."""
    doc = json.loads(json.dumps(doc))
    step = doc["plan"][0]
    q0 = step["trajectory"][0]
    extra = [[v + (0.04 if k % 2 and j == 0 else 0.0) for j, v in enumerate(q0)] for k in range(waypoints)]
    step["trajectory"] = extra + [q0] + step["trajectory"]
    return doc


def write(tmp_path: Path, doc: dict, name: str = "plan.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_a_plan_of_100000_waypoints_is_refused_at_once_by_replay_and_view(tmp_path, solved):
    path = write(tmp_path, long_plan(solved, 100_000))
    assert path.stat().st_size > 3_000_000
    for argv in (("replay", str(path)), ("view", str(path), "--port", "0")):
        t0 = time.perf_counter()
        r = run_tampkit(*argv, cwd=tmp_path, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (argv, r.stderr)
        assert re.search(r"plan\.json: plan: 100,\d{3} waypoints", r.stderr) and "--max-waypoints" in r.stderr, r.stderr
        assert time.perf_counter() - t0 < 20, argv


def test_the_waypoint_count_is_checked_before_the_schema(tmp_path, solved):
    # validating 100,000 waypoints against the JSON Schema alone takes many seconds
    path = write(tmp_path, long_plan(solved, 100_000))
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="waypoints, more than the 20,000"):
        replay.load_plan_document(path, require_plan=True)
    assert time.perf_counter() - t0 < 5
    assert replay.waypoint_count([1, 2]) == 0 and replay.waypoint_count({"plan": [{}, {"trajectory": [[0]]}]}) == 2


def test_a_document_over_the_byte_limit_is_refused_unread(tmp_path, monkeypatch, solved):
    path = write(tmp_path, solved)
    monkeypatch.setattr(replay, "MAX_DOCUMENT_BYTES", path.stat().st_size - 1)
    with pytest.raises(InputError, match="MB, more than the"):
        replay.load_plan_document(path)


def test_replay_stops_at_its_time_limit(tmp_path, solved):
    path = write(tmp_path, long_plan(solved, 15_000))
    t0 = time.perf_counter()
    r = run_tampkit("replay", str(path), "--time-limit", "2", cwd=tmp_path, timeout=120)
    wall = time.perf_counter() - t0
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stdout + r.stderr
    assert "the replay did not finish: time limit (2 s) reached while" in r.stdout, r.stdout
    assert wall < 1.1 * 2 + 1 + 3, wall          # the limit counts from the command's start
    r = run_tampkit("replay", str(path), "--time-limit", "nan", cwd=tmp_path)
    assert r.returncode == 2 and "--time-limit" in r.stderr


def test_replay_and_view_share_one_document_check(tmp_path, solved):
    doc = json.loads(json.dumps(solved))
    doc["scene"]["robot"]["initial_configuration"][0] = 1e300
    path = write(tmp_path, doc)
    for argv in (("replay", str(path)), ("view", str(path), "--port", "0")):
        r = run_tampkit(*argv, cwd=tmp_path, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (argv, r.stderr)
        assert "scene.robot.initial_configuration: joint 0 (lbr_iiwa_joint_1) at 1e+300 rad is outside" in r.stderr
    assert replay.open_plan_document(write(tmp_path, solved, "good.json"))["solved"] is True


def test_a_long_plan_is_thinned_in_the_viewer_and_ends_where_the_plan_does(solved):
    from tampkit.world.viewer import build_timeline

    full = build_timeline(solved)
    thin = build_timeline(solved, max_frames=50)
    assert full.stride == 1 and thin.stride > 1
    assert len(thin) <= 50 + len(solved["plan"]) + 1 < len(full)
    assert thin.step[-1] == full.step[-1] == len(solved["plan"]) - 1
    # every step's last frame is kept: the boxes end where the full timeline has them
    for body, frames in full.bodies.items():
        assert abs(frames[-1] - thin.bodies[body][-1]).max() < 1e-9, body
    big = build_timeline(long_plan(solved, 19_000))
    assert len(big) <= 10_000 + len(solved["plan"]) + 1 and big.stride > 1


def test_view_refuses_an_address_it_cannot_listen_on():
    from tampkit.world.viewer import check_listen

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(InputError, match=f"--port: {port}: already in use"):
            check_listen("127.0.0.1", port)
    for host, why in (("999.1.1.1", "not an address of this machine"), ("no-such-host.invalid", "not an address"),
                      ("10.255.255.254", "cannot listen there"), ("", "expected an IP address"),
                      ("a b", "expected an IP address")):
        t0 = time.perf_counter()
        with pytest.raises(InputError, match=why) as e:
            check_listen(host, 0)
        assert "--host" in str(e.value) and time.perf_counter() - t0 < 5, host
    check_listen("127.0.0.1", 0)


def _without_bind_privilege() -> list[str] | None:
    """A command prefix that runs without the right to bind ports below 1024 (None: none found)."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv"):
        probe = subprocess.run(["setpriv", "--bounding-set=-net_bind_service", "--inh-caps=-all", sys.executable,
                                "-c", "import socket; socket.socket().bind(('127.0.0.1', 80))"], capture_output=True)
        if probe.returncode != 0 and b"Permission denied" in probe.stderr:
            return ["setpriv", "--bounding-set=-net_bind_service", "--inh-caps=-all"]
    return None


def test_port_80_without_the_privilege_is_refused_not_moved(tmp_path, solved):
    prefix = _without_bind_privilege()
    if prefix is None:
        pytest.skip("cannot drop the privilege to bind port 80 here (no setpriv)")
    path = write(tmp_path, solved)
    r = subprocess.run([*prefix, sys.executable, "-m", "tampkit", "view", str(path), "--port", "80"],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "--port: 80: permission denied" in r.stderr and "CAP_NET_BIND_SERVICE" in r.stderr
    assert "viewer:" not in r.stdout


# -- robot files --------------------------------------------------------------------------------


def chain_urdf(path: Path, links: int, joint: str = "fixed") -> Path:
    parts = ['<?xml version="1.0"?>', '<robot name="chain">']
    parts += [f'<link name="l{i}"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>'
              for i in range(links)]
    parts += [f'<joint name="j{i}" type="{joint}"><parent link="l{i}"/><child link="l{i + 1}"/>'
              '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
              for i in range(links - 1)]
    path.write_text("\n".join(parts + ["</robot>"]))
    return path


def test_a_robot_file_is_bounded_before_pybullet_reads_it(tmp_path):
    assert robots.urdf_bound_fault(robots.ROBOTS["iiwa_gripper"].urdf) is None
    assert robots.urdf_bound_fault(chain_urdf(tmp_path / "ok.urdf", 200)) is None
    assert "more than 256 links" in robots.urdf_bound_fault(chain_urdf(tmp_path / "links.urdf", 20_000))
    assert "more than 100 degrees of freedom" in robots.urdf_bound_fault(
        chain_urdf(tmp_path / "dof.urdf", 130, "revolute"))
    # a transmission's <joint> is no joint of the robot
    text = (tmp_path / "ok.urdf").read_text().replace(
        "</robot>", "".join(f'<transmission name="t{i}"><joint name="j{i}" type="revolute"/></transmission>'
                            for i in range(150)) + "</robot>")
    (tmp_path / "tr.urdf").write_text(text)
    assert robots.urdf_bound_fault(tmp_path / "tr.urdf") is None


def test_a_20000_link_robot_is_bad_input_for_solve_and_replay(tmp_path, solved):
    from tampkit.domain_pack import shipped_domains

    urdf = chain_urdf(tmp_path / "huge.urdf", 20_000)
    pack = tmp_path / "pack"
    spec = next(s for s in shipped_domains() if s.name == "unpack")
    shutil.copytree(Path(spec.domain).parent, pack)
    scene = (pack / "scene.yaml").read_text()
    assert "urdf: iiwa_gripper" in scene
    (pack / "scene.yaml").write_text(scene.replace("urdf: iiwa_gripper", f"urdf: {urdf}"))
    t0 = time.perf_counter()
    r = run_tampkit("solve", str(pack), "time_limit=5", cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "scene.yaml: robot.urdf:" in r.stderr and "huge.urdf" in r.stderr and "more than 256 links" in r.stderr
    assert time.perf_counter() - t0 < 1.1 * 5 + 1 + 3
    doc = json.loads(json.dumps(solved))
    doc["scene"]["robot"]["urdf"] = str(urdf)
    with pytest.raises(InputError, match="scene.robot.urdf: .*huge.urdf.*more than 256 links"):
        replay.load_plan_document(write(tmp_path, doc))


def test_a_time_limit_too_long_for_an_alarm_needs_none():
    from tampkit import limits

    with limits.solving(limits.Deadline(1e300)) as d:       # setitimer cannot take 1e300 s
        assert d.remaining() > 1e299
        limits.check("waiting")
