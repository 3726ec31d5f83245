"""The two sides of the wire as processes of their own: `stc-drake robot` (the contact robot
standing in for a real one, as Drake's hardware_sim does) and `stc-drake plan` (the planner,
paced at real time). Each is a Drake diagram on the scenario's `wire.bus`; in one process they
can share one `DrakeLcm("memq://")` and be advanced in turn.

The robot starts its clock at its first command: until then it stands braked and publishes its
status at the start every control period. The planner starts at that status and reads the
robot's clock off it: the times on the wire are the robot's, and the planner keeps the offset
between the two (`StatusReader`).
"""

import copy
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import FaultsConfig
from stc_drake.config.wire import NULL_LCM_URL
from stc_drake.errors import ScenarioError
from stc_drake.hardware.over_lcm import WireResult, publish_first_status
from stc_drake.hardware.robot_side import wire_delay_periods
from stc_drake.hardware.station import PlannerWire, add_planner_wire, add_robot_driver, lcm_bus
from stc_drake.hardware.timing import WireClock
from stc_drake.simulation.contact import deformable_warning_silenced, tipped_over
from stc_drake.simulation.diagram import StcDiagram
from stc_drake.simulation.faults import perturb_plant
from stc_drake.simulation.kinematic_robot import RobotPorts
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.run import SimulationResult, collect_result, run_to

ROBOT_SIGNALS = ("configuration", "wheel_angles", "normal_forces", "tilt", "joint_torques")


def check_process_url(url: str) -> None:
    """Raises ValueError for a URL that cannot join two processes: `memq://` (one process's)."""
    if url.startswith("memq://"):
        raise ValueError(f"--lcm: {url} stays inside one process; give a bus the other side can reach (for "
                         "example udpm://239.255.76.67:7667?ttl=0), or run both sides in one process with "
                         "stc-drake simulate --contact --over-lcm")


@dataclass
class RobotRun:
    """What the robot's side saw: its logged signals (`t`, and each of ROBOT_SIGNALS) every log
    period, whether it tipped, its CommandGuard's counts, the mean and largest age of the
    commands it applied (s) and the `delay_periods` that gives (`robot_side.wire_delay_periods`)."""

    t: np.ndarray
    signals: dict
    tipped: bool
    counts: dict
    command_age: tuple = (0.0, 0.0)
    delay_periods: int = 0

    def save(self, path: str | Path) -> None:
        """Writes the signals, `tipped` and the counts (`wire_robot_`-prefixed) to an npz file."""
        np.savez(path, t=self.t, tipped=self.tipped, **self.signals,
                 **{f"wire_robot_{name}": value for name, value in self.counts.items()},
                 wire_command_age_mean=self.command_age[0], wire_command_age_max=self.command_age[1],
                 wire_delay_periods=self.delay_periods)


class RobotProcess:
    """The contact robot of `scenario` driven over the wire (`add_robot_driver`), on `lcm` or on
    the scenario's `wire.bus` with `url` for its URL; `simulator` runs it."""

    def __init__(self, scenario: Scenario, *, lcm: DrakeLcmInterface | None = None, url: str | None = None):
        if not scenario.simulation.contact:
            raise ScenarioError("the robot's side runs the contact robot; set simulation.mode: contact (--contact)")
        resolved = resolve(scenario)
        self.scenario = resolved.scenario
        builder = DiagramBuilder()
        self.lcm = lcm if lcm is not None else lcm_bus(builder, self.scenario, url)
        self.driver = add_robot_driver(builder, self.scenario, resolved.robot, self.lcm)
        ports = self.driver.ports
        self._loggers = {name: LogVectorOutput(port, builder, self.scenario.log_period) for name, port in (
            ("configuration", ports.configuration), ("wheel_angles", ports.wheel_angles),
            *((name, ports.signals[name]) for name in ROBOT_SIGNALS[2:]))}
        self.polygon = resolved.robot.polygon
        self.diagram = builder.Build()
        with deformable_warning_silenced():
            context = self.diagram.CreateDefaultContext()
        plant = self.driver.plant
        perturb_plant(plant, plant.GetMyMutableContextFromRoot(context),
                      plant.GetBodyByName(self.scenario.robot.base_body).model_instance(),
                      self.scenario.robot.base_body, self.scenario.simulation.faults)
        self.simulator = Simulator(self.diagram, context)

    def publish_first_status(self) -> None:
        """Publishes the robot's status at the start, for a planner that waits for it."""
        publish_first_status(self.driver, self.lcm, self.scenario.wire.status_channel,
                             self.simulator.get_context())

    def wait_for_planner(self, timeout: float) -> None:
        """Publishes the status at the start every control period (wall clock) until the first
        command arrives.

        Raises:
            TimeoutError: If none arrives within `timeout` seconds.
        """
        arrived = [False]  # the bus keeps its handlers: this one only raises a flag

        def command_arrived(data: bytes) -> None:
            arrived[0] = True

        self.lcm.Subscribe(self.scenario.wire.command_channel, command_arrived)
        deadline = time.monotonic() + timeout
        period_ms = max(1, int(round(1e3 * self.scenario.controller.period)))
        while not arrived[0]:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no command on {self.scenario.wire.command_channel} within {timeout:g} s: "
                                   "is `stc-drake plan` running on the same bus?")
            self.publish_first_status()
            self.lcm.HandleSubscriptions(period_ms)

    def result(self) -> RobotRun:
        """The RobotRun so far."""
        context = self.simulator.get_context()
        logs = {name: logger.FindLog(context) for name, logger in self._loggers.items()}
        count = min(log.num_samples() for log in logs.values())
        signals = {name: log.data().T[:count].copy() for name, log in logs.items()}
        signals["tilt"] = signals["tilt"][:, 0]
        t = logs["configuration"].sample_times()[:count].copy()
        tipped = bool(count) and tipped_over(signals["tilt"], signals["normal_forces"][-1], self.polygon)
        guard = self.driver.guard
        guard_context = guard.GetMyContextFromRoot(context)
        ages = guard.command_ages(guard_context)
        return RobotRun(t=t, signals=signals, tipped=tipped, counts=guard.counts(guard_context), command_age=ages,
                        delay_periods=wire_delay_periods(ages[1], self.scenario.controller.period))


