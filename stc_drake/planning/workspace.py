"""What a planner overwrites every period, one per context.

A `Workspace` holds a plant context to linearise in, one of the robot's plant copies (for the
velocity products' rate in one call), the memoised facts of the obstacle shapes, and the
programs the planner solves: each laid out at the first period of its shape and rewritten in
place after (`Qp.write`), with DAQP's workspace on it started from the last solve's active set.
A system keeps one per context in a cache entry (`Scratch`), as Drake's C++
differential-IK integrator keeps its robot context, so that two contexts never share numbers.
"""

from stc_drake.planning.qp import Qp, block_shapes
from stc_drake.planning.solvers import Program
from stc_drake.robots.robot_model import RobotModel

MAIN, RELAXED, STOP, PLAIN_STOP, LEAST_TIPPING = "main", "relaxed", "stop", "plain stop", "least tipping"
RECOVER = "recover"


class Workspace:
    """A planner's scratch values for one context (module docstring).

    Args:
        robot: The RobotModel.

    Attributes:
        plant_context: A context of the robot's plant.
        copies_context: A context of the robot's `copies`, or None without copies.
        shape_facts: What the geometry query's model says of each shape (`clearance`).
        last: The Program of each kind (MAIN, RELAXED, …) last written.
    """

    def __init__(self, robot: RobotModel):
        self._robot = robot
        self.plant_context = robot.plant.CreateDefaultContext()
        self.copies_context = None if robot.copies is None else robot.copies.plant.CreateDefaultContext()
        self.shape_facts = {}
        self.last = {}
        self._programs = {}

    def program(self, kind: str, hessian, gradient, lower, upper, blocks, task=None, *,
                slacks: bool = False) -> Program:
        """The Program of `kind` for blocks of this shape, holding these numbers (`Qp`'s arguments).

        Returns:
            The Program: laid out when this kind first meets this shape, rewritten in place after.
        """
        key = (kind, block_shapes(blocks, slacks), task is not None)
        program = self._programs.get(key)
        if program is None:
            program = self._programs[key] = Program(Qp(hessian, gradient, lower, upper, blocks, task, slacks=slacks))
        else:
            program.qp.write(hessian, gradient, lower, upper, blocks, task)
        self.last[kind] = program
        return program

    def __deepcopy__(self, memo):
        # A context cloned is a fresh one: programs carry no numbers from one period to the next
        # but where DAQP starts, which a fresh workspace starts from scratch.
        return Workspace(self._robot)
