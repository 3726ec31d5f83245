"""Running a scenario and collecting its logs as numpy arrays."""

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TextIO

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, EventStatus

from stc_drake.config.scenario import Scenario
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.planning.clearance import least_clearance
from stc_drake.planning.ports import spatial_force
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.simulation.contact import LOADED_FORCE, TIPPED_TILT, tipped_over
from stc_drake.simulation.diagram import StcDiagram, build_diagram
from stc_drake.simulation.signals import PLANT_STATE, SIGNALS, as_result_field

SLIP_SPEED = 0.005  # m/s: a wheel's contact sliding faster than this slips
SATURATED_FRACTION = 0.999  # an actuator at this fraction of its effort limit is saturated
ON_THE_SAME_INSTANT = 1e-9  # s per s of simulated time: two samples closer than this are one
DONE_DISTANCE = 0.01  # m: a run that ends this near the path's end, at rest and standing, did its task
REST_SPEED = 0.01  # rad/s, m/s: every joint's command under this is at rest
# s: a contact run's start, where the actuators take the joints over from the settling's hold and
# the supports' loads settle afresh; a support under 1 N within it alone, back on the ground by its
# end, is the start's, not the run's (`SimulationResult.start_lifts`).
START_TIME = 0.1


@dataclass
class SimulationResult:
    """Samples every log period, from t = 0 to T inclusive (SI units, world frame
    unless said otherwise). Each logged signal is held under the name of the port it
    is logged from (`stc_drake.simulation.signals.SIGNALS`), and so are the npz keys.

    Attributes:
        t: sample times (s).
        configuration: q = (x_t, y_t, θ_t, q_m…) (m, rad); in contact mode, of the measured robot.
        velocity_command: q̇_v = (ω_L, ω_R, q̇_m…) (rad/s), the controller's command at t.
        acceleration: q̈_v (rad/s²), the controller's acceleration at t: its last command's
            change over the control period.
        stability_twists: u, the monitor's stability twists (N·m, ≤ 0 inside the polygon).
        predicted_stability_twists: ū, the controller's prediction of them (N·m).
        zmp: (x, y) of the zero-moment point in the trunk frame (m).
        margin: its distance inside the nearest edge (m, positive inside).
        replan: 1 when the monitor asks for re-planning, else 0.
        end_effector_position: where the end effector is (m; in contact mode, where the plant
            puts it).
        end_effector_desired_position: where the path wants it (m).
        status: the ControllerStatus of the period up to t (0 ok, 1 task relaxed, 2 safe stop,
            3 least-tipping stop, 4 tilted, 5 recovering).
        wheel_angles: the wheel joints' angles, left then right (rad).
        static_margin: how far the centre of mass (under an external force, the zero-moment
            point) lies inside the support polygon (m, positive inside): the margin the robot
            would have at rest in the configuration.
        periods_by_status: how many control periods ended in each ControllerStatus, counted by
            the controller.
        periods_by_binding: how many control periods had rows of each family binding at the
            command, in the order of `binding_families`.
        relaxed_periods_by_binding: the same, of the TASK_RELAXED periods alone.
        stopped_periods_by_cause: how many SAFE_STOP and LEAST_TIPPING_STOP periods had a braking
            command that missed each family's moving rows (what kept the robot from moving on), in
            the order of `binding_families` (None from a planner that does not count them).
        relaxed_periods_within_noise: how many TASK_RELAXED periods gave way by no more than the
            state's own error asks (`StcQp.noise_speed`): the noise's, not the path's.
        binding_families: the names of those counts, the planner's own
            (`stc_drake.planning.stc_qp.StcQp.binding_families`).
        normal_forces: contact mode only (None in kinematic mode, as the next three), where the
            run goes on to the end of the hold: the ground's normal force on each support
            polygon vertex (N).
        centre_of_pressure: (x, y) of the ground contact forces in the trunk frame (m).
        tilt: the trunk's z axis from the vertical (rad).
        wheel_slip: the speed at which each wheel's contact slides over the ground, left then
            right (m/s).
        joint_torques: the actuators' torques, in the order of q̇_v (N·m, N for a prismatic joint).
        effort_limits: each joint's torque limit in the contact plant (inf where none).
        tipped: it fell: at the end the trunk lies past 5°, or the supports still loaded (1 N or
            more) span no polygon while it tilts past 1° (`contact.tipped_over`; a tilt it came
            back from is `tilt_recovered`).
        clearance: with obstacles (None without), the least signed distance from the robot's
            shapes to any obstacle (m), at the level pose.
        true_state_margin: contact mode only: the ZMP's margin (m, positive inside) at the robot's
            true state, where `margin` is the monitor's on the state the planner reads (measured
            or estimated).
        measured_tilt: contact mode only: the trunk's tilt from the vertical as its IMU measures it
            (rad), the monitor's.
        support_heights: each support's height above the lowest by that tilt (m), the monitor's.
        path_duration: T (s), the path's duration: the smoothness figures are taken over [0, T].
        control_period: Δt (s), the controller's period.
        partial: the run was stopped (Ctrl-C) before its end.
    """

    t: np.ndarray
    configuration: np.ndarray
    velocity_command: np.ndarray
    acceleration: np.ndarray
    stability_twists: np.ndarray
    predicted_stability_twists: np.ndarray
    zmp: np.ndarray
    margin: np.ndarray
    replan: np.ndarray
    end_effector_position: np.ndarray
    end_effector_desired_position: np.ndarray
    status: np.ndarray
    wheel_angles: np.ndarray
    static_margin: np.ndarray
    periods_by_status: np.ndarray
    periods_by_binding: np.ndarray | None = None
    relaxed_periods_by_binding: np.ndarray | None = None
    relaxed_periods_within_noise: int | None = None
    stopped_periods_by_cause: np.ndarray | None = None
    binding_families: tuple | None = None
    normal_forces: np.ndarray | None = None
    centre_of_pressure: np.ndarray | None = None
    tilt: np.ndarray | None = None
    wheel_slip: np.ndarray | None = None
    joint_torques: np.ndarray | None = None
    effort_limits: np.ndarray | None = None
    tipped: bool | None = None
    clearance: np.ndarray | None = None
    true_state_margin: np.ndarray | None = None
    measured_tilt: np.ndarray | None = None
    support_heights: np.ndarray | None = None
    path_duration: float | None = None
    control_period: float | None = None
    partial: bool = False  # the run was stopped (Ctrl-C) before its end

    def __post_init__(self):
        # A result of fewer statuses (one saved before the later ones were added) counted none of them.
        counts = np.asarray(self.periods_by_status)
        self.periods_by_status = np.concatenate([counts, np.zeros(len(ControllerStatus) - counts.size, dtype=int)])

    @property
    def contact(self) -> bool:
        """Whether this is a contact-mode run."""
        return self.normal_forces is not None

    def save(self, path: str | Path, extra: dict | None = None) -> None:
        """Writes the arrays to an `.npz` file under their field names (those that are set), the
        command's smoothness figures under `acceleration_rms` and `acceleration_sign_changes_per_s`,
        and the arrays of `extra` under its keys (a run over a wire's figures)."""
        np.savez(path, **{f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None},
                 acceleration_rms=self.acceleration_rms(),
                 acceleration_sign_changes_per_s=self.acceleration_sign_changes_per_second(), **(extra or {}))

    @classmethod
    def load(cls, path: str | Path) -> "SimulationResult":
        with np.load(path) as data:
            values = {f.name: data[f.name] for f in fields(cls) if f.name in data}
        for flag in ("tipped", "partial"):
            if flag in values:
                values[flag] = bool(values[flag])
        for number in ("path_duration", "control_period"):
            if number in values:
                values[number] = float(values[number])
        if "relaxed_periods_within_noise" in values:
            values["relaxed_periods_within_noise"] = int(values["relaxed_periods_within_noise"])
        if "binding_families" in values:
            values["binding_families"] = tuple(str(name) for name in values["binding_families"])
        return cls(**values)

    def all_supports_loaded(self) -> np.ndarray:
        """At each sample, whether every support carries at least 1 N (contact mode)."""
        return np.all(self.normal_forces >= LOADED_FORCE, axis=1)

    def lift_off_time(self) -> float | None:
        """The first time (s) a support went under 1 N in the run itself, not at its start alone
        (`start_lifts`), or None (contact mode)."""
        times = [start for unloaded in (self.normal_forces < LOADED_FORCE).T
                 for start, length in self._stretches(unloaded) if not self._at_the_start(start, length)]
        return min(times) if times else None

    def tip_time(self) -> float | None:
        """The first time (s) the trunk tilted past 5° (`contact.TIPPED_TILT`), or None (contact mode)."""
        past = self.tilt > TIPPED_TILT
        return float(self.t[past][0]) if np.any(past) else None

    def fall_lift_off(self) -> tuple[int, float] | None:
        """(the support, when it lifted off (s)) of the lift-off that the trunk tipped on: of the
        supports under 1 N as the trunk passed 5°, the one off the ground longest; None where the
        trunk never passed 5° or every support was loaded then (contact mode)."""
        tip = self.tip_time()
        if tip is None:
            return None
        end = float(self.t[-1])
        off = [(start, support) for support, unloaded in enumerate((self.normal_forces < LOADED_FORCE).T)
               for start, length in self._stretches(unloaded)
               if start <= tip < start + length or start <= tip == start + length == end]
        return (min(off)[1], min(off)[0]) if off else None

    def _at_the_start(self, start: float, length: float) -> bool:
        """Whether a stretch under 1 N from `start` (s) for `length` (s) is the start's: over by START_TIME."""
        return start + length <= START_TIME * (1.0 + ON_THE_SAME_INSTANT)

    def saturated(self) -> np.ndarray:
        """At each sample, whether some actuator is at its effort limit (contact mode)."""
        limits = np.broadcast_to(self.effort_limits, self.joint_torques.shape)
        return np.any(np.abs(self.joint_torques) >= SATURATED_FRACTION * limits, axis=1)

    def support_lifts(self) -> list[tuple[int, float, float]]:
        """Each time a support carried under 1 N for longer than a control period in the run itself,
        not at its start alone (contact mode): (its index in the polygon's order, when it began (s),
        how long it lasted (s)), in time order.

        A stretch of samples under 1 N lasts from its first sample to the first loaded one after
        it (the run's end, if none); one over by START_TIME is `start_lifts`'."""
        return [lift for lift in self._lifts() if not self._at_the_start(*lift[1:])]

    def start_lifts(self) -> list[tuple[int, float, float]]:
        """As `support_lifts`, of the stretches at the run's start alone, over by START_TIME, as the
        supports' loads settle afresh under the actuators."""
        return [lift for lift in self._lifts() if self._at_the_start(*lift[1:])]

    def _lifts(self):
        period = self.control_period or 0.0
        lifts = [(support, start, length)
                 for support, unloaded in enumerate((self.normal_forces < LOADED_FORCE).T)
                 for start, length in self._stretches(unloaded) if length > period * (1.0 + ON_THE_SAME_INSTANT)]
        return sorted(lifts, key=lambda lift: lift[1])

    def time_where(self, where: np.ndarray) -> float:
        """How long (s), in all, the samples where `where` holds last: each stretch of them to the
        first sample after it where it does not (`_stretches`)."""
        return float(sum(length for _, length in self._stretches(where)))

    def _stretches(self, where: np.ndarray) -> list[tuple[float, float]]:
        """Each stretch of samples where `where` holds: (its first sample's time (s), how long it
        lasted (s): to the first sample after it where it does not, the run's end if none)."""
        edges = np.diff(np.concatenate([[0], where.astype(int), [0]]))
        ends = np.minimum(np.flatnonzero(edges == -1), self.t.size - 1)
        return [(float(self.t[first]), float(self.t[end] - self.t[first]))
                for first, end in zip(np.flatnonzero(edges == 1), ends)]

    def tilt_recovered(self) -> tuple[float, float] | None:
        """(the largest tilt (rad), when (s)) of a run whose trunk tilted past 5° and came back to
        stand, or None (contact mode; a run that ends fallen is `tipped`)."""
        if self.tipped or np.max(self.tilt) <= TIPPED_TILT:
            return None
        worst = int(np.argmax(self.tilt))
        return float(self.tilt[worst]), float(self.t[worst])

    def slipping(self) -> np.ndarray:
        """At each sample, whether some wheel slides faster than SLIP_SPEED (contact mode)."""
        return np.any(self.wheel_slip > SLIP_SPEED, axis=1)

    def centre_of_pressure_error(self) -> float:
        """RMS distance (m) from the contact forces' centre of pressure to the monitor's ZMP,
        over the samples with every support loaded (contact mode)."""
        loaded = self.all_supports_loaded()
        if not np.any(loaded):
            return float("inf")
        distance = np.linalg.norm(self.centre_of_pressure[loaded] - self.zmp[loaded], axis=1)
        return float(np.sqrt(np.mean(distance ** 2)))

    def _on_the_path(self) -> np.ndarray:
        """The samples of [0, T] (all of them where T is not known)."""
        if self.path_duration is None:
            return np.ones(self.t.size, dtype=bool)
        return self.t <= self.path_duration * (1.0 + ON_THE_SAME_INSTANT)

    def acceleration_rms(self) -> np.ndarray:
        """The RMS of each entry of the command's acceleration q̈_v over the path (rad/s², m/s²)."""
        acceleration = self.acceleration[self._on_the_path()]
        return np.sqrt(np.mean(acceleration ** 2, axis=0)) if acceleration.size else np.zeros(acceleration.shape[1])

    def acceleration_sign_changes_per_second(self) -> np.ndarray:
        """How often each entry of the command's acceleration turns round over the path (1/s): the
        changes of its sign from one sample to the next that is not 0, per second of the path."""
        on_path = self._on_the_path()
        span = float(self.t[on_path][-1] - self.t[on_path][0]) if np.count_nonzero(on_path) > 1 else 0.0
        changes = [np.count_nonzero(np.diff(np.sign(column[column != 0])))
                   for column in self.acceleration[on_path].T]
        return np.array(changes, dtype=float) / span if span > 0 else np.zeros(len(changes))

    def done(self) -> bool:
        """Whether the run did its task: it ends within DONE_DISTANCE of the path's end, at rest
        (every joint under REST_SPEED) and standing (not `tipped`)."""
        end_error = float(self.tracking_error()[-1])
        at_rest = float(np.max(np.abs(self.velocity_command[-1]))) < REST_SPEED
        return bool(end_error <= DONE_DISTANCE and at_rest and not self.tipped)

    def recoveries(self) -> list[tuple[float, float]]:
        """Each recovery of the run: (when it began (s), how long it lasted (s)), in time order."""
        return self._stretches(self.status == ControllerStatus.RECOVERING)

    def tracking_error(self) -> np.ndarray:
        """‖ee − ee_desired‖ at each sample (m)."""
        return np.linalg.norm(self.end_effector_position - self.end_effector_desired_position, axis=1)

    def summary(self) -> dict:
        """The headline numbers of the run (SI units but for degrees), as a dict."""
        return {
            "max_u": float(np.max(self.stability_twists)),
            "min_margin": float(np.min(self.margin)),
            "max_tracking_error": float(np.max(self.tracking_error())),
            "peak_wheel_speed": float(np.max(np.abs(self.velocity_command[:, :WHEEL_COUNT]))),
            "peak_arm_speeds": np.max(np.abs(self.velocity_command[:, WHEEL_COUNT:]), axis=0).tolist(),
            "final_heading_deg": wrapped_degrees(float(np.degrees(self.configuration[-1, 2]))),
            "final_static_margin": float(self.static_margin[-1]),
            "final_tracking_error": float(self.tracking_error()[-1]),
            "done": self.done(),
            "acceleration_rms": self.acceleration_rms().tolist(),
            "acceleration_sign_changes_per_s": self.acceleration_sign_changes_per_second().tolist(),
            "wheel_acceleration_rms": float(np.max(self.acceleration_rms()[:WHEEL_COUNT])),
            "wheel_sign_changes_per_s": float(np.max(self.acceleration_sign_changes_per_second()[:WHEEL_COUNT])),
            "control_periods": int(np.sum(self.periods_by_status)),
            **{f"{status.name.lower()}_periods": int(self.periods_by_status[status]) for status in ControllerStatus
               if status != ControllerStatus.OK},
            "task_relaxed_within_noise_periods": int(self.relaxed_periods_within_noise or 0),
            "binding_periods": ({name: int(count)
                                 for name, count in zip(self.binding_families, self.periods_by_binding)}
                                if self.binding_families is not None else {}),
            **(self._contact_summary() if self.contact else {}),
            **({"min_clearance": float(np.min(self.clearance))} if self.clearance is not None else {}),
        }

    def _contact_summary(self):
        return {
            "min_normal_forces": np.min(self.normal_forces, axis=0).tolist(),
            "lift_off_time": self.lift_off_time(),
            "max_tilt_deg": float(np.degrees(np.max(self.tilt))),
            "tipped": bool(self.tipped),
            "support_lifts": len(self.support_lifts()),
            "start_lifts": len(self.start_lifts()),
            "tip_time": self.tip_time(),
            "recoveries": len(self.recoveries()),
            "centre_of_pressure_rms": self.centre_of_pressure_error(),
            "max_wheel_slip": float(np.max(self.wheel_slip)),
            "slipping_samples": int(np.count_nonzero(self.slipping())),
            "saturated_samples": int(np.count_nonzero(self.saturated())),
            **({"min_true_state_margin": float(np.min(self.true_state_margin))}
               if self.true_state_margin is not None else {}),
        }

    def excursions(self) -> tuple[float, float, float] | None:
        """Where the ZMP left the support polygon: (first time (s), time outside (s), depth (m)),
        or None if it never did. The time outside counts the samples outside, each for
        a log period."""
        outside = self.margin < 0
        if not np.any(outside):
            return None
        sample_period = float(np.median(np.diff(self.t))) if self.t.size > 1 else 0.0
        return (float(self.t[outside][0]), np.count_nonzero(outside) * sample_period,
                float(-np.min(self.margin)))


