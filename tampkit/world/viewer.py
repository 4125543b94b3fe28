"""`tampkit view`: a plan document as an interactive 3-D page in the browser (viser).

The page shows the document's scene (robot, static and movable boxes, regions), a timeline slider
over the whole plan, play/pause, the plan's steps beside it with the current one marked, and the
carried body following the gripper. Everything comes from the plan document alone: the robot is
rebuilt in a pybullet DIRECT client from its URDF (as `tampkit replay` does) to compute the pose
of every visual shape along the densely interpolated trajectories; viser (three.js in the
browser) draws them. Nothing is rendered on this machine, so it works over SSH port forwarding.
"""

from __future__ import annotations

import errno
import math
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from tampkit.core import limits
from tampkit.core.errors import InputError, TampkitError, brief
from tampkit.world.bullet import pb
from tampkit.core.pose import Pose
from tampkit.world.replay import _dense, _Rebuilt

_BOX, _SPHERE, _CYLINDER, _MESH, _CAPSULE = pb.GEOM_BOX, pb.GEOM_SPHERE, pb.GEOM_CYLINDER, pb.GEOM_MESH, pb.GEOM_CAPSULE


@dataclass(frozen=True)
class VisualShape:
    """One visual shape of the robot: its geometry, colour and pose in its link's frame."""

    link: int
    kind: int                      # a pybullet GEOM_* constant
    dimensions: tuple[float, ...]  # pybullet's: box: full extents; sphere: (radius,); cylinder/capsule: (length, radius); mesh: scale
    mesh_file: str
    local: Pose
    color: tuple[int, int, int]


@dataclass
class Timeline:
    """The plan sampled into frames: robot visual poses, movable body poses and the step of each frame."""

    visuals: list[VisualShape]
    robot: np.ndarray                          # frames x visuals x 7 (x, y, z, qw, qx, qy, qz)
    bodies: dict[str, np.ndarray]              # movable body -> frames x 7
    step: list[int]                            # frame -> plan step index (-1: the initial state)
    first_frame: list[int] = field(default_factory=list)   # plan step -> its first frame
    stride: int = 1                            # one frame kept of every stride (a long plan is thinned)

    def __len__(self) -> int:
        return len(self.step)


def _wxyz(pose: Pose) -> list[float]:
    x, y, z, w = pose.orientation
    return [*pose.position, w, x, y, z]


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * max(0.0, min(1.0, float(v))))) for v in list(rgba)[:3])  # type: ignore[return-value]


# the most frames a timeline keeps: minutes of playback at 30 frames a second. Each frame holds the
# pose of every robot shape, so a longer plan is thinned (its steps' last frames always kept)
# rather than making the page, and the memory behind it, grow without bound.
MAX_FRAMES = 10_000


def _segments(traj: list):
    """(from, to) of each frame-making segment of a trajectory: its first waypoint, then each step."""
    return zip([traj[0]] + traj[:-1], traj)


def build_timeline(doc: dict, max_step: float = 0.04, max_frames: int = MAX_FRAMES) -> Timeline:
    """Sample the plan of a plan document into frames (no joint moving more than max_step radians between
    two), at most about max_frames of them: a longer plan keeps one frame of every few."""
    total = 1
    for step in doc["plan"]:
        traj = step.get("trajectory") or []
        total += sum(1 if a is b else sum(1 for _ in _dense(a, b, max_step)) for a, b in _segments(traj)) or 1
    stride = max(1, math.ceil(total / max_frames))
    world = _Rebuilt(doc)
    c = world.client
    try:
        visuals = []
        for v in pb.getVisualShapeData(world.robot, physicsClientId=c):
            visuals.append(VisualShape(int(v[1]), int(v[2]), tuple(float(d) for d in v[3]),
                                       v[4].decode() if isinstance(v[4], bytes) else str(v[4]),
                                       Pose(tuple(v[5]), tuple(v[6])), _rgb(v[7])))
        robot_doc = doc["scene"]["robot"]
        base = Pose(tuple(robot_doc["base_position"]), tuple(robot_doc["base_orientation"]))
        movable = sorted(world.movable)
        robot_frames, body_frames, steps = [], {b: [] for b in movable}, []
        poses = dict(world.initial_poses)

        def record(step: int) -> None:
            links = {}
            for vs in visuals:
                if vs.link not in links:
                    if vs.link == -1:
                        links[-1] = base
                    else:
                        s = pb.getLinkState(world.robot, vs.link, computeForwardKinematics=True, physicsClientId=c)
                        links[vs.link] = Pose(tuple(s[4]), tuple(s[5]))      # the URDF link frame
            robot_frames.append([_wxyz(links[vs.link] * vs.local) for vs in visuals])
            for b in movable:
                body_frames[b].append(_wxyz(poses[b]))
            steps.append(step)

        world.set_q(world.initial)
        record(-1)
        first = []
        seen = 0
        for i, step in enumerate(doc["plan"]):
            limits.check("building the viewer's timeline")
            traj = step.get("trajectory") or []
            attached = step.get("attached")
            grasp = Pose.from_json(step["grasp"]) if step.get("grasp") else None
            first.append(len(steps))
            if not traj:
                record(i)
                continue
            qs = [q for a, b in _segments(traj) for q in ([a] if a is b else _dense(a, b, max_step))]
            for k, q in enumerate(qs):
                seen += 1
                if seen % 256 == 0:
                    limits.check("building the viewer's timeline")
                if seen % stride and k != len(qs) - 1:
                    continue                   # thinned; a step's last frame is where it leaves the bodies
                world.set_q(q)
                if attached in poses and grasp is not None:
                    poses[attached] = world.ee_pose() * grasp      # carried: it follows the hand
                record(i)
    finally:
        world.close()
    return Timeline(visuals, np.asarray(robot_frames, dtype=float).reshape(len(steps), len(visuals), 7),
                    {b: np.asarray(f, dtype=float) for b, f in body_frames.items()}, steps, first, stride)


