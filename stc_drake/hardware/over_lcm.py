"""A contact run with the planner and the robot talking over LCM in one process: the robot's
driver and the planner's hardware station on one `DrakeLcm("memq://")` (two such buses do not
see each other), in one diagram and one simulator, so that the wire's path is run end to end.

In one process the messages go out at known times, so a WirePump hands them over just after
each is sent, where an LcmInterfaceSystem (as the two processes have) polls the bus at every
plant step.
"""

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcm, DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from stc_drake.config.scenario import Scenario
from stc_drake.config.wire import NULL_LCM_URL
from stc_drake.errors import ScenarioError
from stc_drake.hardware.planner_side import READER_COUNTS, SENDER_COUNTS
from stc_drake.hardware.robot_side import GUARD_COUNTS, wire_delay_periods
from stc_drake.hardware.station import (
    PlannerWire,
    RobotDriver,
    WireTiming,
    add_planner_wire,
    add_robot_driver,
    lcm_bus,
)
from stc_drake.hardware.timing import WireClock
from stc_drake.robots.robot_model import RobotModel
from stc_drake.simulation.diagram import StcDiagram
from stc_drake.simulation.kinematic_robot import RobotPorts
from stc_drake.simulation.run import SimulationResult, collect_result, run_diagram

IN_PROCESS_URL = "memq://"


def publish_first_status(driver: RobotDriver, lcm: DrakeLcmInterface, channel: str, context) -> None:
    """Publishes the robot's status at the start (t = 0 in the diagram's `context`), which the
    planner's station waits for as it starts: the state as the robot's Measurement gives it once
    initialized (a late state's line of measurements filled), on a copy of `context`."""
    start = context.Clone()
    if driver.measurement is not None:
        driver.measurement.ExecuteInitializationEvents(driver.measurement.GetMyMutableContextFromRoot(start))
    sender_context = driver.sender.GetMyContextFromRoot(start)
    lcm.Publish(channel, driver.sender.get_status_message_output_port().Eval(sender_context).encode())


class WirePump(LeafSystem):
    """Hands the messages on `lcm` to its subscribers an eighth of a plant step after each is
    sent (`station.WireTiming`): after the status at kΔt − h/2 and the command at kΔt + h/2,
    before the station and the robot take them in at kΔt − h/4 and kΔt + 3h/4.

    Args:
        lcm: The bus, a DrakeLcm.
        timing: The WireTiming of the run.
    """

    def __init__(self, lcm: DrakeLcmInterface, timing: WireTiming):
        super().__init__()
        self._lcm = lcm
        for polled in (timing.status_polled, timing.command_polled):
            self.DeclarePeriodicPublishEvent(timing.period, polled, self._pump)

    def _pump(self, context) -> EventStatus:
        self._lcm.HandleSubscriptions(0)
        return EventStatus.Succeeded()


