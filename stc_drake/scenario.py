"""Scenarios: a robot, its initial state, a path and the planner's settings.

Read from YAML with Drake's `yaml_load_typed`: unknown keys fail with their
name, anything left out keeps the defaults below, which are the reference
robot and the paper's simulation 2 settings. Angles are in degrees here and
in radians everywhere else.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load, yaml_load_typed

from stc_drake.contact import SimulationConfig
from stc_drake.controller import ControllerConfig
from stc_drake.model import REFERENCE_ROBOT_URL, package_data_directory
from stc_drake.monitor import MonitorConfig
from stc_drake.path import PathConfig
from stc_drake.robot import RobotDescription
from stc_drake.validation import ScenarioError, check_yaml_against_schema


@dataclass
class Scenario:
    """One simulation.

    model_url: the robot file, `package://stc_drake/...` or a file path.
    initial_base_position: trunk origin (x_t, y_t) in the world (m).
    initial_heading_deg: θ_t (degrees). initial_arm_deg: arm joints (degrees).
    log_period: sample period of the logs (s).
    simulation: kinematic (the default) or on contact physics; see SimulationConfig.
    """

    model_url: str = REFERENCE_ROBOT_URL
    robot: RobotDescription = field(default_factory=RobotDescription)
    initial_base_position: list[float] = field(default_factory=lambda: [0.0, 0.0])
    initial_heading_deg: float = 0.0
    initial_arm_deg: list[float] = field(default_factory=lambda: [60.0, -30.0, -100.0])
    path: PathConfig = field(default_factory=PathConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    monitor: MonitorConfig = field(default_factory=MonitorConfig)
    log_period: float = 0.02
    simulation: SimulationConfig = field(default_factory=SimulationConfig)

    @property
    def end_time(self):
        """When a run ends (s): the path's end, and in contact mode the hold after it."""
        return self.path.duration + (self.simulation.hold if self.simulation.contact else 0.0)

    def initial_configuration(self):
        """q(0) = (x_t, y_t, θ_t, q_m…) in m and rad."""
        return np.concatenate([
            np.asarray(self.initial_base_position, dtype=float),
            [np.radians(self.initial_heading_deg)],
            np.radians(np.asarray(self.initial_arm_deg, dtype=float)),
        ])


def load_scenario(path, defaults=None):
    """Reads a scenario file; keys it leaves out come from `defaults` (a Scenario).

    Raises ScenarioError (a ValueError) naming the file and the offending key.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(f"scenario file '{path}': cannot be read ({error.strerror})") from None
    try:
        data = yaml_load(data=text) if text.strip() else None
    except Exception as error:  # the YAML parser's own error types
        raise ScenarioError(f"scenario file '{path}': not valid YAML: {_first_line(error)}") from None
    if data is None:  # nothing but comments: every key keeps its default
        data, text = {}, "{}"
    try:
        check_yaml_against_schema(data, Scenario)
    except ScenarioError as error:
        raise ScenarioError(f"scenario file '{path}': {error}") from None
    return yaml_load_typed(schema=Scenario, data=text, defaults=defaults or Scenario())


def _first_line(error):
    return " ".join(str(error).split())


def bundled_scenarios_directory():
    """The folder of the scenario files shipped with stc_drake (the paper's runs)."""
    return package_data_directory("scenarios", "diagrams")