def _cylinder_mesh(radius: float, length: float, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder along z, centred on the origin (the URDF convention)."""
    a = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    top = np.column_stack([ring, np.full(segments, length / 2)])
    bottom = np.column_stack([ring, np.full(segments, -length / 2)])
    verts = np.vstack([top, bottom, [[0, 0, length / 2]], [[0, 0, -length / 2]]])
    faces = []
    for k in range(segments):
        n = (k + 1) % segments
        faces += [[k, segments + k, segments + n], [k, segments + n, n],
                  [2 * segments, k, n], [2 * segments + 1, segments + n, segments + k]]
    return verts.astype(np.float32), np.asarray(faces, dtype=np.uint32)


def _step_text(doc: dict, current: int) -> str:
    """The plan's steps as Markdown, the current one marked."""
    lines = []
    for i, s in enumerate(doc["plan"]):
        text = "(" + " ".join([s.get("action", s.get("kind", "?")), *s.get("args", [])]) + ")"
        lines.append(f"{i + 1}. **▶ {text}**" if i == current else f"{i + 1}. {text}")
    return "\n".join(lines) or "(no steps)"


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nobody listens on now."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


RESOLVE_TIMEOUT = 3.0      # seconds: a name service that does not answer (no network) must not hang `view`


def _resolve(host: str, port: int) -> list:
    """getaddrinfo for a listening socket, given up on after RESOLVE_TIMEOUT (it cannot be interrupted)."""
    answer: list = []

    def ask() -> None:
        try:
            answer.append(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE))
        except (OSError, UnicodeError, ValueError) as exc:
            answer.append(exc)

    t = threading.Thread(target=ask, name="tampkit-resolve", daemon=True)
    t.start()
    t.join(RESOLVE_TIMEOUT)
    if not answer:
        raise InputError(f"{brief(host)}: no answer from the name service within {RESOLVE_TIMEOUT:g} s; give an "
                         "IP address (127.0.0.1, 0.0.0.0)", source="--host")
    if isinstance(answer[0], BaseException):
        why = getattr(answer[0], "strerror", None) or str(answer[0]) or type(answer[0]).__name__
        raise InputError(f"{brief(host)}: not an address of this machine or a known host name ({why})",
                         source="--host")
    return answer[0]