class LcmWire:
    """StcDiagram's `connect_robot` over LCM: the contact robot with its driver
    (`add_robot_driver`) and the planner's station (`add_planner_wire`) on one bus of the
    scenario's `lcm_buses` (its URL replaced by `url`).

    Attributes, once connected: lcm (the bus), driver (RobotDriver), station (PlannerWire), and
    `loggers`, every control period, of the rates the robot's guard runs the joints at
    (`robot_rates`), its `driver_state` and the ControllerStatus of the command last sent
    (`sent_status`).
    """

    def __init__(self, url: str = IN_PROCESS_URL):
        self.url = url  # a memq:// bus is pumped by a WirePump, any other by an LcmInterfaceSystem
        self.lcm: DrakeLcmInterface | None = None
        self.driver: RobotDriver | None = None
        self.station: PlannerWire | None = None
        self.loggers: dict = {}

    def __call__(self, builder: DiagramBuilder, scenario: Scenario, robot: RobotModel, planner):
        if self.url.startswith("memq://") and self.url != NULL_LCM_URL:
            bus = scenario.lcm_buses[scenario.wire.bus]
            self.lcm = DrakeLcm(DrakeLcmParams(lcm_url=self.url, channel_suffix=bus.channel_suffix))
            builder.AddNamedSystem("wire_pump", WirePump(self.lcm, WireTiming.of(scenario)))
        else:
            self.lcm = lcm_bus(builder, scenario, url=self.url)
        self.driver = add_robot_driver(builder, scenario, robot, self.lcm)
        self.station = add_planner_wire(builder, scenario, robot, self.lcm)
        for name in ("velocity_command", "acceleration", "status"):
            builder.Connect(planner.GetOutputPort(name), self.station.ports[name])
        if planner.HasInputPort("applied_command"):
            builder.Connect(self.station.ports["applied_command"], planner.GetInputPort("applied_command"))
        period = self.period = scenario.controller.period
        self.loggers = {name: LogVectorOutput(port, builder, period) for name, port in (
            ("robot_rates", self.driver.guard.get_velocity_command_output_port()),
            ("driver_state", self.driver.guard.GetOutputPort("driver_state")),
            ("sent_status", self.station.sender.GetOutputPort("sent_status")))}
        robot_ports = self.driver.ports
        ports = RobotPorts(
            configuration=robot_ports.configuration, velocity=robot_ports.velocity,
            wheel_angles=robot_ports.wheel_angles, signals=robot_ports.signals,
            measured_configuration=self.station.ports["configuration"],
            measured_velocity=self.station.ports["velocity"], trunk_tilt=self.station.ports["trunk_tilt"])
        return ports, self.driver.plant, self.driver.scene_graph


@dataclass
class WireResult:
    """What happened on the wire in a run.

    Attributes:
        robot: The robot's CommandGuard counts (`robot_side.GUARD_COUNTS`).
        planner_status: The planner's StatusReader counts (`planner_side.READER_COUNTS`).
        planner_command: Its CommandSender counts (`planner_side.SENDER_COUNTS`).
        latency: Wall-clock seconds from each status's arrival to its command's.
        command_intervals: Wall-clock seconds between successive commands.
        timing: `WireClock.figures` of them.
        command_age: The mean and the largest age of the commands the robot applied (s): how long
            after the state they answer it took them in; (0, 0) where the robot's side is elsewhere.
        delay_periods: The `controller.estimator.delay_periods` that age gives
            (`robot_side.wire_delay_periods`).
        logs: Every control period (`t`, s): the rates the robot's guard runs the joints at
            (`robot_rates`, rad/s), its `driver_state` (messages.APPLYING, HOLDING, BRAKING) and the
            ControllerStatus of the command last sent (`sent_status`); empty where not logged.
    """

    robot: dict
    planner_status: dict
    planner_command: dict
    latency: np.ndarray
    command_intervals: np.ndarray
    timing: dict = field(default_factory=dict)
    command_age: tuple = (0.0, 0.0)
    delay_periods: int = 0
    logs: dict = field(default_factory=dict)

    def arrays(self) -> dict:
        """The counts and times as npz entries, `wire_`-prefixed."""
        counts = {f"wire_robot_{name}": value for name, value in self.robot.items()}
        counts.update({f"wire_status_{name}": value for name, value in self.planner_status.items()})
        counts.update({f"wire_command_{name}": value for name, value in self.planner_command.items()})
        timing = {f"wire_{figure}_{key}": value for figure in ("latency", "jitter") if figure in self.timing
                  for key, value in self.timing[figure].items()}
        return {**counts, **timing, "wire_deadlines_missed": self.timing["deadlines_missed"],
                "wire_command_age_mean": self.command_age[0], "wire_command_age_max": self.command_age[1],
                "wire_delay_periods": self.delay_periods,
                "wire_latency": self.latency, "wire_command_intervals": self.command_intervals,
                **{f"wire_{name}": values for name, values in self.logs.items()}}

    def summary(self) -> dict:
        """The headline figures (counts; times in ms)."""
        ms = {f"{figure} {key}": 1e3 * value for figure in ("latency", "jitter") if figure in self.timing
              for key, value in self.timing[figure].items()}
        robot = {
            "commands received": self.robot["received"], "commands applied": self.robot["applied"],
            "commands held": self.robot["held"], "periods braked": self.robot["braked"],
            "commands refused": self.robot["refused"], "commands expired": self.robot["expired"],
            "commands lost": self.robot["lost"], "commands ramped by the robot": self.robot["ramped"],
            "command age mean": 1e3 * self.command_age[0], "command age max": 1e3 * self.command_age[1],
            "delay_periods the wire gives": self.delay_periods,
        } if self.robot else {}
        return {
            "statuses received": self.planner_status["received"], "statuses missed": self.planner_status["missed"],
            "statuses lost": self.planner_status["lost"], "statuses refused": self.planner_status["refused"],
            "statuses out of sequence": self.planner_status["out_of_sequence"],
            "state jumps": self.planner_status["jumps"], "commands sent": self.planner_command["sent"],
            "safe stops (stale status)": self.planner_command["safe_stops"],
            "commands ramped by the planner's side": self.planner_command["ramped"],
            **robot, **ms, "deadlines missed": self.timing["deadlines_missed"],
        }


