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

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import QueryObject
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolutionResult, SolverOptions
from pydrake.systems.framework import Context

from stc_drake.planning.clearance import Clearance, ObstacleAvoidanceConfig
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.robots.robot_model import RobotModel
from stc_drake.geometry.support_polygon import normalised_variance_matrix
from stc_drake.planning.viability import (
    Linearisation,
    STABILITY_ROW_BLOCKS,
    ViabilitySettings,
    margin_twist_matrix,
    rest_twists,
    stability_rows,
)


class ControllerStatus(enum.IntEnum):
    """What the controller did in a control period."""

    OK = 0  # the QP solved: the command tracks the path within every limit, and can stop safely
    TASK_RELAXED = 1  # the path could not be tracked within the hard constraints: the command
    # follows it as closely as they allow, and can still stop safely (the centre of mass's rest
    # margin giving way as little as it can where the linearisation falls behind a fast arm)
    SAFE_STOP = 2  # no command keeps a safe stop in reach: the command brakes towards rest as
    # fast as the acceleration limits allow with the ZMP at least δ inside
    LEAST_TIPPING_STOP = 3  # not even that: the command brakes with the smallest largest twist


@dataclass
class ControllerConfig:
    """Parameters of the STC-QP controller (SI units).

    period: control period Δt (s). stability_weight: λ0 of λ(t) = λ0 sin(πt/T),
    the weight of 9 × the variance of the twists against the kinetic energy.
    enforce_stc: impose the stability conditions (the ZMP inside, a safe stop
    in reach). acceleration_scale: α_i in (0, 1] per entry of q̇_v (eq. 11), the
    wheels first; empty means 1 for all. position_gain: k_p (1/s) on the
    end-effector position error; 0 gives the paper's open-loop form.
    zmp_margin: δ (m), how far inside every edge the ZMP keeps.
    static_margin: s (m) ≥ δ, how far inside every edge the centre of mass
    keeps at rest. braking_time: T_b (s) of the brake that certifies each
    command; 0 takes the longest any joint needs to stop from its velocity
    limit, so that the brake never limits a speed the joints allow.
    obstacles: the velocity dampers that keep the robot clear of obstacles
    (ObstacleAvoidanceConfig; they act when a geometry query is given).
    """

    period: float = 0.02
    stability_weight: float = 0.05
    enforce_stc: bool = True
    acceleration_scale: list[float] = field(default_factory=list)
    position_gain: float = 5.0
    zmp_margin: float = 0.002
    static_margin: float = 0.01
    braking_time: float = 0.0
    obstacles: ObstacleAvoidanceConfig = field(default_factory=ObstacleAvoidanceConfig)


OSQP_OPTIONS = {
    "eps_abs": 1e-7,
    "eps_rel": 1e-7,
    "max_iter": 20000,
    "polishing": True,
    "warm_starting": True,
}
CONSTRAINT_TOLERANCE = 1e-5  # how far a solved QP may miss a constraint, in its own units
RELAXED_EFFORT_WEIGHT = 1e-3  # 1/kg: the nominal cost's weight when the task gives way
REST_SLACK_PENALTY = 1e3  # (m/s)² per N·m: what giving way on the rest rows costs the relaxed program,
REST_SLACK_CURVATURE = 1e3  # and per (N·m)²; far above any tracking gain, so σ > 0 only where needed
CLEARANCE_SLACK_PENALTY = 1e3  # (m/s)² per m/s: what giving way on the obstacle rows costs,
CLEARANCE_SLACK_CURVATURE = 1e3  # and per (m/s)²; far above any tracking gain, as for the rest rows
TIPPING_EFFORT_WEIGHT = 1e-3  # N·m/(kg·m²): the kinetic energy's weight in the least-tipping stop
ACCEPTED_OSQP_OUTCOMES = (SolutionResult.kSolutionFound, SolutionResult.kIterationLimit)
PROVEN_INFEASIBLE = (SolutionResult.kInfeasibleConstraints, SolutionResult.kInfeasibleOrUnbounded)


def _pair_count(linearisation):
    """How many obstacle rows a Linearisation carries."""
    return 0 if linearisation.clearance is None else linearisation.clearance[0].shape[0]


def _last_rows(rows, count):
    """The slice of the last `count` rows of (G, h)."""
    return slice(rows[0].shape[0] - count, rows[0].shape[0])


