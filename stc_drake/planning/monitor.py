"""The zero-moment point and stability margin of the robot's actual motion.

Independent of the controller's linearisation: the support wrench is what the
plant's equations of motion demand of the trunk's free joint for the motion
(q, q̇_v, q̈_v), with v = K q̇_v and v̇ = K q̈_v + K̇ q̇_v exactly
(`RobotModel.support_wrench`).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, InputPort, LeafSystem, OutputPort, ValueProducer

from stc_drake.config.planner import MonitorConfig
from stc_drake.geometry.arrays import checked_vector
from stc_drake.geometry.support_polygon import wrench_stability
from stc_drake.planning.ports import check_external_force_size, eval_finite_inputs, spatial_force
from stc_drake.planning.scratch import Scratch
from stc_drake.planning.tilt import TILT_SIZE, Stance, stance
from stc_drake.robots.robot_model import RobotModel


@dataclass
class StabilityReading:
    """The monitor's findings for one instant (trunk frame).

    Attributes:
        force: Support force f (N).
        moment: Support moment τ about the trunk origin (N·m).
        twists: u_i (N·m), ≤ 0 inside the polygon.
        zmp: (x, y) on the ground (m).
        margin: Signed distance of the ZMP from the nearest edge (m), positive inside.
    """

    force: np.ndarray
    moment: np.ndarray
    twists: np.ndarray
    zmp: np.ndarray
    margin: float


def stability_reading(robot: RobotModel, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike,
                      qddot_v: ArrayLike, *, external_force: ArrayLike | None = None) -> StabilityReading:
    """The StabilityReading of the motion (q, q̇_v, q̈_v) of `robot`.

    Args:
        robot: The RobotModel.
        plant_context: Scratch context of its plant (its state is overwritten).
        q: The configuration (m, rad).
        qdot_v: q̇_v (rad/s).
        qddot_v: q̈_v (rad/s²).
        external_force: A force on the end effector, world frame at its origin: 3 components
            f (N) or 6 of a spatial force [τ; f] (N·m, N); None for none.

    Returns:
        The support wrench, twists, ZMP and margin, in the trunk frame.
    """
    force_on_end_effector = None if external_force is None else spatial_force(external_force)
    force, moment = robot.support_wrench(plant_context, q, qdot_v, qddot_v, external_force=force_on_end_effector)
    twists, zmp, margin = wrench_stability(robot.polygon, force, moment)
    return StabilityReading(force=force, moment=moment, twists=twists, zmp=zmp, margin=margin)


class ZmpMonitor(LeafSystem):
    """Watches the support wrench, the ZMP and the stability margin.

    Inputs: `configuration` q (m, rad), `velocity` q̇_v (rad/s) and
    `acceleration` q̈_v (rad/s²); optionally `controller_status` (a
    ControllerStatus), `end_effector_external_force` (world frame, at the
    end effector's origin: f in N, or [τ; f] with `external_force_size=6`;
    unconnected, zero) and `trunk_tilt` (φ, ϑ, ω_x, ω_y) (rad, rad/s) as an IMU
    measures it (unconnected, the robot stands). Outputs, in the trunk frame:
    `support_wrench` [f; τ] (N, N·m about the trunk origin), `stability_twists`
    u (N·m), `zmp` (x, y) (m), `margin` (m, positive inside), `measured_tilt`
    (rad, the trunk's z axis from the vertical), `support_heights`: each
    support's height above the lowest by that tilt (m; over LIFTED_HEIGHT it
    is off the ground), and `replan`: 1 when the margin is below the
    threshold, a support is off the ground or the controller reports anything
    but OK, else 0.

    Args:
        robot: The RobotModel.
        config: The monitor's settings, with the threshold `replan_margin` (m); None for the
            defaults.
        external_force_size: The components of `end_effector_external_force`: 3 (f) or 6
            ([τ; f]).

    Raises:
        ValueError: If `external_force_size` is neither 3 nor 6.

    .. pydrake_system::

        name: ZmpMonitor
        input_ports:
        - configuration
        - velocity
        - acceleration
        - controller_status (optional)
        - end_effector_external_force (optional)
        - trunk_tilt (optional)
        output_ports:
        - support_wrench
        - stability_twists
        - zmp
        - margin
        - measured_tilt
        - support_heights
        - replan
    """

    def __init__(self, robot: RobotModel, config: MonitorConfig | None = None, external_force_size: int = 3):
        super().__init__()
        check_external_force_size(external_force_size)
        self.robot = robot
        self.config = config or MonitorConfig()
        ne = robot.polygon.vertex_count
        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._velocity_input = self.DeclareVectorInputPort("velocity", robot.reduced_velocity_count)
        self._acceleration_input = self.DeclareVectorInputPort("acceleration", robot.reduced_velocity_count)
        self._force_input = self.DeclareVectorInputPort("end_effector_external_force", external_force_size)
        inputs = {self.input_port_ticket(port.get_index()) for port in
                  (self._configuration_input, self._velocity_input, self._acceleration_input, self._force_input)}
        self._status_input = self.DeclareVectorInputPort("controller_status", 1)
        self._tilt_input = self.DeclareVectorInputPort("trunk_tilt", TILT_SIZE)

        self._plant_context = Scratch(self, "plant context", robot.plant.CreateDefaultContext)
        self._reading_cache = self.DeclareCacheEntry(
            "stability reading", ValueProducer(
                allocate=lambda: AbstractValue.Make(StabilityReading(None, None, None, None, 0.0)),
                calc=self._calc_reading),
            inputs)
        ticket = {self._reading_cache.ticket()}
        self._wrench_output = self.DeclareVectorOutputPort(
            "support_wrench", 6, self._output(lambda r: np.concatenate([r.force, r.moment])), ticket)
        self._twist_output = self.DeclareVectorOutputPort(
            "stability_twists", ne, self._output(lambda r: r.twists), ticket)
        self._zmp_output = self.DeclareVectorOutputPort("zmp", 2, self._output(lambda r: r.zmp), ticket)
        self._margin_output = self.DeclareVectorOutputPort(
            "margin", 1, self._output(lambda r: [r.margin]), ticket)
        tilt = {self._tilt_input.ticket()}
        self._measured_tilt_output = self.DeclareVectorOutputPort(
            "measured_tilt", 1, lambda context, output: output.SetAtIndex(0, self._stance(context).tilt), tilt)
        self._support_heights_output = self.DeclareVectorOutputPort(
            "support_heights", ne, lambda context, output: output.SetFromVector(self._stance(context).heights), tilt)
        self._replan_output = self.DeclareVectorOutputPort(
            "replan", 1, self._calc_replan, {*ticket, *tilt, self._status_input.ticket()})

    def get_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_velocity_input_port(self) -> InputPort:
        return self._velocity_input

    def get_acceleration_input_port(self) -> InputPort:
        return self._acceleration_input

    def get_controller_status_input_port(self) -> InputPort:
        return self._status_input

    def get_end_effector_external_force_input_port(self) -> InputPort:
        return self._force_input

    def get_support_wrench_output_port(self) -> OutputPort:
        return self._wrench_output

    def get_stability_twists_output_port(self) -> OutputPort:
        return self._twist_output

    def get_zmp_output_port(self) -> OutputPort:
        return self._zmp_output

    def get_margin_output_port(self) -> OutputPort:
        return self._margin_output

    def get_trunk_tilt_input_port(self) -> InputPort:
        return self._tilt_input

    def get_measured_tilt_output_port(self) -> OutputPort:
        return self._measured_tilt_output

    def get_support_heights_output_port(self) -> OutputPort:
        return self._support_heights_output

    def get_replan_output_port(self) -> OutputPort:
        return self._replan_output

    def reading(self, context: Context) -> StabilityReading:
        """The StabilityReading for this context's inputs.

        Args:
            context: A context of this monitor.

        Returns:
            The StabilityReading (cached until the inputs change).

        Raises:
            ValueError: If an input it reads holds NaN or ±inf.
        """
        return self._reading_cache.Eval(context)

    def evaluate(self, plant_context: Context, q: ArrayLike, qdot_v: ArrayLike, qddot_v: ArrayLike, *,
                 external_force: ArrayLike | None = None) -> StabilityReading:
        """The StabilityReading of the motion (q, q̇_v, q̈_v), using `plant_context` as scratch.

        Args:
            plant_context: Scratch context of the robot's plant (its state is overwritten).
            q: The configuration (m, rad).
            qdot_v: q̇_v (rad/s).
            qddot_v: q̈_v (rad/s²).
            external_force: An optional external force on the end effector (3 or 6 components,
                as the input port); None for none.

        Returns:
            The support wrench, twists, ZMP and margin, in the trunk frame.

        Raises:
            ValueError: Naming the first array that has the wrong shape or an entry that is NaN
                or ±inf.
        """
        robot, what, nv = self.robot, "ZmpMonitor.evaluate", self.robot.reduced_velocity_count
        q = checked_vector(q, robot.configuration_size, f"{what}: q", "the configuration q in m and rad")
        qdot_v = checked_vector(qdot_v, nv, f"{what}: qdot_v", "the robot's velocities q̇_v in rad/s")
        qddot_v = checked_vector(qddot_v, nv, f"{what}: qddot_v", "the robot's accelerations q̈_v in rad/s²")
        if external_force is not None:
            size = 3 if np.size(external_force) == 3 else 6
            external_force = checked_vector(external_force, size, f"{what}: external_force", "a force f in N, or of "
                                            "shape (6,) a spatial force [τ; f] in N·m and N, world frame")
        return stability_reading(robot, plant_context, q, qdot_v, qddot_v, external_force=external_force)

    def _calc_reading(self, context, value):
        q, qdot_v, qddot_v, force = eval_finite_inputs(
            self, context, (self._configuration_input, self._velocity_input, self._acceleration_input),
            optional=self._force_input)
        value.set_value(stability_reading(self.robot, self._plant_context.get(context), q, qdot_v, qddot_v,
                                          external_force=force))

    def _stance(self, context) -> Stance:
        """The Stance of the measured tilt; a robot without one stands on every support."""
        (tilt,) = eval_finite_inputs(self, context, (), optional=self._tilt_input)
        return stance(self.robot.polygon, np.zeros(TILT_SIZE) if tilt is None else tilt)

    def _calc_replan(self, context, output):
        unstable = self.reading(context).margin < self.config.replan_margin
        lifted = self._tilt_input.HasValue(context) and bool(self._stance(context).lifted.any())
        struggling = self._status_input.HasValue(context) and self._status_input.Eval(context)[0] != 0
        output.SetAtIndex(0, float(unstable or lifted or struggling))

    def _output(self, select):
        def calc(context, output):
            output.SetFromVector(np.asarray(select(self.reading(context)), dtype=float))
        return calc
