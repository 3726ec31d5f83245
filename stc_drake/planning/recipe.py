"""The planner's recipe: the row families a ControllerConfig asks for, in the order of its rows.

With the stability conditions on: the ZMP's rows, the brake's rest, a declared push's static
room (`rows.push_energy`), and the ground's floor, traction and wheel motors; then the arm
joints' torques, where limited; then the obstacle dampers. A planner variant is another list (`StcQp(..., recipe=...)`).
"""

import numpy as np

from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.ground_forces import GroundContacts, GroundLimits
from stc_drake.planning.joint_box import JointBox
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.rows.obstacles import ObstacleRows
from stc_drake.planning.rows.push_energy import PushEnergyRows
from stc_drake.planning.rows.rest import RestRows
from stc_drake.planning.rows.uncertainty import PushBound, StateErrorBound, Uncertainty
from stc_drake.planning.rows.zmp import ZmpRows
from stc_drake.robots.payload import PAYLOAD_BODY
from stc_drake.robots.robot_model import RobotModel


def planner_uncertainty(robot: RobotModel, config: ControllerConfig, limits: JointBox) -> Uncertainty:
    """The Uncertainty of `config.uncertainty` for `robot` (a RobotModel): a push's and a state
    error's worst case over any command within one period's step of the last (`limits`' steps), a
    payload's models about the robot's own payload mass."""
    declared = config.uncertainty
    plant = robot.plant
    payload = plant.GetBodyByName(PAYLOAD_BODY).default_mass() if plant.HasBodyNamed(PAYLOAD_BODY) else 0.0
    steps = np.maximum(-limits.step_lower, limits.step_upper)
    push = PushBound(declared.push_force, steps) if declared.push_force else None
    state = None
    if declared.joint_angle_deg or declared.joint_position:
        arm = np.where(robot.arm_scenario_scale == 1.0, declared.joint_position, np.radians(declared.joint_angle_deg))
        state = StateErrorBound(np.concatenate([np.zeros(WHEEL_COUNT), arm]), steps)
    return Uncertainty(centre_of_mass=declared.centre_of_mass, push=push, payload_error=declared.payload_mass,
                       payload_mass=payload, state=state)


def planned_efforts(robot: RobotModel, config: ControllerConfig) -> np.ndarray:
    """The torque each entry of q̇_v may use in the plan (N·m, N; inf for none): what the feedback
    that tracks it does not need (`torque_reserve`), for a robot up to `mass_scale` heavier."""
    if not config.enforce_torque_limits:
        return np.full(robot.reduced_velocity_count, np.inf)
    return (1.0 - config.torque_reserve) / (1.0 + config.uncertainty.mass_scale) * robot.effort_limits()


def ground_limits(robot: RobotModel, config: ControllerConfig) -> GroundLimits:
    """What the ground and the wheel motors give the plan: a floor that a robot up to `mass_scale`
    lighter still keeps, the traction's μ, and the wheels' planned efforts."""
    traction = config.traction
    return GroundLimits(min_support_force=config.min_support_force / (1.0 - config.uncertainty.mass_scale),
                        friction=traction.friction if traction.enabled else None,
                        wheel_efforts=tuple(planned_efforts(robot, config)[:WHEEL_COUNT]),
                        wheel_radius=robot.geometry.wheel_radius)


def stc_recipe(robot: RobotModel, config: ControllerConfig, uncertainty: Uncertainty) -> tuple:
    """The row families of the planner of `config` for `robot` (module docstring).

    Args:
        robot: The RobotModel.
        config: The controller's settings.
        uncertainty: The Uncertainty the rows hold for (`planner_uncertainty`).

    Returns:
        The families, in the order of their rows.
    """
    polygon, families = robot.polygon, []
    if config.enforce_stc:
        contacts = GroundContacts.of(polygon, robot.geometry, config.traction.load_sharing)
        families += [ZmpRows(polygon, config.zmp_margin, uncertainty),
                     RestRows(polygon, config.static_margin, uncertainty)]
        if config.uncertainty.push.declared:
            families.append(PushEnergyRows(polygon, config.uncertainty.push, uncertainty))
        families.append(GroundForceRows(contacts, ground_limits(robot, config), uncertainty))
    if config.enforce_torque_limits:
        families.append(JointTorqueRows(planned_efforts(robot, config), uncertainty))
    families.append(ObstacleRows())
    return tuple(families)