def check_listen(host: str, port: int) -> None:
    """Refuse, as bad input naming --host or --port, an address this process cannot listen on.

    viser itself would move on to the next port when one cannot be had (so `--port 80` without
    the privilege quietly served elsewhere) and retries a host name it cannot resolve a thousand
    times; the address is therefore tried here first, with the same socket options.
    """
    if not host or len(host) > 253 or any(c.isspace() or not c.isprintable() for c in host):
        raise InputError(f"expected an IP address or a host name, got {brief(host)}", source="--host")
    infos = _resolve(host, port)
    for family, kind, proto, _, address in infos:
        with socket.socket(family, kind, proto) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                s.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                s.bind(address)
            except PermissionError:
                raise InputError(f"{port}: permission denied; ports below "
                                 f"{_unprivileged_start()} need root or the CAP_NET_BIND_SERVICE capability "
                                 "(use a port from 1024 up, e.g. --port 8080, or 0 for a free one)",
                                 source="--port") from None
            except OSError as exc:
                if exc.errno == errno.EADDRINUSE:
                    raise InputError(f"{port}: already in use on {host} (another viewer?); give another "
                                     "port, or --port 0 for a free one", source="--port") from None
                raise InputError(f"{brief(host)}: cannot listen there ({exc.strerror or exc}); give an address "
                                 "of this machine (127.0.0.1, 0.0.0.0)", source="--host") from None


def _unprivileged_start() -> int:
    try:
        return int(open("/proc/sys/net/ipv4/ip_unprivileged_port_start").read())
    except (OSError, ValueError):
        return 1024