@dataclass(frozen=True)
class _ProgramSet:
    """The four programs of one row count."""

    main: "_Program"
    relaxed: "_Program"
    stop: "_Program"
    tipping: "_Program | None"


def _with_slack(hessian, gradient, lower, upper, rows, row_slice, penalty, curvature):
    """The program (hessian, gradient, lower, upper, rows) with one more variable σ ≥ 0, by
    which the rows `row_slice` may give way at the cost penalty·σ + curvature·σ²."""
    G, h = rows
    size = lower.size
    column = np.zeros((G.shape[0], 1))
    column[row_slice] = -1.0
    grown = np.zeros((size + 1, size + 1))
    grown[:size, :size] = hessian
    grown[size, size] = 2.0 * curvature
    return (grown, np.append(gradient, penalty), np.append(lower, 0.0), np.append(upper, np.inf),
            (np.hstack([G, column]), h))


def _stacked(rows, more):
    """Rows (G, h) with the rows `more` below them; either may be None or empty."""
    blocks = [block for block in (rows, more) if block is not None and block[0].shape[0]]
    if not blocks:
        return None
    return np.vstack([G for G, _ in blocks]), np.concatenate([h for _, h in blocks])


def _osqp_options(values):
    options = SolverOptions()
    for name, value in values.items():
        options.SetOption(OsqpSolver.id(), name, value)
    return options


@dataclass(frozen=True)
class _Constraints:
    """The numbers of a program's constraints for one period: a box on x, rows G x ≤ h
    (or None) and the task J v = b (or None)."""

    lower: np.ndarray
    upper: np.ndarray
    rows: tuple = None
    task: tuple = None

    def onto_box(self, x):
        """x with the solver's last digits inside its box: the limits hold exactly."""
        return np.clip(x, self.lower, self.upper)

    def met_by(self, x, tolerance=CONSTRAINT_TOLERANCE):
        """Whether x meets them all within `tolerance` (False for NaN)."""
        ok = bool(np.all(x >= self.lower - tolerance) and np.all(x <= self.upper + tolerance))
        if ok and self.rows is not None:
            G, h = self.rows
            ok = bool(np.all(G @ x <= h + tolerance))
        if ok and self.task is not None:
            J, b = self.task
            ok = bool(np.all(np.abs(J @ x[:J.shape[1]] - b) <= tolerance))
        return ok


class _Program:
    """A QP over x = (v, extra…), built once, with its numbers changed in place.

    Its constraints are a box on x, optionally the task J v = b and rows
    G x ≤ h.
    """

    def __init__(self, nv, rows, with_task, extra=0):
        self.program = MathematicalProgram()
        size = nv + extra
        self.x = self.program.NewContinuousVariables(size, "x")
        self.cost = self.program.AddQuadraticCost(np.eye(size), np.zeros(size), self.x, is_convex=True)
        self.task = None
        if with_task:
            self.task = self.program.AddLinearEqualityConstraint(np.zeros((3, nv)), np.zeros(3), self.x[:nv])
        self.box = self.program.AddBoundingBoxConstraint(np.full(size, -np.inf), np.full(size, np.inf), self.x)
        self.rows = None
        if rows:
            self.rows = self.program.AddLinearConstraint(
                np.zeros((rows, size)), np.full(rows, -np.inf), np.zeros(rows), self.x)
            self._no_lower_bound = np.full(rows, -np.inf)

    def set(self, hessian, gradient, lower, upper, rows=None, task=None):
        """Overwrites every number of the program; returns its _Constraints, to check a solution by."""
        self.cost.evaluator().UpdateCoefficients(hessian, gradient, 0.0, True)
        self.box.evaluator().set_bounds(lower, upper)
        if self.rows is not None:
            self.rows.evaluator().UpdateCoefficients(rows[0], self._no_lower_bound, rows[1])
        if self.task is not None:
            self.task.evaluator().UpdateCoefficients(*task)
        return _Constraints(lower, upper, rows if self.rows is not None else None, task)


@dataclass(frozen=True)
class StcQpResult:
    """One control period's decision: the velocity command q̇_v (rad/s), its acceleration
    q̈_v = (command − previous)/Δt (rad/s²), the predicted stability twists ū (N·m), the
    ControllerStatus, and the Linearisation it was planned on (None when read back from a
    controller's state)."""

    command: np.ndarray
    acceleration: np.ndarray
    predicted_stability_twists: np.ndarray
    status: "ControllerStatus"
    linearisation: Linearisation = None


