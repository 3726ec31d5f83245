"""Actuators for contact mode: one PD-controlled actuator on every wheel and arm joint.

A ROS model often lacks some: a joint whose <transmission> Drake ignores has
none, and no ROS transmission carries Drake's PD gains. Before the contact
plant is finalized, each planned joint without an actuator gets one (no effort
limit), and each actuator without gains takes robot.actuator_gains [p, d].
"""

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PdControllerGains


def complete_actuators(plant: MultibodyPlant, instance: ModelInstanceIndex, joint_names: list[str],
                       gains: dict[str, list[float]]) -> None:
    """Gives each of `joint_names` of model `instance` an actuator with PD gains.

    A joint without an actuator gets one (no effort limit); an actuator without
    gains takes those of `gains`. The model's own gains win; the gains are checked
    when the scenario is resolved.

    Args:
        plant: The plant, not yet finalized.
        instance: The robot's model instance.
        joint_names: The joints to give actuators (the wheel and arm joints).
        gains: Joint → [p, d]: N·m/rad and N·m·s/rad, or N/m and N·s/m.
    """
    actuators = [plant.get_joint_actuator(index) for index in plant.GetJointActuatorIndices()]
    for name in joint_names:
        joint = plant.GetJointByName(name, instance)
        driving = [actuator for actuator in actuators if actuator.joint().index() == joint.index()]
        if not driving:
            driving = [plant.AddJointActuator(f"{name}_actuator", joint)]
        for actuator in driving:
            if not actuator.has_controller() and name in gains:
                actuator.set_controller_gains(PdControllerGains(p=gains[name][0], d=gains[name][1]))
