"""The STC-QP planner of the paper (eqs. 10–16), made viable, apart from the systems framework.

Every control period Δt it solves, for the reduced velocity v = q̇_v,

    minimise    vᵀ M_v v + λ(t) ū_restᵀ Â ū_rest                (eq. 14)
    subject to  J_v v = ẋ_d + k_p (x_d − x)                       (eq. 15, task)
                joint velocity and acceleration limits           (eqs. 10–11)
                ū_i + δ f_z ≤ 0 over this period                  (eq. 16, backed off by δ)
                the brake after v keeps the ZMP δ inside, and its rest
                configuration keeps the centre of mass s inside   (`viability`)
                no robot shape closes in on an obstacle faster
                than its velocity damper allows                    (`clearance`)
                every support keeps N_min, every wheel's ground
                force stays in its friction cone, every motor
                within its torque, over the period and the brake  (`ground_forces`,
                                                                   `joint_torques`)

with M_v = Kᵀ M K the inertia seen by q̇_v, an external force F on the end
effector in the support wrench through J(q)ᵀF (eq. 1), the twists linearised
in v through q̈_v ≈ (v − v_prev)/Δt, and the brake that certifies v the geometric one of
`viability`: every rate decays with the time constant T_b (s), which also
bounds |v| by α q̈_max T_b and each arm joint's travel v·T_b by the distance to
its position limit. The variance term is taken at the brake's rest
configuration, Â = (3/n)² A of eq. 13 so that λ weighs 9 × the variance for
any number of edges n, with λ(t) = λ0 sin(πt/T) while the path asks the end
effector to move and 0 while it asks it to stay ("if the robot is static, λ
will be zero").

The program handed to OSQP has ū eliminated; ū = A_T v + B_T afterwards. When
no command meets the task within the hard constraints, a second program drops
the task equality and follows it in least squares (TASK_RELAXED); when no
command keeps the brake certified either, a third brakes towards rest as fast
as the limits allow with the ZMP δ inside (SAFE_STOP); if even that cannot be,
a fourth brakes with the smallest largest twist (LEAST_TIPPING_STOP). Every
solution is checked against its constraints before it is used; an OSQP solve
that stops at its iteration limit is used if it meets them, and otherwise the
same program goes to Clarabel.
"""

import dataclasses
import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import QueryObject
from pydrake.systems.framework import Context

from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.support_polygon import normalised_variance_matrix
from stc_drake.planning.clearance import CLEARANCE_SLACK, OBSTACLE, Clearance, clearance_block
from stc_drake.planning.ground_forces import (
    GROUND_SLACK,
    SUPPORT_FLOOR,
    TRACTION,
    WHEEL_TORQUE,
    GroundContacts,
    GroundLimits,
    GroundRows,
    kept_floors,
    period_points,
)
from stc_drake.planning.joint_box import JointBox
from stc_drake.planning.joint_torques import JOINT_TORQUE, TORQUE_SLACK, torque_block
from stc_drake.planning.linearisation import Linearisation, Linearising
from stc_drake.planning.programs import (
    JOINT_LIMITS,
    Program,
    ProgramSet,
    ProgramSets,
    Qp,
    RowBlock,
    SolverCascade,
)
from stc_drake.planning.pushes import PushBound
from stc_drake.planning.viability import (
    REST_CENTRE_OF_MASS,
    ZMP,
    ViabilitySettings,
    centre_of_mass_tightening,
    kept_tightening,
    margin_twist_matrix,
    rest_twists,
    stability_blocks,
)
from stc_drake.robots.payload import PAYLOAD_BODY
from stc_drake.robots.robot_model import RobotModel

RELAXED_EFFORT_WEIGHT = 1e-3  # 1/kg: the nominal cost's weight when the task gives way
TIPPING_EFFORT_WEIGHT = 1e-3  # N·m/(kg·m²): the kinetic energy's weight in the least-tipping stop


class ControllerStatus(enum.IntEnum):
    """What the controller did in a control period."""

    OK = 0  # the QP solved: the command tracks the path within every limit, and can stop safely
    TASK_RELAXED = 1  # the path could not be tracked within the hard constraints: the command
    # follows it as closely as they allow, and can still stop safely (the centre of mass's rest
    # margin giving way as little as it can where the linearisation falls behind a fast arm)
    SAFE_STOP = 2  # no command keeps a safe stop in reach: the command brakes towards rest as
    # fast as the acceleration limits allow with the ZMP at least δ inside
    LEAST_TIPPING_STOP = 3  # not even that: the command brakes with the smallest largest twist


