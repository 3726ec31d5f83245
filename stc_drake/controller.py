"""The STC-QP planner of the paper (eqs. 10–16) as a discrete Drake system.

Every control period Δt it solves, for the reduced velocity q̇_v and the
stability twists ū of the support polygon's edges,

    minimise    q̇_vᵀ M_v q̇_v + λ(t) ūᵀ A ū                     (eq. 14)
    subject to  J_v q̇_v = ẋ_d + k_p (x_d − x)                     (eq. 15, task)
                ū = A_T q̇_v + B_T                                (eq. 15, twists)
                joint position, velocity, acceleration limits    (eqs. 10–11, the
                                     position bound tightened by the braking distance)
                ū ≤ 0                              (eq. 16, when STC is on)

with M_v = Kᵀ M K the inertia seen by q̇_v, A of eq. 13, λ(t) = λ0 sin(πt/T)
and the twists linearised in q̇_v through q̈_v ≈ (q̇_v − q̇_v,prev)/Δt.

The program handed to OSQP has ū eliminated through its defining equality:

    minimise    q̇_vᵀ (M_v + λ A_Tᵀ A A_T) q̇_v + 2λ B_Tᵀ A A_T q̇_v
    subject to  the task, the joint limits, and A_T q̇_v ≤ −B_T (STC),

the same problem with half the solve time; ū = A_T q̇_v + B_T afterwards.

When no command meets the task within the hard constraints (joint limits and,
with STC, ū ≤ 0), a second program drops the task equality and minimises
‖J_v q̇_v − ẋ_task‖² + ε (the cost above) instead: the task gives way, the hard
constraints do not. Every solution is checked against the hard constraints
before it is used; if neither program yields one, the robot decelerates within
the acceleration limits.
"""

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.systems.framework import LeafSystem

from stc_drake.kinematics import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.ports import eval_finite_inputs
from stc_drake.stability import variance_matrix


class ControllerStatus(enum.IntEnum):
    """What the controller did in a control period."""

    OK = 0  # the QP solved: the command tracks the path within every limit
    TASK_RELAXED = 1  # the path could not be tracked within the limits (and ū ≤ 0): the
    # command follows it as closely as they allow
    SAFE_STOP = 2  # no command satisfies the limits and ū ≤ 0, or the solver failed: the
    # command decelerates towards rest within the acceleration limits


@dataclass
class ControllerConfig:
    """Parameters of the STC-QP controller.

    period: control period Δt (s). stability_weight: λ0 of λ(t) = λ0 sin(πt/T)
    (the weight of the twists' variance against the kinetic energy).
    enforce_stc: impose ū ≤ 0. acceleration_scale: α_i in (0, 1] per entry of
    q̇_v (eq. 11), the wheels first; empty means 1 for all. position_gain: k_p (1/s) on the end-effector position error;
    0 gives the paper's open-loop form.
    """

    period: float = 0.02
    stability_weight: float = 0.005
    enforce_stc: bool = True
    acceleration_scale: list[float] = field(default_factory=list)
    position_gain: float = 5.0


OSQP_OPTIONS = {
    "eps_abs": 1e-7,
    "eps_rel": 1e-7,
    "max_iter": 20000,
    "polishing": True,
    "warm_starting": True,
}
CONSTRAINT_TOLERANCE = 1e-5  # how far a solved QP may miss a constraint, in its own units
RELAXED_EFFORT_WEIGHT = 1e-3  # 1/kg: the nominal cost's weight when the task gives way


def braking_speed(distance, deceleration, dt):
    """The largest speed v (rad/s) with v·Δt + v²/(2a) ≤ distance: moving at v for one
    period and then braking at a (rad/s²) per period stops within `distance` (rad).

    The bound holds again after each braking step, so it never leaves the joint
    without a feasible command; beyond the limit (distance < 0) it asks to move
    back within one period.
    """
    distance = np.asarray(distance, dtype=float)
    inside = np.maximum(distance, 0.0)
    stopping = deceleration * (np.sqrt(dt * dt + 2.0 * inside / deceleration) - dt)
    return np.where(distance >= 0.0, stopping, distance / dt)


