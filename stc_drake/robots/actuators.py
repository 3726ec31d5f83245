"""Actuators for contact mode: one PD-controlled actuator on every wheel and arm joint.

A ROS model often lacks some: a joint whose <transmission> Drake ignores has
none, and no ROS transmission carries Drake's PD gains. Before the contact
plant is finalized, each planned joint without an actuator gets one (no effort
limit), and each actuator without gains takes robot.actuator_gains [p, d].
"""

import math

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PdControllerGains


def check_actuator_gains(gains: dict[str, list[float]], joint_names: list[str]) -> None:
    """Raises ValueError naming an entry of robot.actuator_gains that is no planned joint's, or
    not [p, d] with p > 0 and d ≥ 0."""
    for name, pair in gains.items():
        if name not in joint_names:
            raise ValueError(f"robot.actuator_gains.{name}: not a wheel or arm joint of the robot "
                             f"({', '.join(joint_names)})")
        if len(pair) != 2 or not all(math.isfinite(g) and g >= 0 for g in pair) or pair[0] == 0:
            raise ValueError(f"robot.actuator_gains.{name}: needs [p, d] with p > 0 and d ≥ 0, got {pair}")


def complete_actuators(plant: MultibodyPlant, instance: ModelInstanceIndex, joint_names: list[str],
                       gains: dict[str, list[float]]) -> None:
    """Gives each of `joint_names` of model `instance` an actuator with PD gains, from `gains`
    (joint → [p, d]: N·m/rad and N·m·s/rad, or N/m and N·s/m) where the model has none; the
    model's own gains win. Raises ValueError for bad gains (`check_actuator_gains`)."""
    check_actuator_gains(gains, joint_names)
    actuators = [plant.get_joint_actuator(index) for index in plant.GetJointActuatorIndices()]
    for name in joint_names:
        joint = plant.GetJointByName(name, instance)
        driving = [actuator for actuator in actuators if actuator.joint().index() == joint.index()]
        if not driving:
            driving = [plant.AddJointActuator(f"{name}_actuator", joint)]
        for actuator in driving:
            if not actuator.has_controller() and name in gains:
                actuator.set_controller_gains(PdControllerGains(p=gains[name][0], d=gains[name][1]))
