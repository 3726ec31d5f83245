"""The robot as the planner sees it, with two faces behind the same ports: a simulated robot, or
LCM messages to and from a real one (Drake's `MakeHardwareStation(..., hardware=True)` way).

    velocity_command, acceleration, status ─▶ station ─▶ configuration, velocity, wheel_angles,
                                                          trunk_tilt, applied_command

In simulation the station is the kinematic or contact robot of `stc_drake.simulation`. On
hardware it is a StatusReader behind an LcmSubscriberSystem and a CommandSender before an
LcmPublisherSystem (`planner_side`), on the scenario's `wire.bus` of its `lcm_buses`. The robot's
side of that wire, for a simulated robot standing in for the real one, is `add_robot_driver`.

In each control period [kΔt, (k+1)Δt) of a plant stepping every h (`simulation.time_step`),
on the wire: the status of the state at kΔt goes out at kΔt − h/2, the planner's station takes
it in at kΔt − h/4, the planner plans at kΔt, the station makes the command at kΔt + h/4 and
sends it at kΔt + h/2, and the robot takes it in at kΔt + 3h/4, before its step at kΔt + h: the
timing of the planner's own output in a run without a wire, so the wire adds no delay. The bus
is polled at kΔt − 3h/8 and kΔt + 5h/8, between each message's sending and its taking in (in
one process by a WirePump; in a process of its own, at real time, the LcmInterfaceSystem polls
as the simulation stops there).
"""

from dataclasses import dataclass

import numpy as np
from pydrake.lcm import DrakeLcm, DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.lcm import ApplyLcmBusConfig, LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import ConstantVectorSource, PassThrough, ZeroOrderHold

from stc_drake.config.scenario import Scenario
from stc_drake.config.wire import NULL_LCM_URL
from stc_drake.config.wire_checks import check_lcm_buses, check_wire_config, check_wire_faults
from stc_drake.errors import ScenarioError, scenario_error
from stc_drake.hardware.messages import ReadableCommand, ReadableStatus, robot_command, robot_status
from stc_drake.hardware.planner_side import CommandSender, StatusReader
from stc_drake.hardware.robot_side import CommandGuard, StatusSender
from stc_drake.planning.names import system_prefix
from stc_drake.planning.tilt import TILT_SIZE
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.contact_robot import build_contact_robot
from stc_drake.simulation.faults import perturb_plant
from stc_drake.simulation.kinematic_robot import RobotPorts, add_kinematic_robot
from stc_drake.simulation.resolve import resolve

STATION_INPUTS = ("velocity_command", "acceleration", "status")
STATION_OUTPUTS = ("configuration", "velocity", "wheel_angles", "trunk_tilt", "applied_command")


@dataclass(frozen=True)
class WireTiming:
    """When in each control period things happen on the wire, for a plant step h (s): each an
    offset into the period (s)."""

    period: float
    time_step: float

    @property
    def status_sent(self) -> float:
        return self.period - 0.5 * self.time_step

    @property
    def status_polled(self) -> float:
        return self.period - 0.375 * self.time_step

    @property
    def status_taken(self) -> float:
        return self.period - 0.25 * self.time_step

    @property
    def command_made(self) -> float:
        return 0.25 * self.time_step

    @property
    def command_sent(self) -> float:
        return 0.5 * self.time_step

    @property
    def command_polled(self) -> float:
        return 0.625 * self.time_step

    @property
    def command_taken(self) -> float:
        return 0.75 * self.time_step

    @classmethod
    def of(cls, scenario: Scenario) -> "WireTiming":
        return cls(float(scenario.controller.period), float(scenario.simulation.time_step))


