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