@dataclass
class OverLcmRun:
    """A contact run over LCM: the SimulationResult, as of a contact run, and the WireResult
    (`result.save(path, extra=wire.arrays())` writes both to one npz)."""

    result: SimulationResult
    wire: WireResult


def wire_result(wire: LcmWire, clock: WireClock, context) -> WireResult:
    """The WireResult of a run in the diagram's `context`."""
    station, guard = wire.station, wire.driver.guard
    reader_counts = station.reader.counts(station.reader.GetMyContextFromRoot(context))
    sender_counts = station.sender.counts(station.sender.GetMyContextFromRoot(context))
    ages = guard.command_ages(guard.GetMyContextFromRoot(context))
    logs = {name: logger.FindLog(context) for name, logger in wire.loggers.items()}
    arrays = {"t": logs["robot_rates"].sample_times().copy(), "robot_rates": logs["robot_rates"].data().T.copy(),
              "driver_state": logs["driver_state"].data()[0].astype(int),
              "sent_status": logs["sent_status"].data()[0].astype(int)}
    return WireResult(robot=guard.counts(guard.GetMyContextFromRoot(context)), planner_status=reader_counts,
                      planner_command=sender_counts, latency=np.asarray(clock.latencies),
                      command_intervals=np.asarray(clock.command_intervals), timing=clock.figures(),
                      command_age=ages, delay_periods=wire_delay_periods(ages[1], wire.period), logs=arrays)


def simulate_over_lcm(scenario: Scenario, *, meshcat: Meshcat | None = None, realtime_rate: float = 0.0,
                      progress: Callable | None = None) -> OverLcmRun:
    """Runs `scenario` on contact physics with the planner and the robot talking over LCM in one
    process (module docstring); its wire faults (`simulation.faults.wire`) act on the way. As
    `simulate`: `meshcat` draws it, `realtime_rate` paces it, `progress` is a Simulator monitor.

    Raises:
        ScenarioError: For a scenario not in contact mode, or what cannot be run of it.
        InterruptedRun: On Ctrl-C, with the samples so far.
    """
    if not scenario.simulation.contact:
        raise ScenarioError("--over-lcm: the robot across the wire is the contact robot; set simulation.mode: "
                            "contact (--contact)")
    wire = LcmWire()
    diagram = StcDiagram(scenario, meshcat, connect_robot=wire)
    context = diagram.CreateDefaultContext()
    diagram.set_true_robot(context)
    clock = WireClock(wire.lcm, diagram.scenario.wire, diagram.scenario.controller.period,
                      paced=realtime_rate > 0)
    publish_first_status(wire.driver, wire.lcm, diagram.scenario.wire.status_channel, context)
    simulator = run_diagram(diagram, context, scenario.end_time, realtime_rate=realtime_rate, progress=progress)
    context = simulator.get_context()
    return OverLcmRun(collect_result(diagram, context), wire_result(wire, clock, context))


__all__ = ["LcmWire", "WireResult", "OverLcmRun", "simulate_over_lcm", "READER_COUNTS", "SENDER_COUNTS",
           "GUARD_COUNTS"]