# The row families whose binding the controller counts: a row binds when the command meets it
# with equality. "joint_limits" is the box of the joint velocity and acceleration limits.
BINDING_FAMILIES = (ZMP, REST_CENTRE_OF_MASS, SUPPORT_FLOOR, TRACTION, WHEEL_TORQUE, JOINT_TORQUE, OBSTACLE,
                    JOINT_LIMITS)


@dataclass(frozen=True)
class StcQpResult:
    """One control period's decision.

    Attributes:
        command: The velocity command q̇_v (rad/s).
        acceleration: Its acceleration q̈_v = (command − previous)/Δt (rad/s²).
        predicted_stability_twists: The predicted stability twists ū (N·m).
        status: The ControllerStatus.
        linearisation: The Linearisation it was planned on (None when read back from a
            controller's state).
        binding: The BINDING_FAMILIES whose rows bind at the command (OK and TASK_RELAXED
            periods; empty for a stop).
    """

    command: np.ndarray
    acceleration: np.ndarray
    predicted_stability_twists: np.ndarray
    status: "ControllerStatus"
    linearisation: Linearisation | None = None
    binding: frozenset = frozenset()


class StcQp:
    """The STC-QP of one control period, apart from the systems framework (module docstring).

    `solve(...)` takes the configuration, the previous command, the desired
    end-effector position and velocity and the time, and returns an
    StcQpResult; `linearisation`, `plan` and `stop` are its steps. Its parts:
    `linearise` (the robot after the previous command), `limits` (the joint
    box), `viability` and `clearance` (the row families), the programs of
    `new_programs()` and the `solvers`. The values are checked when the
    scenario is resolved (`stc_drake.simulation.resolve`), not here.

    Programs carry no numbers from one period to the next: every call
    overwrites them all. A caller that solves in several contexts at once gives
    each its own `programs` (the StcQpController keeps one set per context);
    without them, `solve` uses this StcQp's own set, whose main program without
    obstacle rows is `program` (the one a robot without a geometry query
    solves), holding the numbers of its last solve, for inspection.

    Args:
        robot: The RobotModel.
        config: The controller's settings, with its period Δt (s).
        duration: T (s) of λ(t), the path's duration.
    """

    def __init__(self, robot: RobotModel, config: ControllerConfig, duration: float):
        self.robot = robot
        self.config = config
        self.duration = float(duration)
        self._dt = float(config.period)
        self.limits = JointBox(robot, config)
        self.braking_time = self.limits.braking_time
        uncertainty = config.uncertainty
        # A declared push: its worst case over any command within one period's step of the last.
        self.push = (PushBound(uncertainty.push_force, np.maximum(-self.limits.step_lower, self.limits.step_upper))
                     if uncertainty.push_force else None)
        self.viability = ViabilitySettings(self.braking_time, config.zmp_margin, config.static_margin,
                                           uncertainty.centre_of_mass, self.push)
        self.clearance = Clearance(robot, config.obstacles, self.braking_time)
        self.linearise = Linearising(robot, self._dt, push_terms=self.push is not None)
        self.solvers = SolverCascade(config.solver)
        self._variance = normalised_variance_matrix(robot.polygon.vertex_count)
        self._tipping_gradient = np.concatenate([np.zeros(robot.reduced_velocity_count), [1.0]])
        self.ground = GroundContacts.of(robot.polygon, robot.geometry, config.traction.load_sharing)
        plant = robot.plant
        self._payload_mass = (plant.GetBodyByName(PAYLOAD_BODY).default_mass() if plant.HasBodyNamed(PAYLOAD_BODY)
                              else 0.0)
        nv = robot.reduced_velocity_count
        # The torques the plan may use: what the feedback that tracks it does not need, for a
        # robot up to mass_scale heavier; and a floor that a robot as much lighter still keeps.
        self.efforts = ((1.0 - config.torque_reserve) / (1.0 + uncertainty.mass_scale) * robot.effort_limits()
                        if config.enforce_torque_limits else np.full(nv, np.inf))
        traction = config.traction
        self.ground_limits = GroundLimits(
            min_support_force=config.min_support_force / (1.0 - uncertainty.mass_scale),
            friction=traction.friction if traction.enabled else None,
            wheel_efforts=tuple(self.efforts[:WHEEL_COUNT]), wheel_radius=robot.geometry.wheel_radius)
        self._ground_rows = GroundRows.of(self.ground, self.ground_limits)
        self._programs = self.new_programs()

    @property
    def program(self):
        """The MathematicalProgram of this StcQp's own main program without obstacle rows, as
        last solved (None before the first solve)."""
        return self._programs[0].main.program

    def new_programs(self) -> ProgramSets:
        """A fresh set of the programs this StcQp solves.

        Returns:
            The ProgramSets: one ProgramSet without obstacle rows (no geometry query), and one
            with `clearance.size` of them.
        """
        return ProgramSets.of(self._program_set, {0, self.clearance.size})

    def solve(self, plant_context: Context, t: float, q: ArrayLike, previous_command: ArrayLike,
              desired_position: ArrayLike, desired_velocity: ArrayLike, *,
              external_force: ArrayLike | None = None, query_object: QueryObject | None = None,
              shape_facts: dict | None = None, programs: ProgramSets | None = None,
              copies_context: Context | None = None) -> StcQpResult:
        """The StcQpResult of one control period at time t.

        Args:
            plant_context: Scratch context of the robot's plant (its state is overwritten).
            t: The time (s).
            q: The configuration (x_t, y_t, θ_t, q_m…) (m, rad).
            previous_command: q̇_v of the last period (rad/s).
            desired_position: The end effector's desired position (m, world frame).
            desired_velocity: Its desired velocity (m/s, world frame).
            external_force: A spatial force [τ; f] on the end effector, world frame at its
                origin (N·m, N), taken as constant over the period; None for none.
            query_object: A SceneGraph query placing the robot's geometry at q among the
                obstacles, for the velocity dampers; None for no obstacle rows.
            shape_facts: A dict memoising what the query's model says of each shape (one
                per context); None looks them up afresh.
            programs: The ProgramSets to solve in (`new_programs()`); None uses this StcQp's own.
            copies_context: Scratch context of the robot's `copies` (`Linearising`), or None.

        Returns:
            The StcQpResult: command, acceleration, predicted twists, status and linearisation.

        Raises:
            ValueError: If a robot shape touches an obstacle in `query_object` (`Clearance.rows`).
        """
        lin = self.linearisation(plant_context, q, previous_command, external_force=external_force,
                                 query_object=query_object, shape_facts=shape_facts, copies_context=copies_context)
        task_velocity = desired_velocity + self.config.position_gain * (desired_position - lin.end_effector)
        command, status, binding = self.plan(lin, q, task_velocity, self.stability_weight(t, desired_velocity),
                                             programs=programs)
        A_T, B_T = self.command_twists(lin)
        return StcQpResult(command=command, acceleration=(command - previous_command) / self._dt,
                           predicted_stability_twists=A_T @ command + B_T, status=status, linearisation=lin,
                           binding=binding)

    def stability_weight(self, t: float, desired_velocity: ArrayLike | None = None) -> float:
        """λ(t) = λ0 sin(πt/T) on [0, T], 0 outside, and 0 while `desired_velocity` is zero.

        Args:
            t: The time (s).
            desired_velocity: The end effector's desired velocity (m/s, world frame); None
                skips the test for zero.

        Returns:
            λ(t).
        """
        if not 0.0 <= t <= self.duration:
            return 0.0
        if desired_velocity is not None and not np.any(desired_velocity):
            return 0.0
        return self.config.stability_weight * math.sin(math.pi * t / self.duration)

    def linearisation(self, plant_context: Context, q: ArrayLike, previous_command: ArrayLike,
                      *, external_force: ArrayLike | None = None, query_object: QueryObject | None = None,
                      shape_facts: dict | None = None, copies_context: Context | None = None) -> Linearisation:
        """The robot at configuration q after the previous command, as a Linearisation.

        Args:
            plant_context: Scratch context of the robot's plant (its state is overwritten).
            q: The configuration (x_t, y_t, θ_t, q_m…) (m, rad).
            previous_command: q̇_v of the last period (rad/s).
            external_force: A spatial force [τ; f] (world frame, at the end effector) in J(q)ᵀF
                of eq. 4; None for none.
            query_object: A SceneGraph query for the obstacle rows (none without one).
            shape_facts: A dict memoising what the query's model says of each shape; None
                looks them up afresh.
            copies_context: Scratch context of the robot's `copies` (`Linearising`), or None.

        Returns:
            The Linearisation.

        Raises:
            ValueError: If a robot shape touches an obstacle in `query_object` (`Clearance.rows`).
        """
        clearance = (None if query_object is None else
                     lambda context, K: self.clearance.rows(context, K, query_object, shape_facts))
        return self.linearise(plant_context, q, previous_command, external_force, clearance,
                              copies_context=copies_context)

    def command_twists(self, linearisation: Linearisation) -> tuple[np.ndarray, np.ndarray]:
        """(A_T, B_T) with ū = A_T v + B_T over this period (N·m).

        Args:
            linearisation: The robot after the previous command.

        Returns:
            (A_T, B_T), n × nv and n, for the n edges of the support polygon.
        """
        matrix, offset = linearisation.command_wrench()
        twist_rows = self.robot.polygon.twist_matrix
        return twist_rows @ matrix, twist_rows @ offset

    def joint_box(self, q: ArrayLike, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper q̇_v (rad/s) allowed by the joint limits (eqs. 10–11) and the brake.

        Args:
            q: The configuration (m, rad).
            previous_command: q̇_v of the last period (rad/s).

        Returns:
            (lower, upper) (rad/s), as `JointBox.command_box`.
        """
        return self.limits.command_box(q, previous_command)

    def braking_box(self, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The q̇_v (rad/s) a stop may command.

        Args:
            previous_command: q̇_v of the last period (rad/s).

        Returns:
            (lower, upper) (rad/s), as `JointBox.braking_box`.
        """
        return self.limits.braking_box(previous_command)

    def plan(self, linearisation: Linearisation, q: ArrayLike, task_velocity: ArrayLike, weight: float, *,
             programs: ProgramSets | None = None) -> tuple[np.ndarray, ControllerStatus, frozenset]:
        """The command (rad/s), ControllerStatus and binding row families for one period.

        Args:
            linearisation: The robot after the previous command.
            q: The configuration (m, rad).
            task_velocity: The end-effector velocity asked of J_v v (m/s, world).
            weight: λ of this period.
            programs: The ProgramSets to solve in; None uses this StcQp's own.

        Returns:
            (command, status, and the BINDING_FAMILIES that bind at the command; none for a stop).
        """
        lin, previous = linearisation, linearisation.previous
        nv = previous.size
        programs = (programs or self._programs)[self._pair_count(lin)]
        nominal = self.nominal_qp(lin, q, task_velocity, weight)
        if nominal is not None:
            main = nominal.with_auxiliaries()
            solution = self.solvers.solve(programs.main, main, _padded(previous, main.size))
            if solution is not None:
                return solution[:nv], ControllerStatus.OK, frozenset(main.binding(solution))
            relaxed = self._relaxed(lin, task_velocity, nominal)
            solution = self.solvers.solve(programs.relaxed, relaxed, _padded(previous, relaxed.size), polished=False,
                                          clarabel_first=True)
            if solution is not None:
                return solution[:nv], ControllerStatus.TASK_RELAXED, frozenset(relaxed.binding(solution))
        return (*self._stop(lin, programs), frozenset())

    def nominal_qp(self, linearisation: Linearisation, q: ArrayLike, task_velocity: ArrayLike,
                   weight: float) -> Qp | None:
        """The period's program (eqs. 14–16 with the rows of `hard_blocks`), the task an
        equality, before its auxiliaries; None when the joint limits alone leave no command.

        Args:
            linearisation: The robot after the previous command.
            q: The configuration (m, rad).
            task_velocity: The end-effector velocity asked of J_v v (m/s, world).
            weight: λ of this period.

        Returns:
            The Qp over q̇_v (rad/s), or None.
        """
        lin = linearisation
        blocks = self.hard_blocks(lin)
        rest, rest_offset = rest_twists(lin, self.robot.polygon, self.braking_time)
        weighted = weight * (rest.T @ self._variance)
        hessian = 2.0 * (lin.mass_matrix + weighted @ rest)
        gradient = 2.0 * (weighted @ rest_offset)
        lower, upper = self.joint_box(q, lin.previous)
        if not (lower <= upper).all():
            return None
        return Qp(hessian, gradient, lower, upper, blocks, (lin.task_jacobian, task_velocity))

    def hard_blocks(self, lin: Linearisation) -> tuple:
        """The RowBlocks of the main and relaxed programs: the stability conditions and the
        ground's forces (if the STC is enforced), the joint torques and the obstacle rows.

        Args:
            lin: The Linearisation of this period.

        Returns:
            The blocks that have rows, in that order.
        """
        blocks = []
        for model in self.models(lin):
            if self.config.enforce_stc:
                blocks += stability_blocks(model, self.robot.polygon, self.viability)
                blocks += self._ground_blocks(model, period_points(model, self.braking_time))
            blocks.append(torque_block(model, self.efforts, self.braking_time, TORQUE_SLACK, self.push))
        blocks.append(clearance_block(lin))
        return tuple(block for block in blocks if block is not None)

    def models(self, lin: Linearisation) -> list[Linearisation]:
        """The Linearisations the rows must hold for: this one, or, with an uncertain payload,
        those of the lightest and the heaviest robot (the rows are linear in the mass); the
        lightest carries no less than nothing.

        Args:
            lin: The nominal Linearisation.

        Returns:
            One or two Linearisations.
        """
        error = self.config.uncertainty.payload_mass
        if not error:
            return [lin]
        return [lin.with_payload(-min(error, self._payload_mass)), lin.with_payload(error)]

    def _ground_blocks(self, lin, points):
        """The ground's rows at each of `points`, each its own block (so that a point already out
        of reach, a push the wheels cannot take at the start, does not hold back the others from
        giving way less), each support's floor kept (`kept_floors`); and, with a support below
        the floor, the floor itself at the last point (the brake's rest configuration: what the
        relaxed program reaches first, at the steep price of GROUND_SLACK, when it cannot).
        None without a floor, a friction cone or a wheel's torque limit: the loads' N ≥ 0 is
        then the ZMP rows' own."""
        limits = self.ground_limits
        if not limits.min_support_force and limits.friction is None and not np.any(np.isfinite(limits.wheel_efforts)):
            return []
        floors = kept_floors(self.ground, self.ground_limits, lin.static)
        error = self.config.uncertainty.centre_of_mass
        rows = self._ground_rows.split_on_wrench
        moved = centre_of_mass_tightening(rows, error, lin.weight) if error else 0.0
        tightening = [moved + (0.0 if self.push is None else self.push.wrench_tightening(rows, lin, point.rest_time))
                      for point in points]
        ground = self._ground_rows
        blocks = ground.point_blocks(points, GROUND_SLACK, tightening, floors)
        if (floors < self.ground_limits.min_support_force).any() and len(points) > 1:
            blocks.append(ground.block([points[-1]], GROUND_SLACK, tightening[-1]))
        return blocks

    @staticmethod
    def _relaxed(lin, task_velocity, main):
        """The Qp of the command closest to the task within the hard constraints.

        The task equality goes into the cost; the rows whose family allows it
        (the rest rows, the ground's and the torques' rows) may give way, each
        block by a slack at a steep price, so that a slack is positive only where
        no command meets them. The ZMP rows and the obstacle rows hold.
        """
        J = lin.task_jacobian
        return Qp(2.0 * J.T @ J + RELAXED_EFFORT_WEIGHT * main.hessian,
                  -2.0 * J.T @ task_velocity + RELAXED_EFFORT_WEIGHT * main.gradient,
                  main.lower, main.upper, main.blocks).with_auxiliaries().with_slacks()

    def stop(self, linearisation: Linearisation, *,
             programs: ProgramSets | None = None) -> tuple[np.ndarray, ControllerStatus]:
        """The command (rad/s) and status of a stop from the previous command.

        SAFE_STOP: the smallest kinetic energy within the braking box with the
        ZMP δ inside over the period, and the ground's forces and the joint
        torques within their rows at its start where a braking command meets
        them (else without them). LEAST_TIPPING_STOP when no braking command
        keeps the ZMP inside: the one with the smallest largest twist (or,
        should even the braking box be empty, each joint braked on its own).
        Both hold the obstacle rows where a braking command meets them; where none
        does, the second stop, and the least-tipping one, let them give way as
        little as they can (at CLEARANCE_SLACK).

        Args:
            linearisation: The robot after the previous command.
            programs: The ProgramSets to solve in; None uses this StcQp's own.

        Returns:
            (command, status).
        """
        return self._stop(linearisation, (programs or self._programs)[self._pair_count(linearisation)])

    def _stop(self, lin, programs: ProgramSet):
        previous = lin.previous
        nv = previous.size
        lower, upper = self.braking_box(previous)
        if not np.all(lower <= upper):
            return self.limits.decelerate(previous), ControllerStatus.LEAST_TIPPING_STOP
        now = None
        ground = []
        if self.config.enforce_stc:
            margin_rows = margin_twist_matrix(self.robot.polygon, self.config.zmp_margin)
            matrix, offset = lin.command_wrench()
            tightening = centre_of_mass_tightening(margin_rows, self.config.uncertainty.centre_of_mass, lin.weight)
            if self.push is not None:
                tightening = tightening + self.push.wrench_tightening(margin_rows, lin, 0.0)
            rows, bound = margin_rows @ matrix, -margin_rows @ offset
            if np.any(tightening):
                bound = bound - kept_tightening(rows, bound, tightening, previous)
            now = RowBlock(rows, bound)
            for model in self.models(lin):
                ground += [dataclasses.replace(block, slack=None)
                           for block in self._ground_blocks(model, period_points(model, None))]
        torques = [torque_block(model, self.efforts, None, push=self.push) for model in self.models(lin)]
        clearance = clearance_block(lin)
        # The ground's and the torques' rows hold where a braking command meets them; where none
        # does (the wheels already beyond their grip), the stop brakes without them: a stop that
        # let them give way at a price would rather coast than brake harder than they allow. The
        # obstacle rows hold too; where no braking command meets them (a row that jumped by more
        # than one period's braking takes off: a new pair, or closest features that switched),
        # the second stop lets them give way, at a price steep enough that it brakes first.
        for program, limits, obstacles in ((programs.stop, (*ground, *torques), clearance),
                                           (programs.plain_stop, (), clearance_block(lin, CLEARANCE_SLACK))):
            blocks = tuple(block for block in (now, *limits, obstacles) if block is not None)
            stop = Qp(2.0 * lin.mass_matrix, np.zeros(nv), lower, upper, blocks).with_auxiliaries().with_slacks()
            command = self._solve_stop(program, stop, previous)
            if command is not None:
                return command, ControllerStatus.SAFE_STOP
        if programs.tipping is None:
            return self.limits.decelerate(previous), ControllerStatus.SAFE_STOP
        # The least-tipping stop: one more variable s ≥ every twist of `now`, minimised.
        hessian = np.zeros((nv + 1, nv + 1))
        hessian[:nv, :nv] = 2.0 * TIPPING_EFFORT_WEIGHT * lin.mass_matrix
        blocks = (RowBlock(np.hstack([now.matrix, -np.ones((now.count, 1))]), now.bound),) + (
            () if clearance is None else
            (RowBlock(np.hstack([clearance.matrix, np.zeros((clearance.count, 1))]), clearance.bound,
                      CLEARANCE_SLACK, family=OBSTACLE),))
        tipping = Qp(hessian, self._tipping_gradient, np.append(lower, -np.inf), np.append(upper, np.inf),
                     blocks).with_slacks()
        command = self._solve_stop(programs.tipping, tipping, np.append(previous, 0.0))
        return ((command if command is not None else self.limits.decelerate(previous)),
                ControllerStatus.LEAST_TIPPING_STOP)

    def _solve_stop(self, program, qp, guess):
        """The command part of a stop program's solution, or None."""
        nv = self.robot.reduced_velocity_count
        guess = np.concatenate([guess, np.zeros(qp.size - guess.size)])
        solution = self.solvers.solve(program, qp, guess, polished=False)
        return None if solution is None else solution[:nv]

    @staticmethod
    def _pair_count(linearisation):
        """How many obstacle rows a Linearisation carries."""
        return 0 if linearisation.clearance is None else linearisation.clearance[0].shape[0]

    def _program_set(self, pairs):
        """The four programs for `pairs` obstacle rows (each takes its shape from its first Qp)."""
        return ProgramSet(main=Program(with_task=True), relaxed=Program(with_task=False),
                          stop=Program(with_task=False), plain_stop=Program(with_task=False),
                          tipping=Program(with_task=False) if self.config.enforce_stc else None)


def _padded(command, size):
    """The command followed by zeros, `size` entries: a warm start for a program's x = (v, w…, σ…)."""
    return np.concatenate([command, np.zeros(size - command.size)])