def _osqp_options(values):
    options = SolverOptions()
    for name, value in values.items():
        options.SetOption(OsqpSolver.id(), name, value)
    return options


class _HardConstrainedProgram:
    """A QP over q̇_v with the hard constraints: the joint box and, with STC, ū ≤ 0.

    Built once; its cost (and task, if it has one) are updated in place.
    """

    def __init__(self, nv, ne, enforce_stc, velocity_limits, with_task):
        self.program = MathematicalProgram()
        qdot = self.program.NewContinuousVariables(nv, "qdot_v")
        self.cost = self.program.AddQuadraticCost(np.eye(nv), np.zeros(nv), qdot, is_convex=True)
        self.task = None
        if with_task:
            self.task = self.program.AddLinearEqualityConstraint(np.zeros((3, nv)), np.zeros(3), qdot)
        # Eqs. 10–11 bound each entry of q̇_v three times (velocity, acceleration,
        # position); one box holding their intersection is the same feasible set.
        self.box = self.program.AddBoundingBoxConstraint(*velocity_limits, qdot)
        self.stc = None
        if enforce_stc:  # ū = A_T q̇_v + B_T ≤ 0
            self.stc = self.program.AddLinearConstraint(
                np.zeros((ne, nv)), np.full(ne, -np.inf), np.zeros(ne), qdot)
        self._no_lower_bound = np.full(ne, -np.inf)

    def set_hard_constraints(self, lower, upper, A_T, B_T):
        self.box.evaluator().set_bounds(lower, upper)
        if self.stc is not None:
            self.stc.evaluator().UpdateCoefficients(A_T, self._no_lower_bound, -B_T)