def planner_side_scenario(scenario: Scenario) -> Scenario:
    """The scenario as the planner's side runs it: the robot is across the wire, so the planner
    simulates none (kinematic mode, no faults of the robot's, which the planner is not told of)."""
    planner = copy.deepcopy(scenario)
    planner.simulation.mode = "kinematic"
    planner.simulation.faults = FaultsConfig()
    return planner


class StationOnly:
    """StcDiagram's `connect_robot` for the planner's side alone: the hardware station on `lcm`
    (or the scenario's `wire.bus` with `url`), with the wire faults of `faults` (those the
    planner's side meets: lost and late statuses)."""

    def __init__(self, faults: FaultsConfig, lcm: DrakeLcmInterface | None = None, url: str | None = None):
        self._faults, self.lcm, self._url = faults, lcm, url
        self.station: PlannerWire | None = None

    def __call__(self, builder, scenario, robot, planner):
        self.lcm = self.lcm if self.lcm is not None else lcm_bus(builder, scenario, self._url)
        with_faults = copy.deepcopy(scenario)
        with_faults.simulation.faults.wire = self._faults.wire
        self.station = add_planner_wire(builder, with_faults, robot, self.lcm)
        ports = self.station.ports
        for name in ("velocity_command", "acceleration", "status"):
            builder.Connect(planner.GetOutputPort(name), ports[name])
        if planner.HasInputPort("applied_command"):
            builder.Connect(ports["applied_command"], planner.GetInputPort("applied_command"))
        robot_ports = RobotPorts(configuration=ports["configuration"], velocity=ports["velocity"],
                                 wheel_angles=ports["wheel_angles"], signals={}, trunk_tilt=ports["trunk_tilt"])
        return robot_ports, None, None


@dataclass
class PlannerRun:
    """What the planner's side saw: its SimulationResult (of the robot as the statuses give it)
    and the wire's counts and timing (`WireResult`, without the robot's counts)."""

    result: SimulationResult
    wire: WireResult = field(repr=False)


class PlannerProcess:
    """The planner of `scenario` behind the hardware station (`StationOnly`), on `lcm` or on the
    scenario's `wire.bus` with `url` for its URL; `simulator` runs it to `end_time`, the
    robot's (the path and the hold)."""

    def __init__(self, scenario: Scenario, *, lcm: DrakeLcmInterface | None = None, url: str | None = None):
        self.end_time = scenario.path.duration + scenario.simulation.hold
        self._connect = StationOnly(scenario.simulation.faults, lcm, url)
        self.diagram = StcDiagram(planner_side_scenario(scenario), connect_robot=self._connect)
        self.scenario = self.diagram.scenario
        self.lcm = self._connect.lcm
        self.clock = WireClock(self.lcm, self.scenario.wire, self.scenario.controller.period, paced=True)
        self.simulator = Simulator(self.diagram)

    def result(self) -> PlannerRun:
        """The PlannerRun so far."""
        context = self.simulator.get_context()
        station = self._connect.station
        wire = WireResult(robot={}, planner_status=station.reader.counts(station.reader.GetMyContextFromRoot(context)),
                          planner_command=station.sender.counts(station.sender.GetMyContextFromRoot(context)),
                          latency=np.asarray(self.clock.latencies),
                          command_intervals=np.asarray(self.clock.command_intervals), timing=self.clock.figures())
        return PlannerRun(collect_result(self.diagram, context), wire)


def bus_url(scenario: Scenario, url: str | None) -> str:
    """The URL the process's bus takes: `url`, or the scenario's `wire.bus`'s; checked with
    `check_process_url`, and not `memq://null`."""
    url = url or scenario.lcm_buses[scenario.wire.bus].lcm_url
    if url == NULL_LCM_URL:
        raise ValueError(f"--lcm: the scenario's bus '{scenario.wire.bus}' is {NULL_LCM_URL}, which carries "
                         "nothing; give the bus, e.g. --lcm 'udpm://239.255.76.67:7667?ttl=0'")
    check_process_url(url)
    return url


def run_robot(scenario: Scenario, url: str | None = None, *, wait: float = 60.0,
              realtime_rate: float = 1.0) -> RobotRun:
    """The robot's side (module docstring) on `url`, until the scenario's end (the path and the
    hold), paced at `realtime_rate`; waits `wait` seconds for the planner's first command."""
    process = RobotProcess(scenario, url=bus_url(scenario, url))
    process.wait_for_planner(wait)
    process.simulator.set_target_realtime_rate(realtime_rate)
    process.simulator.AdvanceTo(process.scenario.end_time)
    return process.result()


def run_planner(scenario: Scenario, url: str | None = None, *, realtime_rate: float = 1.0) -> PlannerRun:
    """The planner's side (module docstring) on `url`, paced at `realtime_rate`, until the
    robot's end; it waits `wire.first_status_timeout` for the robot's first status."""
    process = PlannerProcess(scenario, url=bus_url(scenario, url))
    process.simulator.set_target_realtime_rate(realtime_rate)
    run_to(process.simulator, process.diagram, process.end_time)
    return process.result()
