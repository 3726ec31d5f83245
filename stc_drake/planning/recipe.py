"""The planner's recipe: the row families a ControllerConfig asks for, in the order of its rows.

`controller.planner` names the stability families (PLANNERS):

- `viable` (the default): the ZMP's rows over the period and the brake after it, the brake's
  rest and a declared push's static room (`rows.push_energy`);
- `one_step`: the paper's own STC, the ZMP δ inside at the period's end alone
  (ū ≤ −δ f_z): no brake certificate, no rest;
- `static`: quasi-static stability, the centre of mass δ inside at the period's end
  (`rows.static`);
- `none`: none, and no variance term in the cost (λ0 = 0): the paper's baseline.

Each planner with stability families also has the ground's floor, traction and wheel motors
(`controller.min_support_force`, `controller.traction`); every planner then has the arm
joints' torques, where limited (`controller.enforce_torque_limits`), and the obstacle dampers.
`controller.enforce_stc: false` takes the stability and ground families off any of them. A
planner of one's own is `module:function` (`custom_planner`); any other list of families
goes to `StcQp(..., recipe=...)`.
"""

import numpy as np

from stc_drake.config.functions import import_function
from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.ground_forces import GroundContacts, GroundLimits
from stc_drake.planning.joint_box import JointBox
from stc_drake.planning.linearisation import END
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.rows.obstacles import ObstacleRows
from stc_drake.planning.rows.push_energy import PushEnergyRows
from stc_drake.planning.rows.rest import RestRows
from stc_drake.planning.rows.static import StaticRows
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


def _viable(robot, config, uncertainty):
    families = [ZmpRows(robot.polygon, config.zmp_margin, uncertainty),
                RestRows(robot.polygon, config.static_margin, uncertainty)]
    if config.uncertainty.push.declared:
        families.append(PushEnergyRows(robot.polygon, config.uncertainty.push, uncertainty))
    return families


def _one_step(robot, config, uncertainty):
    return [ZmpRows(robot.polygon, config.zmp_margin, uncertainty, points=[END], keep_room=False)]


def _static(robot, config, uncertainty):
    return [StaticRows(robot.polygon, config.zmp_margin, uncertainty)]


# Each named planner's stability families (module docstring), in the order of PLANNER_NAMES.
PLANNERS = {"viable": _viable, "one_step": _one_step, "static": _static,
            "none": lambda robot, config, uncertainty: []}


def is_custom_planner(name: str) -> bool:
    """Whether `controller.planner` names a planner of one's own (`module:function`)."""
    return ":" in name


def custom_planner(name: str):
    """The function `module:function` of a planner of one's own: it adds a planner system to a
    DiagramBuilder, as `add_stc_planner` does, with its ports (`planner_ports.check_planner_ports`).

    Args:
        name: `module:function`, the module importable.

    Returns:
        The function.

    Raises:
        ValueError: Naming what cannot be imported or found.
    """
    try:
        return import_function(name)
    except ValueError as error:
        raise ValueError(f"controller.planner: '{name}': {error}") from None


def has_stability_rows(config: ControllerConfig) -> bool:
    """Whether the planner of `config` holds stability rows: a named planner other than `none`,
    with `enforce_stc` on."""
    return config.enforce_stc and config.planner in PLANNERS and config.planner != "none"


def has_variance_term(config: ControllerConfig) -> bool:
    """Whether the planner of `config` weighs the twists' variance in its cost (λ0 of eq. 14):
    every one but `none`, the paper's baseline."""
    return config.planner != "none"


def stc_recipe(robot: RobotModel, config: ControllerConfig, uncertainty: Uncertainty) -> tuple:
    """The row families of the planner of `config` for `robot` (module docstring).

    Args:
        robot: The RobotModel.
        config: The controller's settings.
        uncertainty: The Uncertainty the rows hold for (`planner_uncertainty`).

    Returns:
        The families, in the order of their rows.
    """
    families = []
    if has_stability_rows(config):
        contacts = GroundContacts.of(robot.polygon, robot.geometry, config.traction.load_sharing)
        families += PLANNERS[config.planner](robot, config, uncertainty)
        families.append(GroundForceRows(contacts, ground_limits(robot, config), uncertainty))
    if config.enforce_torque_limits:
        families.append(JointTorqueRows(planned_efforts(robot, config), uncertainty))
    families.append(ObstacleRows())
    return tuple(families)
