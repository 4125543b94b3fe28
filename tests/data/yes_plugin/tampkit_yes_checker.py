"""A hostile refiner for the soundness tests: it answers "feasible" to every step without moving the robot.

mode "given": the trajectory it was given (the state's configuration alone) and a grasp of the
    known kinds; mode "cheat": a grasp that holds the body wherever it stands relative to the hand
    (so "the hand is at the body" holds by construction); mode "none": no grasp at all.
A sound final check refuses every plan it makes.
"""
import pybullet as pb

from tampkit.feasibility.protocol import CheckerSpec, FeasibilityResult, Grasp
from tampkit.motion.grasps import grasp_candidates
from tampkit.plugins import hookimpl
from tampkit.world.pose import Pose


class YesToEverything:
    name, refines = "yes", True

    def __init__(self, context):
        self.scene, self.mode = context.scene, str(context.settings["mode"])
        r = self.scene.robot
        self.client = pb.connect(pb.DIRECT)
        self.robot = pb.loadURDF(str(r.urdf), r.base_pose.position, r.base_pose.orientation, useFixedBase=True,
                                 physicsClientId=self.client)
        info = [pb.getJointInfo(self.robot, j, physicsClientId=self.client)
                for j in range(pb.getNumJoints(self.robot, physicsClientId=self.client))]
        self.joints = [next(i[0] for i in info if i[1].decode() == n) for n in r.joints]
        self.ee = next(i[0] for i in info if i[12].decode() == r.end_effector_link)

    def _ee(self, q):
        for j, v in zip(self.joints, q):
            pb.resetJointState(self.robot, j, v, physicsClientId=self.client)
        s = pb.getLinkState(self.robot, self.ee, computeForwardKinematics=True, physicsClientId=self.client)
        return Pose(tuple(s[4]), tuple(s[5]))

    def check(self, query):
        q0 = list(query.state.configuration)
        if query.kind == "pick":
            if self.mode == "none":
                grasp = None
            elif self.mode == "cheat":
                grasp = Grasp(query.direction, self._ee(q0).inverse() * query.target_pose)
            else:
                he = self.scene.body(query.body).half_extents
                grasp = grasp_candidates(he, query.direction)[0].grasp
            return FeasibilityResult(True, self.name, trajectory=[q0], grasp=grasp)
        return FeasibilityResult(True, self.name, trajectory=[q0], attached=query.body, grasp=query.state.grasp)

    def close(self):
        pb.disconnect(physicsClientId=self.client)


@hookimpl
def tampkit_register_checkers():
    return [CheckerSpec("yes", YesToEverything, refines=True, defaults={"mode": "given"},
                        description="test only: feasible to everything, the robot never moves")]