def wrapped_degrees(angle: float) -> float:
    """An angle (degrees) in (−180, 180]: the logged heading runs on past ±180 with the turns."""
    wrapped = math.fmod(angle, 360.0)
    if wrapped > 180.0:
        wrapped -= 360.0
    elif wrapped <= -180.0:
        wrapped += 360.0
    return wrapped


class ProgressReport:
    """A Simulator monitor that reports on runs that take long.

    Silent for the first `delay` seconds of wall time, then one line every
    `interval` seconds to `stream`.
    """

    def __init__(self, duration: float, delay: float = 10.0, interval: float = 5.0, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self._duration = duration
        self._delay, self._interval = delay, interval
        self._stream = stream or sys.stderr
        self._clock = clock
        self._start = clock()
        self._next_report = self._start + delay

    def __call__(self, context):
        now = self._clock()
        if now >= self._next_report:
            t, elapsed = context.get_time(), now - self._start
            left = f", about {elapsed * (self._duration - t) / t:.0f} s left" if t > 0 else ""
            print(f"  simulated {t:.2f} of {self._duration:.2f} s ({100 * t / self._duration:.0f} %), "
                  f"{elapsed:.0f} s elapsed{left}", file=self._stream, flush=True)
            self._next_report = now + self._interval
        return EventStatus.Succeeded()


def simulate(scenario: Scenario, diagram: StcDiagram | None = None, *, meshcat: Meshcat | None = None,
             realtime_rate: float = 0.0, progress: Callable | None = None) -> SimulationResult:
    """Runs `scenario` to its end time (the path's end; in contact mode, and the hold)
    and returns the SimulationResult. Ctrl-C raises InterruptedRun holding the
    samples logged so far.

    meshcat: draw the run there (see `build_diagram`). realtime_rate: pace the
    run against the wall clock (0 runs as fast as possible). progress: a
    Simulator monitor, such as ProgressReport, called every step.
    """
    diagram = diagram or build_diagram(scenario, meshcat)
    context = diagram.CreateDefaultContext()
    diagram.set_true_robot(context)
    simulator = run_diagram(diagram, context, scenario.end_time, realtime_rate=realtime_rate, progress=progress)
    return collect_result(diagram, simulator.get_context())


def run_diagram(diagram: StcDiagram, context: Context, end: float, *, realtime_rate: float = 0.0,
                progress: Callable | None = None) -> Simulator:
    """A Simulator of `diagram` from `context`, run to `end` (s) as `simulate` runs it (`run_to`,
    paced at `realtime_rate`, with the monitor `progress`); Ctrl-C raises InterruptedRun holding
    the samples logged so far."""
    simulator = Simulator(diagram, context)
    simulator.set_target_realtime_rate(realtime_rate)
    if progress is not None:
        simulator.set_monitor(progress)
    try:
        run_to(simulator, diagram, end)
    except KeyboardInterrupt:
        raise InterruptedRun(collect_result(diagram, simulator.get_context(), partial=True)) from None
    return simulator


class InterruptedRun(Exception):
    """A run stopped by Ctrl-C; `result` holds what was simulated so far, marked partial."""

    def __init__(self, result: SimulationResult):
        super().__init__(f"interrupted at t = {result.t[-1] if result.t.size else 0.0:.2f} s")
        self.result = result


def run_to(simulator: Simulator, diagram: StcDiagram, end: float) -> None:
    """Advances `simulator` to `end` (s) and logs a last sample there.

    The loggers sample on the grid of the log period; when `end` falls off it
    in floating point (10.2 s at 0.02 s), a forced publish adds the sample at
    `end`, so that every result ends at t = end.
    """
    simulator.AdvanceTo(end)
    context = simulator.get_context()
    last = diagram.loggers["configuration"].FindLog(context).sample_times()
    if last.size == 0 or last[-1] != end:
        diagram.ForcedPublish(context)


def collect_result(diagram: StcDiagram, context: Context, partial: bool = False) -> SimulationResult:
    """The SimulationResult held by the loggers in a diagram's `context`; `partial`
    marks a run stopped before its end (the samples all loggers hold)."""
    logs = {name: logger.FindLog(context) for name, logger in diagram.loggers.items()}
    count = min(log.num_samples() for log in logs.values())  # an interrupted publish leaves some a sample ahead
    data = {name: log.data().T[:count].copy() for name, log in logs.items()}
    t = logs["configuration"].sample_times()[:count].copy()
    # A forced last sample a hair after the grid's (an end just past a grid point) replaces it.
    keep = np.append(np.diff(t) > ON_THE_SAME_INSTANT * max(1.0, abs(t[-1])), True)
    t, data = t[keep], {name: values[keep] for name, values in data.items()}
    robot = diagram.robot
    # In contact mode the plant's own positions place the end effector, tilt and all.
    measured = data.pop(PLANT_STATE, None)
    fields = {signal.name: as_result_field(signal, data[signal.name]) for signal in SIGNALS if signal.name in data}
    q = fields["configuration"]
    plant_context = robot.plant.CreateDefaultContext()
    external_force = spatial_force(diagram.scenario.external_force)
    ee = np.empty((q.shape[0], 3))
    static_margin = np.empty(q.shape[0])
    for k, q_k in enumerate(q):
        positions = robot.plant_positions(q_k) if measured is None else measured[k, :robot.plant.num_positions()]
        robot.plant.SetPositions(plant_context, positions)
        ee[k] = robot.end_effector_position(plant_context)
        static_margin[k] = robot.static_margin(plant_context, q_k, external_force)
    planner = diagram.planner
    planner_context = planner.GetMyContextFromRoot(context)
    periods, binding, relaxed_binding, within_noise = (planner.GetOutputPort(name).Eval(planner_context) for name in (
        "periods_by_status", "periods_by_binding", "relaxed_periods_by_binding", "relaxed_periods_within_noise"))
    if planner.HasOutputPort("stopped_periods_by_cause"):
        stopped = planner.GetOutputPort("stopped_periods_by_cause").Eval(planner_context)
        fields["stopped_periods_by_cause"] = np.round(stopped).astype(int)
    if "joint_torques" in fields:
        fields["effort_limits"] = diagram.contact_effort_limits
    if "tilt" in fields:
        fields["tipped"] = tipped_over(fields["tilt"], fields["normal_forces"][-1], robot.polygon)
    clearance = (least_clearance(robot, diagram.planner_scene_graph, q) if diagram.scenario.obstacles else None)
    return SimulationResult(t=t, end_effector_position=ee, static_margin=static_margin,
                            periods_by_status=np.round(periods).astype(int),
                            periods_by_binding=np.round(binding).astype(int),
                            relaxed_periods_by_binding=np.round(relaxed_binding).astype(int),
                            relaxed_periods_within_noise=int(round(within_noise[0])),
                            binding_families=tuple(getattr(planner, "binding_families", ())), clearance=clearance,
                            partial=partial,
                            path_duration=float(diagram.scenario.path.duration),
                            control_period=float(diagram.scenario.controller.period), **fields)
