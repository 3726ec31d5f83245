"""Scenarios: a robot, its initial state, a path and the planner's settings.

Read from YAML with Drake's `yaml_load_typed`: unknown keys fail with their
name, anything left out keeps the defaults below, which are the reference
robot and the paper's simulation 2 settings. Angles are in degrees here and
in radians everywhere else.
"""

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stc_drake.config.data_files import REFERENCE_ROBOT_URL
from stc_drake.config.planner import ControllerConfig, MonitorConfig, PathConfig
from stc_drake.config.robot import ObstacleConfig, PayloadConfig, RobotDescription
from stc_drake.config.simulation import SimulationConfig
from stc_drake.config.wire import DEFAULT_BUS, LcmBusConfig, WireConfig


@dataclass
class Scenario:
    """One simulation.

    Attributes:
        model_url: The robot file, a `package://NAME/...` URL or a file path.
        packages: Package folders (NAME → path) for `package://` URLs; stc_drake's own and
            those installed from PyPI (example-robot-data) are found without it.
        robot: Where the robot's pieces are in the model (RobotDescription).
        initial_base_position: Trunk origin (x_t, y_t) in the world (m).
        initial_heading_deg: θ_t (degrees).
        initial_arm_deg: Arm joints (degrees, but metres for a prismatic joint such as a
            torso lift).
        path: The end-effector path (PathConfig).
        controller: The STC-QP controller's parameters (ControllerConfig).
        monitor: The ZMP monitor's settings (MonitorConfig).
        log_period: Sample period of the logs (s).
        simulation: Kinematic (the default) or on contact physics; see SimulationConfig.
        payload: A load welded to the end-effector frame (PayloadConfig; mass 0 is none).
        external_force: A constant force on the end effector at its origin, world frame (N).
        obstacles: Anchored shapes the planner keeps clear of (ObstacleConfig).
        lcm_buses: The LCM buses by name (LcmBusConfig); `default` is `memq://null`, which
            carries nothing, so that a simulation never touches the network.
        wire: The planner's wire to a robot over them (WireConfig).
    """

    model_url: str = REFERENCE_ROBOT_URL
    packages: dict[str, str] = field(default_factory=dict)
    robot: RobotDescription = field(default_factory=RobotDescription)
    initial_base_position: list[float] = field(default_factory=lambda: [0.0, 0.0])
    initial_heading_deg: float = 0.0
    initial_arm_deg: list[float] = field(default_factory=lambda: [60.0, -30.0, -100.0])
    path: PathConfig = field(default_factory=PathConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    monitor: MonitorConfig = field(default_factory=MonitorConfig)
    log_period: float = 0.02
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    external_force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    obstacles: list[ObstacleConfig] = field(default_factory=list)
    lcm_buses: dict[str, LcmBusConfig] = field(default_factory=lambda: {DEFAULT_BUS: LcmBusConfig()})
    wire: WireConfig = field(default_factory=WireConfig)

    @property
    def end_time(self) -> float:
        """When a run ends (s): the path's end, and in contact mode the hold after it."""
        return self.path.duration + (self.simulation.hold if self.simulation.contact else 0.0)

    def initial_configuration(self, robot: Any | None = None) -> np.ndarray:
        """q(0) = (x_t, y_t, θ_t, q_m…) in m and rad.

        Args:
            robot: A RobotModel, to convert the arm joints to their units (m for a
                prismatic joint); without it every arm joint is taken in degrees.

        Returns:
            q(0).
        """
        arm = np.asarray(self.initial_arm_deg, dtype=float)
        return np.concatenate([
            np.asarray(self.initial_base_position, dtype=float),
            [np.radians(self.initial_heading_deg)],
            np.radians(arm) if robot is None else robot.arm_positions_from_scenario(arm),
        ])
