"""Generate gripper problems with N balls between two rooms (the classic long-plan benchmark).

All balls start in room a and must go to room b; the robot has two grippers, so the optimal plan
has 4N/2 pick/drop actions and N-1 moves (N even): 17 steps for 6 balls, 23 for 8, 29 for 10.
The domain is domains/classical/gripper/domain.pddl.

    python benchmarks/gen_gripper.py OUT_DIR --balls 8

writes OUT_DIR/domain.pddl and OUT_DIR/problem.pddl; ``generate(out_dir, balls)`` does the same
from Python and returns both paths.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

DOMAIN = Path(__file__).resolve().parent.parent / "domains" / "classical" / "gripper" / "domain.pddl"


def optimal_length(balls: int) -> int:
    """Length of a shortest plan for `balls` balls (two grippers, one trip per pair)."""
    trips = (balls + 1) // 2
    return 2 * balls + 2 * trips - 1


def problem_pddl(balls: int) -> str:
    """The problem text for `balls` balls."""
    names = " ".join(f"ball{i}" for i in range(1, balls + 1))
    init = " ".join(f"(ball-at ball{i} rooma)" for i in range(1, balls + 1))
    goal = " ".join(f"(ball-at ball{i} roomb)" for i in range(1, balls + 1))
    return (f"(define (problem gripper-{balls})\n  (:domain gripper)\n"
            f"  (:objects rooma roomb - room {names} - ball left right - gripper)\n"
            f"  (:init (robot-at rooma) (free left) (free right) {init})\n"
            f"  (:goal (and {goal})))\n")


def generate(out_dir: str | Path, balls: int) -> tuple[Path, Path]:
    """Write domain.pddl and problem.pddl for `balls` balls into out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(DOMAIN, out / "domain.pddl")
    (out / "problem.pddl").write_text(problem_pddl(balls))
    return out / "domain.pddl", out / "problem.pddl"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--balls", type=int, default=8)
    args = ap.parse_args(argv)
    d, p = generate(args.out_dir, args.balls)
    print(d, p, sep="\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
