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


def check_contact_actuators(plant: MultibodyPlant, joints: list, gains: dict[str, list[float]]) -> None:
    """Raises ValueError for a planned joint that contact mode could not drive: one without
    exactly one actuator, or whose actuator would have no PD gains once `complete_actuators`
    has run with `gains`.

    Args:
        plant: a finalized plant of the robot's model, held joints welded (the planner's).
        joints: the wheel and arm joints (Drake joints of `plant`).
        gains: robot.actuator_gains, joint name → [p, d].

    Raises:
        ValueError: naming the joint, and how to give it an actuator or gains.
    """
    actuators = [plant.get_joint_actuator(index) for index in plant.GetJointActuatorIndices()]
    without_gains = []
    for joint in joints:
        driving = [actuator for actuator in actuators if actuator.joint().index() == joint.index()]
        if len(driving) > 1:
            raise ValueError(f"joint '{joint.name()}' needs one actuator for contact mode, the model has "
                             f"{len(driving)} (declare a <transmission> with <drake:controller_gains>)")
        if joint.name() not in gains and not (driving and driving[0].has_controller()):
            without_gains.append(joint.name())
    if len(without_gains) == 1:
        name = without_gains[0]
        raise ValueError(f"the actuator of joint '{name}' has no PD gains for contact mode "
                         "(add <drake:controller_gains p=... d=.../> to its <actuator>, or give "
                         f"robot.actuator_gains.{name}: [p, d])")
    if without_gains:
        named = ", ".join(f"'{name}'" for name in without_gains)
        raise ValueError(f"the actuators of joints {named} have no PD gains for contact mode "
                         "(add <drake:controller_gains p=... d=.../> to each <actuator>, or give "
                         f"robot.actuator_gains: {{{', '.join(f'{name}: [p, d]' for name in without_gains)}}})")