def lcm_bus(builder: DiagramBuilder, scenario: Scenario, url: str | None = None) -> DrakeLcm:
    """The DrakeLcm of the scenario's `wire.bus` (`url` replacing its URL), pumped by an
    LcmInterfaceSystem in `builder` unless its URL is `memq://null`; the scenario's other
    `lcm_buses` are added to `builder` as well, by `ApplyLcmBusConfig`, and pumped there."""
    params = {name: DrakeLcmParams(lcm_url=bus.lcm_url, channel_suffix=bus.channel_suffix,
                                   defer_initialization=bus.defer_initialization)
              for name, bus in scenario.lcm_buses.items()}
    wire_params = params.pop(scenario.wire.bus)
    if url is not None:
        wire_params.lcm_url = url
    if params:
        ApplyLcmBusConfig(lcm_buses=params, builder=builder)
    lcm = DrakeLcm(wire_params)
    if wire_params.lcm_url != NULL_LCM_URL:
        builder.AddNamedSystem(f"lcm_{scenario.wire.bus}", LcmInterfaceSystem(lcm))
    return lcm


@dataclass
class PlannerWire:
    """The hardware face's systems in a builder: the StatusReader, the CommandSender and the
    planner-facing ports (`ports`, by the names of STATION_INPUTS and STATION_OUTPUTS)."""

    reader: StatusReader
    sender: CommandSender
    ports: dict


def add_planner_wire(builder: DiagramBuilder, scenario: Scenario, robot: RobotModel,
                     lcm: DrakeLcmInterface, *, name: str | None = None) -> PlannerWire:
    """Adds the planner's side of the wire on `lcm` to `builder`: the robot's status in, the
    planner's command out (module docstring); its subscriber waits up to
    `wire.first_status_timeout` for the robot's first status when the simulation starts. Its
    systems' names take the robot's `name` as a prefix, "NAME." (none for None)."""
    wire, timing, prefix = scenario.wire, WireTiming.of(scenario), system_prefix(name)
    subscriber = builder.AddNamedSystem(prefix + "status_subscriber", LcmSubscriberSystem.Make(
        wire.status_channel, ReadableStatus, lcm,
        wait_for_message_on_initialization_timeout=wire.first_status_timeout))
    reader = builder.AddNamedSystem(prefix + "status_reader", StatusReader(
        robot, timing.period, timing.status_taken, wire, scenario.simulation.faults.wire, timing.status_polled))
    sender = builder.AddNamedSystem(prefix + "command_sender",
                                    CommandSender(robot, timing.period, timing.command_made, wire))
    publisher = builder.AddNamedSystem(prefix + "command_publisher", LcmPublisherSystem.Make(
        wire.command_channel, robot_command, lcm, publish_period=timing.period, publish_offset=timing.command_sent))
    builder.Connect(subscriber.get_output_port(), reader.get_status_message_input_port())
    builder.Connect(reader.GetOutputPort("stamp"), sender.get_input("stamp"))
    builder.Connect(reader.GetOutputPort("joint_positions"), sender.get_input("joint_positions"))
    builder.Connect(reader.GetOutputPort("applied_velocity"), sender.get_input("applied_velocity"))
    builder.Connect(sender.GetOutputPort("command_message"), publisher.get_input_port())
    ports = {name: sender.get_input(name) for name in STATION_INPUTS}
    ports.update({name: reader.GetOutputPort(name) for name in STATION_OUTPUTS if name != "applied_command"})
    ports["applied_command"] = sender.GetOutputPort("applied_command")
    return PlannerWire(reader, sender, ports)


@dataclass
class RobotDriver:
    """The robot's side of the wire in a builder: the StatusSender, the CommandGuard, the status
    publisher, and the contact robot (`ports`, `plant`, `scene_graph`)."""

    sender: StatusSender
    guard: CommandGuard
    publisher: LcmPublisherSystem
    ports: RobotPorts
    plant: object
    scene_graph: object
    measurement: object = None  # the Measurement of a noisy or late state, or None


