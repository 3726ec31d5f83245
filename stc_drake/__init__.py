"""stc-drake: tip-over-safe on-line planning for differential-drive mobile manipulators.

The planner of Qiu et al., "On-line Planning of Nonholonomic Mobile
Manipulators Based on Stability Twist Constraint", as Drake systems.
"""

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import (
    ControllerConfig,
    DriftConfig,
    EstimatorConfig,
    MonitorConfig,
    ObstacleAvoidanceConfig,
    PathConfig,
    PushImpulseConfig,
    RecoveryConfig,
    TractionConfig,
    UncertaintyConfig,
)
from stc_drake.config.robot import ObstacleConfig, PayloadConfig, RobotDescription
from stc_drake.config.scenario import Scenario
from stc_drake.config.sensors import ImuNoiseConfig, StateNoiseConfig
from stc_drake.config.simulation import FaultsConfig, PushConfig, SimulationConfig
from stc_drake.config.wire import LcmBusConfig, OutageConfig, WireConfig, WireFaultsConfig
from stc_drake.errors import ModelWarning, ScenarioError, UnstableStartWarning, WireWarning
from stc_drake.geometry.differential_drive import DifferentialDriveGeometry, nonholonomic_constraint, nonholonomic_map
from stc_drake.geometry.support_polygon import SupportPolygon, stability_twists, zero_moment_point
from stc_drake.hardware.over_lcm import OverLcmRun, WireResult, simulate_over_lcm
from stc_drake.hardware.planner_side import CommandSender, StatusReader
from stc_drake.hardware.robot_side import CommandGuard, StatusSender
from stc_drake.hardware.station import Station, add_planner_wire, add_robot_driver, make_station
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.estimator import StateEstimator, add_state_estimator
from stc_drake.planning.ground_forces import GroundContacts
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.path import CosinePath, EndEffectorPathSource
from stc_drake.planning.planner import StcPlanner, add_stc_planner
from stc_drake.planning.planner_ports import StatusCounter, check_planner_ports
from stc_drake.planning.qp import RowBlock
from stc_drake.planning.recipe import stc_recipe
from stc_drake.planning.rows import Phase, RowFamily
from stc_drake.planning.stc_qp import ControllerStatus, StcQp, StcQpResult
from stc_drake.planning.workspace import Workspace
from stc_drake.robots.model_files import add_robot, load_robot, register_package
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.contact import contact_plant_config
from stc_drake.simulation.contact_robot import add_contact_robot
from stc_drake.simulation.diagram import StcDiagram, build_diagram
from stc_drake.simulation.imu import TrunkImu
from stc_drake.simulation.integrators import JointIntegrator, NonholonomicBase
from stc_drake.simulation.kinematic_robot import add_kinematic_robot
from stc_drake.simulation.resolve import ResolvedScenario, resolve
from stc_drake.simulation.run import SimulationResult, simulate

__all__ = [
    "CommandGuard", "CommandSender", "LcmBusConfig", "OutageConfig", "OverLcmRun", "Station", "StatusReader",
    "StatusSender", "WireConfig", "WireFaultsConfig", "WireResult", "WireWarning", "add_planner_wire",
    "add_robot_driver", "make_station", "simulate_over_lcm",
    "ControllerConfig", "ControllerStatus", "CosinePath", "DifferentialDriveGeometry", "DriftConfig",
    "EndEffectorPathSource", "EstimatorConfig", "FaultsConfig", "GroundContacts", "ImuNoiseConfig", "JointIntegrator",
    "ModelWarning",
    "MonitorConfig", "NonholonomicBase", "ObstacleAvoidanceConfig", "ObstacleConfig", "PathConfig", "PayloadConfig",
    "Phase", "PushConfig", "PushImpulseConfig", "RecoveryConfig", "ResolvedScenario", "RobotDescription",
    "RobotModel", "RowBlock", "RowFamily", "Scenario", "ScenarioError", "SimulationConfig", "SimulationResult",
    "StateEstimator", "StateNoiseConfig", "StatusCounter", "StcDiagram", "StcPlanner", "StcQp", "StcQpController",
    "StcQpResult", "SupportPolygon", "TractionConfig", "TrunkImu", "UncertaintyConfig", "UnstableStartWarning",
    "Workspace", "ZmpMonitor", "add_contact_robot", "add_kinematic_robot", "add_robot", "add_state_estimator",
    "add_stc_planner", "build_diagram", "check_planner_ports", "contact_plant_config", "load_robot", "load_scenario",
    "nonholonomic_constraint", "nonholonomic_map", "register_package", "resolve", "simulate", "stability_twists",
    "stc_recipe", "zero_moment_point",
]