class PlanViewer:
    """A viser server showing one plan document; show(frame) moves everything to a frame."""

    def __init__(self, doc: dict, host: str = "127.0.0.1", port: int = 8080, title: str = "plan",
                 fps: float = 30.0, timeline: Timeline | None = None):
        import viser

        self.doc = doc
        self.timeline = build_timeline(doc) if timeline is None else timeline
        self.fps = fps
        self.frame = 0
        self.playing = False
        self._lock = threading.RLock()
        self._closed = threading.Event()
        check_listen(host, port)
        if port == 0:
            port = free_port(host)
        try:
            self.server = viser.ViserServer(host=host, port=port, label=f"tampkit: {title}", verbose=False)
        except OSError as exc:
            raise InputError(f"cannot listen on {host}:{port} ({exc.strerror or exc})", source="--port") from None
        try:
            self.port = int(self.server.get_port())
            if self.port != port:          # taken meanwhile: viser moved on to another port
                raise InputError(f"{port}: already in use on {host}; give another port, or --port 0 for a "
                                 "free one", source="--port")
            self.host = host
            self._build_scene()
            self._build_gui(title)
            self.show(0)
        except BaseException:              # its server thread would keep the process alive
            self.server.stop()
            raise
        self._player = threading.Thread(target=self._play_loop, daemon=True)
        self._player.start()

    # -- the scene -----------------------------------------------------------------------------
    def _build_scene(self) -> None:
        sc = self.server.scene
        sc.set_up_direction("+z")
        sc.add_grid("/ground", width=4.0, height=4.0, cell_size=0.25, position=(0.0, 0.0, 0.0))
        scene = self.doc["scene"]
        self._body_nodes = {}          # movable box -> its handle (moved by show)
        for b in scene["bodies"]:
            color = _rgb(b.get("color") or ([0.8, 0.5, 0.2] if b.get("movable") else [0.6, 0.6, 0.6]))
            pose = Pose(tuple(b["position"]), tuple(b.get("orientation", (0, 0, 0, 1))))
            h = sc.add_box(f"/bodies/{b['name']}", color=color, dimensions=tuple(2 * v for v in b["half_extents"]),
                           position=tuple(pose.position), wxyz=tuple(_wxyz(pose)[3:]))
            if b["name"] in self.timeline.bodies:
                self._body_nodes[b["name"]] = h
        for g in scene.get("regions", []):
            he = g["half_extents"]
            sc.add_box(f"/regions/{g['name']}", color=(60, 160, 255), opacity=0.35,
                       dimensions=(2 * he[0], 2 * he[1], 0.002), position=(g["center"][0], g["center"][1],
                                                                          g["center"][2] + 0.0015))
        self._robot_handles = []
        for k, vs in enumerate(self.timeline.visuals):
            name = f"/robot/shape{k}"
            if vs.kind == _BOX:
                h = sc.add_box(name, color=vs.color, dimensions=tuple(vs.dimensions[:3]))
            elif vs.kind == _SPHERE:
                h = sc.add_icosphere(name, radius=vs.dimensions[0], color=vs.color)
            elif vs.kind in (_CYLINDER, _CAPSULE):        # a capsule is drawn without its end caps' rounding
                verts, faces = _cylinder_mesh(vs.dimensions[1], vs.dimensions[0])
                h = sc.add_mesh_simple(name, verts, faces, color=vs.color)
            elif vs.kind == _MESH and vs.mesh_file:
                import trimesh

                try:
                    mesh = trimesh.load(vs.mesh_file, force="mesh")
                except Exception as exc:   # trimesh raises many kinds; the URDF's asset is at fault
                    raise TampkitError(f"cannot load the robot mesh {vs.mesh_file} ({exc})") from None
                mesh.apply_scale(vs.dimensions[:3])
                h = sc.add_mesh_simple(name, np.asarray(mesh.vertices, np.float32),
                                       np.asarray(mesh.faces, np.uint32), color=vs.color)
            else:
                continue
            self._robot_handles.append((k, h))
        base = scene["robot"]["base_position"]
        movable = [b for b in scene["bodies"] if b.get("movable")] or scene["bodies"]
        cx = (base[0] + sum(b["position"][0] for b in movable) / len(movable)) / 2
        cy = (base[1] + sum(b["position"][1] for b in movable) / len(movable)) / 2
        target = (cx, cy, base[2] + 0.1)
        yaw, pitch, dist = math.radians(-35.0 - 90.0), math.radians(35.0), 1.7
        self.server.initial_camera.look_at = target
        self.server.initial_camera.position = (target[0] + dist * math.cos(pitch) * math.cos(yaw),
                                               target[1] + dist * math.cos(pitch) * math.sin(yaw),
                                               target[2] + dist * math.sin(pitch))

    # -- the panel -----------------------------------------------------------------------------
    def _build_gui(self, title: str) -> None:
        gui = self.server.gui
        p = self.doc.get("problem", {})
        gui.add_markdown(f"**{title}**: {p.get('domain', '?')}, {len(self.doc['plan'])} steps, "
                         f"{len(self.timeline)} frames")
        n = len(self.timeline)
        self.slider = gui.add_slider("frame", min=0, max=max(1, n - 1), step=1, initial_value=0)
        self.play_button = gui.add_button("Play")
        self.status = gui.add_markdown("")
        self.steps = gui.add_markdown(_step_text(self.doc, -1))

        @self.slider.on_update
        def _(event) -> None:
            self.show(int(self.slider.value))

        @self.play_button.on_click
        def _(event) -> None:
            self.set_playing(not self.playing)

    def set_playing(self, playing: bool) -> None:
        """Start or stop the playback."""
        self.playing = playing
        self.play_button.label = "Pause" if playing else "Play"

    def _play_loop(self) -> None:
        while not self._closed.is_set():
            time.sleep(1.0 / self.fps)
            if self.playing:
                nxt = (self.frame + 1) % len(self.timeline)
                self.slider.value = nxt       # the browser's slider follows
                self.show(nxt)

    def show(self, frame: int) -> None:
        """Put the robot, the boxes and the panel at a frame of the timeline."""
        tl = self.timeline
        frame = max(0, min(len(tl) - 1, int(frame)))
        with self._lock:
            changed_step = frame == 0 or tl.step[frame] != tl.step[self.frame]
            self.frame = frame
            with self.server.atomic():
                for k, h in self._robot_handles:
                    v = tl.robot[frame, k]
                    h.position, h.wxyz = tuple(v[:3]), tuple(v[3:])
                for b, h in self._body_nodes.items():
                    v = tl.bodies[b][frame]
                    h.position, h.wxyz = tuple(v[:3]), tuple(v[3:])
                step = tl.step[frame]
                total = len(self.doc["plan"])
                self.status.content = (f"frame {frame} of {len(tl) - 1}: " +
                                       ("initial state" if step < 0 else f"step {step + 1} of {total}"))
                if changed_step:
                    self.steps.content = _step_text(self.doc, step)

    def close(self) -> None:
        """Stop the playback thread and the server."""
        self._closed.set()
        self.server.stop()


def serve(doc: dict, host: str = "127.0.0.1", port: int = 8080, title: str = "plan",
          viewer: PlanViewer | None = None) -> None:
    """Serve the plan until Ctrl-C, printing the address (and how to reach it through SSH)."""
    if viewer is None:
        viewer = PlanViewer(doc, host, port, title)
    host = viewer.host
    shown = "localhost" if host in ("127.0.0.1", "0.0.0.0") else f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{viewer.port}"
    thinned = f", one of every {viewer.timeline.stride} kept" if viewer.timeline.stride > 1 else ""
    print(f"viewer: {url}  ({len(doc['plan'])} steps, {len(viewer.timeline)} frames{thinned}; Ctrl-C stops it)")
    print(f"on a remote machine: ssh -L {viewer.port}:localhost:{viewer.port} USER@HOST, then open "
          f"http://localhost:{viewer.port} here", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