def add_robot_driver(builder: DiagramBuilder, scenario: Scenario, robot: RobotModel,
                     lcm: DrakeLcmInterface, *, name: str | None = None) -> RobotDriver:
    """Adds the scenario's contact robot, driven over the wire on `lcm` as Drake's hardware_sim
    drives its robots: it publishes the robot's measured state as `robot_status` and applies the
    `robot_command` messages that its CommandGuard lets through (module docstring), faults
    included. Its systems' names take the robot's `name` as a prefix, "NAME." (none for None)."""
    wire, timing, prefix = scenario.wire, WireTiming.of(scenario), system_prefix(name)
    subscriber = builder.AddNamedSystem(prefix + "command_subscriber", LcmSubscriberSystem.Make(
        wire.command_channel, ReadableCommand, lcm))
    guard = builder.AddNamedSystem(prefix + "command_guard", CommandGuard(
        robot, timing.period, timing.command_taken, scenario.simulation.faults.wire, wire.command_lifetime_periods,
        timing.command_polled))
    builder.Connect(subscriber.get_output_port(), guard.get_command_message_input_port())
    ports, plant, scene_graph = build_contact_robot(
        builder, scenario, robot, guard.get_velocity_command_output_port(), guard.get_acceleration_output_port(),
        name=name)
    sender = builder.AddNamedSystem(prefix + "status_sender", StatusSender(robot, timing.period))
    # The efforts of the plant's last step before the status, sampled as that step computes them.
    efforts = builder.AddNamedSystem(prefix + "measured_efforts", ZeroOrderHold(
        timing.period, robot.reduced_velocity_count, offset_sec=timing.period - timing.time_step))
    builder.Connect(ports.signals["joint_torques"], efforts.get_input_port())
    for name, port in (("configuration", ports.measured_configuration or ports.configuration),
                       ("velocity", ports.measured_velocity or ports.velocity),
                       ("wheel_angles", ports.wheel_angles), ("joint_torques", efforts.get_output_port()),
                       ("trunk_tilt", ports.trunk_tilt), ("applied_velocity", guard.get_velocity_command_output_port()),
                       ("driver_state", guard.GetOutputPort("driver_state"))):
        builder.Connect(port, sender.get_input(name))
    publisher = builder.AddNamedSystem(prefix + "status_publisher", LcmPublisherSystem.Make(
        wire.status_channel, robot_status, lcm, publish_period=timing.period, publish_offset=timing.status_sent))
    builder.Connect(sender.get_status_message_output_port(), publisher.get_input_port())
    measurement = ports.measured_configuration.get_system() if ports.measured_configuration is not None else None
    return RobotDriver(sender, guard, publisher, ports, plant, scene_graph, measurement)