class StcQp:
    """The STC-QP of one control period, apart from the systems framework (module docstring).

    `solve(...)` takes the configuration, the previous command, the desired
    end-effector position and velocity and the time, and returns an
    StcQpResult; `linearisation`, `plan` and `stop` are its steps. The
    programs are built once and every call overwrites all their numbers, so
    nothing carries over from one period to the next; `program` is the main
    QP without obstacle rows (the one a robot without a geometry query
    solves), holding the numbers of its last solve (for inspection).
    """

    def __init__(self, robot: RobotModel, config: ControllerConfig, duration: float):
        self.robot = robot
        self.config = config
        self.duration = float(duration)
        nv = robot.reduced_velocity_count
        ne = robot.polygon.vertex_count
        self._dt = float(config.period)
        self._alpha = np.asarray(config.acceleration_scale or [1.0] * nv, dtype=float)
        self._velocity_limits = robot.velocity_limits()
        self._acceleration_limits = robot.acceleration_limits()
        self._position_limits = robot.arm_position_limits()
        self._validate()
        self._variance = normalised_variance_matrix(ne)
        acc_lower, acc_upper = self._acceleration_limits
        # Largest change of q̇_v in one period (eq. 11).
        self._step_lower = self._dt * self._alpha * acc_lower
        self._step_upper = self._dt * self._alpha * acc_upper
        self.braking_time = self._braking_time()
        if not self.braking_time > self._dt:
            raise ValueError(f"controller.braking_time must exceed the control period ({self._dt} s), "
                             f"got {self.braking_time} s")
        self.viability = ViabilitySettings(self.braking_time, config.zmp_margin, config.static_margin)
        self.clearance = Clearance(robot, config.obstacles, self.braking_time)
        # The brake decelerates by |v|/T_b: within the limits while |v| ≤ α q̈_max T_b.
        self._brake_speed_lower = self._alpha * acc_upper * -self.braking_time
        self._brake_speed_upper = self._alpha * -acc_lower * self.braking_time
        self._no_forces = MultibodyForces(robot.plant)
        self._arm_velocities = np.array([joint.velocity_start() for joint in robot.arm_joints])
        self._build_programs(nv, ne)

    def solve(self, plant_context: Context, t: float, q: ArrayLike, previous_command: ArrayLike,
              desired_position: ArrayLike, desired_velocity: ArrayLike,
              external_force: ArrayLike | None = None, query_object: QueryObject | None = None,
              shape_facts: dict | None = None) -> StcQpResult:
        """The StcQpResult of one control period at time t (s): configuration q (m, rad),
        the previous command (rad/s), the desired end-effector position (m) and velocity
        (m/s), world frame, and an optional `external_force` on the end effector, a spatial
        force [τ; f] in the world frame at its origin (N·m, N), taken as constant over the
        period; `query_object`, a SceneGraph query placing the robot's geometry at q among the
        obstacles, for the velocity dampers, with `shape_facts` a dict that memoises what its model
        says of each shape (one per context; none: looked up afresh). `plant_context` is scratch
        (its state is overwritten)."""
        lin = self.linearisation(plant_context, q, previous_command, external_force, query_object, shape_facts)
        task_velocity = desired_velocity + self.config.position_gain * (desired_position - lin.end_effector)
        command, status = self.plan(lin, q, task_velocity, self.stability_weight(t, desired_velocity))
        A_T, B_T = self.command_twists(lin)
        return StcQpResult(command=command, acceleration=(command - previous_command) / self._dt,
                           predicted_stability_twists=A_T @ command + B_T, status=status, linearisation=lin)

    def stability_weight(self, t: float, desired_velocity: ArrayLike | None = None) -> float:
        """λ(t) = λ0 sin(πt/T) on [0, T], 0 outside, and 0 while `desired_velocity` is zero."""
        if not 0.0 <= t <= self.duration:
            return 0.0
        if desired_velocity is not None and not np.any(desired_velocity):
            return 0.0
        return self.config.stability_weight * math.sin(math.pi * t / self.duration)

    # The programs: built once, their numbers changed every period.

    def _build_programs(self, nv, ne):
        # Two sets: without obstacle rows (no geometry query), so that a robot without
        # obstacles pays nothing for them, and with `clearance.size` of them.
        self._rest_rows = slice((STABILITY_ROW_BLOCKS - 1) * ne, STABILITY_ROW_BLOCKS * ne)
        self._program_sets = {pairs: self._program_set(nv, ne, pairs) for pairs in {0, self.clearance.size}}
        self.program = self._program_sets[0].main.program
        self._solver = OsqpSolver()
        self._fallback_solver = ClarabelSolver()
        self._options = _osqp_options(OSQP_OPTIONS)
        # Polishing a solution with no active constraint makes this OSQP build print to
        # stdout whatever `verbose` says; without the task equality that can happen.
        self._unpolished_options = _osqp_options({**OSQP_OPTIONS, "polishing": False})
        self._tipping_gradient = np.concatenate([np.zeros(nv), [1.0]])

    def _program_set(self, nv, ne, pairs):
        """The four programs for `pairs` obstacle rows."""
        stc = self.config.enforce_stc
        rows = (STABILITY_ROW_BLOCKS * ne if stc else 0) + pairs
        slack = 1 if pairs else 0  # the obstacle rows' own, in the programs that may relax them
        return _ProgramSet(
            main=_Program(nv, rows, with_task=True),
            # The relaxed program's extra variables let the rest rows (and obstacle rows) give way.
            relaxed=_Program(nv, rows, with_task=False, extra=(1 if stc else 0) + slack),
            stop=_Program(nv, (ne if stc else 0) + pairs, with_task=False, extra=slack),
            tipping=_Program(nv, ne + pairs, with_task=False, extra=1 + slack) if stc else None)

    def _programs(self, pairs):
        """The programs for `pairs` obstacle rows."""
        return self._program_sets[pairs]

    def linearisation(self, plant_context: Context, q: ArrayLike, previous_command: ArrayLike,
                      external_force: ArrayLike | None = None, query_object: QueryObject | None = None,
                      shape_facts: dict | None = None) -> Linearisation:
        """The robot at configuration q after the previous command, as a Linearisation; with
        an `external_force` [τ; f] (world frame, at the end effector) in J(q)ᵀF of eq. 1, and
        the obstacle rows of `query_object` (none without one)."""
        robot, plant, dt = self.robot, self.robot.plant, self._dt
        # F^S = inertia q̈_v + products + weight (paper eq. 5), the velocity products at the
        # previous command; their change with q̇_v is `products_rate` below.
        terms = robot.dynamics_terms(plant_context, q, previous_command)
        inertia, products, weight = robot.support_wrench_terms(q, terms)
        K = robot.velocity_map(q)
        nv = robot.reduced_velocity_count
        # The wrench at rest is m g (0, 0, 1, c_y, −c_x, 0) for the centre of mass c in the
        # trunk frame, which only the arm joints move.
        world = plant.world_frame()
        com_jacobian = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, world, world)
        com_rate = RotationMatrix.MakeZRotation(-q[2]).matrix() @ com_jacobian[:, self._arm_velocities]
        static_rate = np.zeros((6, nv))
        static_rate[3, WHEEL_COUNT:] = weight[2] * com_rate[1]
        static_rate[4, WHEEL_COUNT:] = -weight[2] * com_rate[0]
        end_effector_jacobian = robot.end_effector_jacobian(plant_context) @ K
        end_effector = robot.end_effector_position(plant_context)
        if external_force is not None and np.any(external_force):
            share, share_rate = robot.external_support_terms(plant_context, q, end_effector_jacobian, external_force)
            weight, static_rate = weight + share, static_rate + share_rate  # the wrench at rest, and so the bias
        clearance = (None if query_object is None
                     else self.clearance.rows(plant_context, K, query_object, shape_facts))
        return Linearisation(
            products_rate=robot.trunk_wrench_matrix(q, self._products_rate(plant_context, q, K, previous_command)),
            mass_matrix=K.T @ terms[0],
            task_jacobian=end_effector_jacobian,
            end_effector=end_effector,
            inertia=inertia,
            bias=products + weight,
            static=weight,
            static_rate=static_rate,
            previous=np.array(previous_command, dtype=float),
            period=dt,
            clearance=None if clearance is None else (clearance.matrix, clearance.bound),
        )

    def _products_rate(self, plant_context, q, K, previous_command):
        """d/dq̇_v of the velocity products' generalized forces at the previous command (plant rows × nv).

        They are quadratic in q̇_v, so a central difference of any step is exact.
        """
        robot, plant = self.robot, self.robot.plant
        v0 = K @ previous_command
        bias0 = robot.velocity_map_bias(q, previous_command)  # K̇ q̇_v depends on the wheel rates only
        columns = []
        for k, step in enumerate(np.eye(robot.reduced_velocity_count)):
            sides = []
            for sign in (1.0, -1.0):
                bias = robot.velocity_map_bias(q, previous_command + sign * step) if k < WHEEL_COUNT else bias0
                plant.SetVelocities(plant_context, v0 + sign * K[:, k])
                sides.append(plant.CalcInverseDynamics(plant_context, bias, self._no_forces))
            columns.append(0.5 * (sides[0] - sides[1]))
        plant.SetVelocities(plant_context, v0)
        return np.column_stack(columns)

    def command_twists(self, linearisation: Linearisation) -> tuple[np.ndarray, np.ndarray]:
        """(A_T, B_T) with ū = A_T v + B_T over this period (N·m)."""
        matrix, offset = linearisation.command_wrench()
        twist_rows = self.robot.polygon.twist_matrix
        return twist_rows @ matrix, twist_rows @ offset

    def joint_box(self, q: ArrayLike, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper q̇_v allowed by the joint limits (eqs. 10–11) and the brake.

        The intersection of the velocity limits, the acceleration limits
        q̇_v,prev + Δt α q̈_l ≤ q̇_v ≤ q̇_v,prev + Δt α q̈_u, the speeds the brake can
        take off within them (|q̇_v| ≤ α q̈_max T_b), and for the arm the
        position limits: the brake moves a joint by q̇·T_b in all, so
        (q_l − q)/T_b ≤ q̇ ≤ (q_u − q)/T_b. Eq. 11's (q_u − q)/Δt would let a
        joint meet its limit at speed, where no command is left.
        """
        lower, upper = self._limit_box(previous_command, self._brake_speed_lower, self._brake_speed_upper)
        arm = q[BASE_POSE_SIZE:]
        pos_lower, pos_upper = self._position_limits
        upper[WHEEL_COUNT:] = np.minimum(upper[WHEEL_COUNT:], (pos_upper - arm) / self.braking_time)
        lower[WHEEL_COUNT:] = np.maximum(lower[WHEEL_COUNT:], (pos_lower - arm) / self.braking_time)
        return lower, upper

    def braking_box(self, previous_command: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The q̇_v a stop may command: within the velocity and acceleration limits, and no
        joint faster than before or turned round."""
        return self._limit_box(previous_command, np.minimum(previous_command, 0.0),
                               np.maximum(previous_command, 0.0))

    def _limit_box(self, previous_command, lower_bound, upper_bound):
        """The velocity limits ∩ the acceleration limits from the previous command ∩ [lower_bound, upper_bound]."""
        lower = np.maximum.reduce([self._velocity_limits[0], previous_command + self._step_lower, lower_bound])
        upper = np.minimum.reduce([self._velocity_limits[1], previous_command + self._step_upper, upper_bound])
        return lower, upper

    def plan(self, linearisation: Linearisation, q: ArrayLike, task_velocity: ArrayLike,
             weight: float) -> tuple[np.ndarray, ControllerStatus]:
        """The command (rad/s) and ControllerStatus for one period.

        task_velocity: the end-effector velocity asked of J_v v (m/s, world).
        weight: λ of this period.
        """
        lin, previous = linearisation, linearisation.previous
        stc = self.config.enforce_stc
        rows = _stacked(stability_rows(lin, self.robot.polygon, self.viability) if stc else None, lin.clearance)
        programs = self._programs(_pair_count(lin))
        rest, rest_offset = rest_twists(lin, self.robot.polygon, self.braking_time)
        weighted = weight * (rest.T @ self._variance)
        hessian = 2.0 * (lin.mass_matrix + weighted @ rest)
        gradient = 2.0 * (weighted @ rest_offset)
        lower, upper = self.joint_box(q, previous)
        if np.all(lower <= upper):  # else the limits alone leave no command
            constraints = programs.main.set(hessian, gradient, lower, upper, rows, (lin.task_jacobian, task_velocity))
            command = self._solve(programs.main, constraints, previous, self._options)
            if command is not None:
                return command, ControllerStatus.OK
            command = self._solve_relaxed(lin, task_velocity, hessian, gradient, lower, upper, rows)
            if command is not None:
                return command, ControllerStatus.TASK_RELAXED
        return self.stop(lin)

    def _solve_relaxed(self, lin, task_velocity, hessian, gradient, lower, upper, rows):
        """The command closest to the task within the hard constraints, or None.

        Two kinds of rows may give way, each by a slack σ ≥ 0 at a steep cost,
        so that σ > 0 only where no command meets them: with the stability
        conditions on, the rest rows (when the arm has moved faster than the
        linearisation of its rest configuration can follow, the centre of
        mass's rest margin gives way as little as it can, while the ZMP's do
        not); and the obstacle rows (where the closest features of two shapes
        switch, or the base turns, faster than their linearisation follows).
        """
        J = lin.task_jacobian
        problem = (2.0 * J.T @ J + RELAXED_EFFORT_WEIGHT * hessian,
                   -2.0 * J.T @ task_velocity + RELAXED_EFFORT_WEIGHT * gradient, lower, upper, rows)
        if self.config.enforce_stc:
            problem = _with_slack(*problem, self._rest_rows, REST_SLACK_PENALTY, REST_SLACK_CURVATURE)
        pairs = _pair_count(lin)
        if pairs:
            problem = _with_slack(*problem, _last_rows(rows, pairs), CLEARANCE_SLACK_PENALTY, CLEARANCE_SLACK_CURVATURE)
        relaxed = self._programs(pairs).relaxed
        guess = np.concatenate([lin.previous, np.zeros(problem[2].size - lower.size)])
        solution = self._solve(relaxed, relaxed.set(*problem), guess, self._unpolished_options, clarabel_first=True)
        return None if solution is None else solution[:lower.size]

    def stop(self, linearisation: Linearisation) -> tuple[np.ndarray, ControllerStatus]:
        """The command (rad/s) and status of a stop from the previous command.

        SAFE_STOP: the smallest kinetic energy within the braking box with the
        ZMP δ inside over the period. LEAST_TIPPING_STOP when no braking
        command keeps that: the one with the smallest largest twist (or, should
        even the braking box be empty, each joint braked on its own). Both keep
        the obstacle rows, which give way as in `_solve_relaxed` where they must.
        """
        lin, previous = linearisation, linearisation.previous
        nv = previous.size
        lower, upper = self.braking_box(previous)
        if not np.all(lower <= upper):
            return self._decelerate(previous), ControllerStatus.LEAST_TIPPING_STOP
        now = None
        if self.config.enforce_stc:
            margin_rows = margin_twist_matrix(self.robot.polygon, self.config.zmp_margin)
            matrix, offset = lin.command_wrench()
            now = (margin_rows @ matrix, -margin_rows @ offset)
        pairs = _pair_count(lin)
        programs = self._programs(pairs)
        problem = (2.0 * lin.mass_matrix, np.zeros(nv), lower, upper, _stacked(now, lin.clearance))
        command = self._solve_stop(programs.stop, problem, previous, pairs)
        if command is not None:
            return command, ControllerStatus.SAFE_STOP
        if programs.tipping is None:
            return self._decelerate(previous), ControllerStatus.SAFE_STOP
        hessian = np.zeros((nv + 1, nv + 1))
        hessian[:nv, :nv] = 2.0 * TIPPING_EFFORT_WEIGHT * lin.mass_matrix
        tipping_rows = _stacked((np.hstack([now[0], -np.ones((now[0].shape[0], 1))]), now[1]),
                                None if lin.clearance is None else
                                (np.hstack([lin.clearance[0], np.zeros((pairs, 1))]), lin.clearance[1]))
        problem = (hessian, self._tipping_gradient, np.append(lower, -np.inf), np.append(upper, np.inf), tipping_rows)
        command = self._solve_stop(programs.tipping, problem, np.append(previous, 0.0), pairs)
        return (command if command is not None else self._decelerate(previous)), ControllerStatus.LEAST_TIPPING_STOP

    def _solve_stop(self, qp, problem, guess, pairs):
        """The command part of a stop program's solution, its `pairs` obstacle rows given a slack; or None."""
        nv = self.robot.reduced_velocity_count
        if pairs:
            problem = _with_slack(*problem, _last_rows(problem[4], pairs), CLEARANCE_SLACK_PENALTY,
                                  CLEARANCE_SLACK_CURVATURE)
        guess = np.concatenate([guess, np.zeros(problem[2].size - guess.size)])
        solution = self._solve(qp, qp.set(*problem), guess, self._unpolished_options)
        return None if solution is None else solution[:nv]

    def _solve(self, qp, constraints, initial_guess, options, clarabel_first=False):
        """The solution of `qp` if a solver finds one that meets its `constraints`, else None.

        OSQP first; its answer is used if it meets the constraints, even when it
        stopped at its iteration limit. Unless OSQP proved the program
        infeasible, Clarabel then solves the same program. With `clarabel_first`
        (the relaxed program, whose steep slack prices take OSQP thousands of
        iterations and Clarabel a few dozen) the order is the other way round.
        """
        if clarabel_first:
            solution = self._solve_with_clarabel(qp, constraints)
            if solution is not None:
                return solution
        result = self._solver.Solve(qp.program, initial_guess, options)
        outcome = result.get_solution_result()
        if outcome in ACCEPTED_OSQP_OUTCOMES and constraints.met_by(result.get_x_val()):
            return constraints.onto_box(result.get_x_val())
        if outcome in PROVEN_INFEASIBLE or clarabel_first:
            return None
        return self._solve_with_clarabel(qp, constraints)

    def _solve_with_clarabel(self, qp, constraints):
        """Clarabel's solution of `qp` if it meets its `constraints`, else None."""
        result = self._fallback_solver.Solve(qp.program)
        if result.is_success() and constraints.met_by(result.get_x_val()):
            return constraints.onto_box(result.get_x_val())
        return None

    def _decelerate(self, previous):
        """The command one period closer to rest, each joint braked on its own."""
        return np.where(previous > 0, np.maximum(previous + self._step_lower, 0.0),
                        np.minimum(previous + self._step_upper, 0.0))

    def _braking_time(self):
        """T_b (s): the configured one, or the longest any joint takes to stop from its velocity limit."""
        if self.config.braking_time > 0:
            return float(self.config.braking_time)
        (v_lower, v_upper), (a_lower, a_upper) = self._velocity_limits, self._acceleration_limits
        return float(np.max(np.maximum(v_upper / (self._alpha * -a_lower), -v_lower / (self._alpha * a_upper))))

    def _validate(self):
        config, nv = self.config, self.robot.reduced_velocity_count
        if not (np.isfinite(config.period) and config.period > 0):
            raise ValueError(f"controller.period must be positive and finite, got {config.period}")
        if not (np.isfinite(config.stability_weight) and config.stability_weight >= 0):
            raise ValueError(
                f"controller.stability_weight must be finite and ≥ 0, got {config.stability_weight}")
        if not (np.isfinite(config.position_gain) and config.position_gain >= 0):
            raise ValueError(f"controller.position_gain must be finite and ≥ 0, got {config.position_gain}")
        alpha = np.asarray(config.acceleration_scale or [1.0] * nv, dtype=float)
        if alpha.shape != (nv,):
            raise ValueError(f"controller.acceleration_scale needs {nv} entries (one per wheel and "
                             f"arm joint), got {len(config.acceleration_scale)}")
        if not np.all((alpha > 0) & (alpha <= 1)):
            raise ValueError(f"controller.acceleration_scale entries must lie in (0, 1], got {alpha.tolist()}")
        if not (np.isfinite(config.zmp_margin) and config.zmp_margin >= 0):
            raise ValueError(f"controller.zmp_margin must be finite and ≥ 0 (m), got {config.zmp_margin}")
        if not (np.isfinite(config.static_margin) and config.static_margin >= config.zmp_margin):
            raise ValueError(f"controller.static_margin must be finite and at least controller.zmp_margin "
                             f"({config.zmp_margin} m), got {config.static_margin}")
        if not (np.isfinite(config.braking_time) and config.braking_time >= 0):
            raise ValueError(f"controller.braking_time must be finite and ≥ 0 (s; 0 picks it from the "
                             f"joint limits), got {config.braking_time}")
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"the path duration must be positive and finite, got {self.duration}")
