"""Joints the planner does not move, welded where the scenario holds them.

A robot's head or gripper joints take no part in the plan, but their links
weigh. Each held joint is replaced, before the plant is finalized, by a weld
between the same two frames at the held position, so that its links keep
their mass and place in every inverse-dynamics call and the planner's q̇_v
never sees it. Its actuators go with it.
"""

import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PrismaticJoint, RevoluteJoint, WeldJoint


def hold_joints(plant: MultibodyPlant, instance: ModelInstanceIndex, held: dict[str, float]) -> None:
    """Welds each joint named in `held` of model `instance` at its position.

    The joint's actuators are removed with it; the plant must not be finalized yet.

    Args:
        plant: The plant, not yet finalized.
        instance: The robot's model instance.
        held: Joint name → position: degrees for a revolute joint, metres for a prismatic one.

    Raises:
        ValueError: Naming a joint the model lacks, one of another kind than revolute or
            prismatic, or a position outside its limits.
    """
    for name, position in held.items():
        where = f"robot.held_joints.{name}"
        if not plant.HasJointNamed(name, instance):
            names = sorted(plant.get_joint(j).name() for j in plant.GetJointIndices(instance)
                           if plant.get_joint(j).num_velocities() == 1)
            raise ValueError(f"{where}: the model has no joint '{name}'; its moving joints are {', '.join(names)}")
        joint = plant.GetJointByName(name, instance)
        if isinstance(joint, RevoluteJoint):
            value, unit = math.radians(position), "°"
            pose = RigidTransform(AngleAxis(value, joint.revolute_axis()), np.zeros(3))
        elif isinstance(joint, PrismaticJoint):
            value, unit = float(position), " m"
            pose = RigidTransform(value * joint.translation_axis())
        else:
            raise ValueError(f"{where}: only revolute and prismatic joints can be held, '{name}' is "
                             f"a {joint.type_name()} joint")
        low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not low <= value <= high:
            shown = (lambda x: f"{math.degrees(x):.6g}°") if unit == "°" else (lambda x: f"{x:.6g} m")
            raise ValueError(f"{where}: {position:.6g}{unit} is outside the joint's limits "
                             f"[{shown(low)}, {shown(high)}]")
        for index in plant.GetJointActuatorIndices():  # by instance, it lists none before Finalize
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(name, parent, child, pose))