class StcQpController(LeafSystem):
    """Tracks an end-effector path with reduced velocities that keep the ZMP inside.

    Inputs: `configuration` q = (x_t, y_t, θ_t, q_m…) (m, rad);
    `end_effector_desired_position` (m) and `end_effector_desired_velocity`
    (m/s), world frame. Outputs, all from state (no direct feedthrough):
    `velocity_command` q̇_v = (ω_L, ω_R, q̇_m…) (rad/s), `acceleration` q̈_v of the
    last step (rad/s²), `predicted_stability_twists` ū (N·m) and `status`
    (a ControllerStatus).

    `program` is the QP as built once; every period overwrites all its
    coefficients before solving, so between updates it shows the last period's
    problem (for inspection only; nothing carries over from it).
    """

    def __init__(self, robot, config, duration):
        super().__init__()
        self.robot = robot
        self.config = config
        self.duration = float(duration)
        self._validate()
        nv = robot.reduced_velocity_count
        ne = robot.polygon.vertex_count
        self._dt = float(config.period)
        self._alpha = np.asarray(config.acceleration_scale or [1.0] * nv, dtype=float)
        self._velocity_limits = robot.velocity_limits()
        self._acceleration_limits = robot.acceleration_limits()
        self._position_limits = robot.arm_position_limits()
        self._variance = variance_matrix(ne)
        acc_lower, acc_upper = self._acceleration_limits
        # Largest change of q̇_v in one period (eq. 11), and the arm's braking rates.
        self._step_lower = self._dt * self._alpha * acc_lower
        self._step_upper = self._dt * self._alpha * acc_upper
        self._arm_braking = np.concatenate([  # towards the upper, then the lower limit
            -self._step_lower[WHEEL_COUNT:] / self._dt, self._step_upper[WHEEL_COUNT:] / self._dt])

        self._configuration_input = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self._position_input = self.DeclareVectorInputPort("end_effector_desired_position", 3)
        self._velocity_input = self.DeclareVectorInputPort("end_effector_desired_velocity", 3)

        self._command_state = self.DeclareDiscreteState(nv)
        self._acceleration_state = self.DeclareDiscreteState(nv)
        self._twist_state = self.DeclareDiscreteState(ne)
        self._status_state = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        self._command_output = self.DeclareStateOutputPort("velocity_command", self._command_state)
        self._acceleration_output = self.DeclareStateOutputPort("acceleration", self._acceleration_state)
        self._twist_output = self.DeclareStateOutputPort("predicted_stability_twists", self._twist_state)
        self._status_output = self.DeclareStateOutputPort("status", self._status_state)

        plant = robot.plant
        self._plant_context_cache = robot.declare_plant_context_cache(self)
        self._no_forces = MultibodyForces(plant)
        self._build_program(nv, ne)

    # Ports.

    def get_configuration_input_port(self):
        return self._configuration_input

    def get_end_effector_desired_position_input_port(self):
        return self._position_input

    def get_end_effector_desired_velocity_input_port(self):
        return self._velocity_input

    def get_velocity_command_output_port(self):
        return self._command_output

    def get_acceleration_output_port(self):
        return self._acceleration_output

    def get_predicted_stability_twists_output_port(self):
        return self._twist_output

    def get_status_output_port(self):
        return self._status_output

    def set_previous_command(self, context, command):
        """Sets the command of the last period (rad/s), from which the next one starts."""
        context.SetDiscreteState(self._command_state, np.asarray(command, dtype=float))

    def stability_weight(self, t):
        """λ(t) = λ0 sin(πt/T) on [0, T], 0 outside."""
        if not 0.0 <= t <= self.duration:
            return 0.0
        return self.config.stability_weight * math.sin(math.pi * t / self.duration)

    # The program: built once, its numbers changed every period.

    def _build_program(self, nv, ne):
        self._main = _HardConstrainedProgram(nv, ne, self.config.enforce_stc, self._velocity_limits, True)
        self._relaxed = _HardConstrainedProgram(nv, ne, self.config.enforce_stc, self._velocity_limits, False)
        self.program = self._main.program
        self._solver = OsqpSolver()
        self._options = _osqp_options(OSQP_OPTIONS)
        # Polishing a solution with no active constraint makes this OSQP build print to
        # stdout whatever `verbose` says; without the task equality that can happen.
        self._relaxed_options = _osqp_options({**OSQP_OPTIONS, "polishing": False})

    def linearisation(self, plant_context, q, previous_command):
        """The task and twist matrices of the QP at configuration q.

        Returns a dict: M_v (nv × nv), J_v (3 × nv), x (end-effector position, m),
        A_T (ne × nv) and B_T (ne) with ū = A_T q̇_v + B_T.
        """
        robot, plant, dt = self.robot, self.robot.plant, self._dt
        K = robot.set_state(plant_context, q, previous_command)
        MK = plant.CalcMassMatrix(plant_context) @ K
        # F^S = M v̇ + C(q, v) v − τ_g on the trunk's rows (paper eq. 5), with
        # v̇ = K q̈_v + K̇ q̇_v and q̈_v = (q̇_v − q̇_v,prev)/Δt; C and K̇ at the previous command.
        vdot_at_zero_command = robot.velocity_map_bias(q, previous_command) - K @ previous_command / dt
        bias = (plant.CalcInverseDynamics(plant_context, vdot_at_zero_command, self._no_forces)
                - plant.CalcGravityGeneralizedForces(plant_context))
        twists = robot.polygon.twist_matrix @ robot.trunk_wrench_matrix(
            q, np.column_stack([MK / dt, bias]))
        return {
            "M_v": K.T @ MK,
            "J_v": robot.end_effector_jacobian(plant_context) @ K,
            "x": robot.end_effector_position(plant_context),
            "A_T": twists[:, :-1],
            "B_T": twists[:, -1],
        }

    def joint_box(self, q, previous_command):
        """Lower and upper q̇_v allowed by the joint limits (eqs. 10–11).

        The intersection of the velocity limits, the acceleration limits
        q̇_v,prev + Δt α q̈_l ≤ q̇_v ≤ q̇_v,prev + Δt α q̈_u, and for the arm the
        position limits. The position bound is eq. 11's (q_u − q)/Δt tightened by
        the braking distance: a joint only moves as fast as it can still stop
        before its limit at the scaled acceleration limit, so that a limit is
        never met at speed (where eq. 11 alone leaves no feasible command).
        """
        lower = np.maximum(self._velocity_limits[0], previous_command + self._step_lower)
        upper = np.minimum(self._velocity_limits[1], previous_command + self._step_upper)
        arm = q[BASE_POSE_SIZE:]
        pos_lower, pos_upper = self._position_limits
        n = arm.size
        speeds = braking_speed(np.concatenate([pos_upper - arm, arm - pos_lower]), self._arm_braking, self._dt)
        upper[WHEEL_COUNT:] = np.minimum(upper[WHEEL_COUNT:], speeds[:n])
        lower[WHEEL_COUNT:] = np.maximum(lower[WHEEL_COUNT:], -speeds[n:])
        return lower, upper

    def _update(self, context, discrete_state):
        q, desired_position, desired_velocity = eval_finite_inputs(
            self, context, (self._configuration_input, self._position_input, self._velocity_input))
        previous = context.get_discrete_state(self._command_state).get_value()
        plant_context = self.robot.scratch_plant_context(self._plant_context_cache, context)

        terms = self.linearisation(plant_context, q, previous)
        A_T, B_T = terms["A_T"], terms["B_T"]
        lower, upper = self.joint_box(q, previous)
        command, status = None, ControllerStatus.SAFE_STOP
        if np.all(lower <= upper):  # else the limits alone leave no command
            weighted = self.stability_weight(context.get_time()) * (A_T.T @ self._variance)
            hessian = 2.0 * (terms["M_v"] + weighted @ A_T)
            gradient = 2.0 * (weighted @ B_T)
            task_velocity = desired_velocity + self.config.position_gain * (desired_position - terms["x"])
            main = self._main
            main.cost.evaluator().UpdateCoefficients(hessian, gradient, 0.0, True)
            main.task.evaluator().UpdateCoefficients(terms["J_v"], task_velocity)
            command = self._solve(main, lower, upper, A_T, B_T, previous, self._options)
            status = ControllerStatus.OK
            if command is None:
                J = terms["J_v"]
                self._relaxed.cost.evaluator().UpdateCoefficients(
                    2.0 * J.T @ J + RELAXED_EFFORT_WEIGHT * hessian,
                    -2.0 * J.T @ task_velocity + RELAXED_EFFORT_WEIGHT * gradient, 0.0, True)
                command = self._solve(self._relaxed, lower, upper, A_T, B_T, previous, self._relaxed_options)
                status = ControllerStatus.TASK_RELAXED
        if command is None:
            command, status = self._decelerate(previous), ControllerStatus.SAFE_STOP
        discrete_state.get_mutable_vector(self._command_state).SetFromVector(command)
        discrete_state.get_mutable_vector(self._acceleration_state).SetFromVector(
            (command - previous) / self._dt)
        discrete_state.get_mutable_vector(self._twist_state).SetFromVector(A_T @ command + B_T)
        discrete_state.get_mutable_vector(self._status_state).SetAtIndex(0, float(status))

    def _solve(self, qp, lower, upper, A_T, B_T, initial_guess, options):
        """The solution of `qp` if it solved and meets the hard constraints, else None."""
        qp.set_hard_constraints(lower, upper, A_T, B_T)
        result = self._solver.Solve(qp.program, initial_guess, options)
        if not result.is_success():
            return None
        command = result.get_x_val()  # the program's only variables are q̇_v
        if not np.isfinite(command.sum()):
            return None
        inside = np.all(command >= lower - CONSTRAINT_TOLERANCE) and np.all(command <= upper + CONSTRAINT_TOLERANCE)
        if qp.stc is not None:
            inside = inside and np.all(A_T @ command + B_T <= CONSTRAINT_TOLERANCE)
        return command if inside else None

    def _decelerate(self, previous):
        """The command one period closer to rest, within the scaled acceleration limits."""
        return np.where(previous > 0, np.maximum(previous + self._step_lower, 0.0),
                        np.minimum(previous + self._step_upper, 0.0))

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
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"the path duration must be positive and finite, got {self.duration}")