class Station(Diagram):
    """The robot behind the planner's ports (module docstring): in simulation the scenario's
    kinematic or contact robot, on hardware LCM messages to and from a robot.

    Inputs `velocity_command`, `acceleration` and `status` (the planner's; in simulation the
    status is not used). Outputs `configuration` q and `velocity` q̇_v as measured, the
    `wheel_angles` (rad), the `trunk_tilt` (roll, pitch (rad), their rates (rad/s); zero for
    a kinematic robot) and `applied_command`, the rates the robot runs at (rad/s; in simulation
    the command itself), for the planner's input of that name. On hardware `hardware` holds
    the PlannerWire, in simulation `robot_ports` the simulated robot's RobotPorts (and
    `contact_plant` the contact plant: call `set_true_robot` on a new context for the faults'
    masses).

    .. pydrake_system::

        name: Station
        input_ports:
        - velocity_command
        - acceleration
        - status
        output_ports:
        - configuration
        - velocity
        - wheel_angles
        - trunk_tilt
        - applied_command
    """

    def __init__(self, scenario: Scenario, *, hardware: bool = False, lcm: DrakeLcmInterface | None = None,
                 robot: RobotModel | None = None):
        super().__init__()
        resolved = resolve(scenario) if robot is None else None  # every check, or those of the wire alone
        if robot is not None:
            try:
                check_lcm_buses(scenario.lcm_buses)
                check_wire_config(scenario.wire, scenario.lcm_buses)
                check_wire_faults(scenario.simulation.faults)
            except ValueError as error:
                raise scenario_error(error) from None
        robot = robot or resolved.robot
        builder = DiagramBuilder()
        self.hardware = self.robot_ports = self.contact_plant = None
        self._scenario = scenario
        if hardware:
            lcm = lcm if lcm is not None else lcm_bus(builder, scenario)
            self.hardware = add_planner_wire(builder, scenario, robot, lcm)
            ports = self.hardware.ports
            for name in STATION_INPUTS:
                builder.ExportInput(ports[name], name)
        else:
            if scenario.simulation.faults.wire.any:
                raise ScenarioError("simulation.faults.wire: the simulated face of a station has no wire to lose "
                                    "messages on; give hardware=True, or run over LCM")
            ports = self._add_simulated_robot(builder, scenario, robot, resolved)
        for name in STATION_OUTPUTS:
            builder.ExportOutput(ports[name], name)
        builder.BuildInto(self)

    def _add_simulated_robot(self, builder, scenario, robot, resolved):
        inputs = {name: builder.AddNamedSystem(f"{name}_in", PassThrough(size)) for name, size in (
            ("velocity_command", robot.reduced_velocity_count), ("acceleration", robot.reduced_velocity_count),
            ("status", 1))}
        for name, system in inputs.items():
            builder.ExportInput(system.get_input_port(), name)
        command, acceleration = (inputs[name].get_output_port() for name in ("velocity_command", "acceleration"))
        if scenario.simulation.contact:
            ports, self.contact_plant, _ = build_contact_robot(builder, scenario, robot, command, acceleration)
            tilt = ports.trunk_tilt
        else:
            q0 = (resolved.initial_configuration if resolved is not None
                  else scenario.initial_configuration(robot))
            ports, _, _ = add_kinematic_robot(builder, robot, None, q0, scenario.controller.period, command)
            tilt = builder.AddNamedSystem("level", ConstantVectorSource(np.zeros(TILT_SIZE))).get_output_port()
        self.robot_ports = ports
        return {"configuration": ports.measured_configuration or ports.configuration,
                "velocity": ports.measured_velocity or ports.velocity,
                "wheel_angles": ports.wheel_angles, "trunk_tilt": tilt, "applied_command": command}


    def set_true_robot(self, context: Context) -> None:
        """Gives the simulated contact plant in `context` (a context of this station, or of a
        diagram holding it) the true masses of simulation.faults, as `StcDiagram.set_true_robot`
        does; nothing on hardware or for a kinematic robot."""
        if self.contact_plant is None:
            return
        plant, base = self.contact_plant, self._scenario.robot.base_body
        perturb_plant(plant, plant.GetMyMutableContextFromRoot(context), plant.GetBodyByName(base).model_instance(),
                      base, self._scenario.simulation.faults)


def make_station(scenario: Scenario, *, hardware: bool = False, lcm: DrakeLcmInterface | None = None,
                 robot: RobotModel | None = None) -> Station:
    """The Station of `scenario`: its simulated robot, or with `hardware=True` the LCM wire to a
    robot on the scenario's `wire.bus` (or on `lcm`, a DrakeLcm pumped by the caller's diagram).

    Args:
        scenario: The Scenario.
        hardware: Whether the robot is on the other end of the wire.
        lcm: The bus, where the caller's diagram pumps it (as two sides in one process share one
            `DrakeLcm("memq://")`); without it the station adds its own from `lcm_buses`.
        robot: The planner's RobotModel (the scenario is resolved for one without it).

    Raises:
        ScenarioError: What cannot be run of the scenario.
        ValueError: For hardware on `memq://null`, which carries nothing.
    """
    if hardware and lcm is None and scenario.lcm_buses[scenario.wire.bus].lcm_url == NULL_LCM_URL:
        raise ValueError(f"lcm_buses.{scenario.wire.bus}.lcm_url is {NULL_LCM_URL}, which carries nothing: give "
                         "the robot's bus (for example udpm://239.255.76.67:7667?ttl=0)")
    return Station(scenario, hardware=hardware, lcm=lcm, robot=robot)

