"""Robots shipped with tampkit, by name (a scene's robot.urdf may name one or give a path)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

ASSETS = Path(__file__).resolve().parent / "assets"


@dataclass(frozen=True)
class RobotModel:
    """A shipped robot: URDF file, controlled joints, end-effector link, home configuration."""

    name: str
    urdf: str
    joints: tuple[str, ...]
    end_effector_link: str
    home_configuration: tuple[float, ...]


ROBOTS: dict[str, RobotModel] = {}


def known_robot(name: str) -> RobotModel | None:
    """The shipped robot called name, or None."""
    return ROBOTS.get(name)


# A KUKA LBR iiwa 7 with a Franka-like parallel gripper, all primitive shapes (assets/iiwa_gripper.urdf).
# Home: the hand 0.45 m above the table, 0.4 m in front of the base, pointing down.
ROBOTS["iiwa_gripper"] = RobotModel(
    name="iiwa_gripper",
    urdf=str(ASSETS / "iiwa_gripper.urdf"),
    joints=tuple(f"lbr_iiwa_joint_{i}" for i in range(1, 8)),
    end_effector_link="tool",
    home_configuration=(0.0, 0.03, 0.0, -1.78, 0.0, 1.33, 0.0),
)


# Bounds on a robot file, checked before pybullet reads it. pybullet's URDF importer takes time
# that grows faster than the number of links, and it cannot be interrupted (it is C code): a file
# of tens of thousands of links takes minutes or crashes the process. Its joint-state queries fail
# once a body has 128 degrees of freedom. Real robots, hands and mobile bases included, are far
# inside these bounds.
MAX_URDF_BYTES = 16 * 2**20
MAX_URDF_LINKS = 256
MAX_URDF_DOF = 100
_DOF = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "spherical": 4, "floating": 7}


def urdf_bound_fault(path: str | Path) -> str | None:
    """Why a robot file is too big for the simulator (size, links, moving joints), or None.

    The file is read as a stream and given up on at the first bound it passes, so the check
    itself is bounded whatever the file holds. A file that is not XML is left to the callers'
    own checks (None here).
    """
    import xml.etree.ElementTree as ET

    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError:
        return None
    if size > MAX_URDF_BYTES:
        return (f"the robot file is {size / 2**20:.1f} MB, more than the {MAX_URDF_BYTES // 2**20} MB a "
                "robot file may have")
    links = dof = depth = 0
    try:
        with p.open("rb") as f:
            for event, elem in ET.iterparse(f, events=("start", "end")):
                if event == "end":
                    depth -= 1
                    if depth == 1:
                        elem.clear()             # what has been counted is not kept
                    continue
                depth += 1
                if depth != 2:                   # only <robot>'s own children (not a transmission's <joint>)
                    continue
                if elem.tag == "link":
                    links += 1
                    if links > MAX_URDF_LINKS:
                        return (f"the robot has more than {MAX_URDF_LINKS} links, the most tampkit gives pybullet "
                                "(its loader slows down steeply with more, and cannot be interrupted)")
                elif elem.tag == "joint":
                    dof += _DOF.get(str(elem.get("type", "")).strip(), 0)
                    if dof > MAX_URDF_DOF:
                        return (f"the robot has more than {MAX_URDF_DOF} degrees of freedom in its moving "
                                "joints, the most tampkit gives pybullet (whose joint queries fail from 128)")
    except (ET.ParseError, OSError, UnicodeDecodeError, ValueError):
        return None
    return None
