"""The STC-QP planner of the paper (eqs. 10–16), made viable, apart from the systems framework.

Every control period Δt it solves, for the reduced velocity v = q̇_v,

    minimise    vᵀ M_v v + λ(t) ū_restᵀ Â ū_rest           (eq. 14)
    subject to  J_v v = ẋ_d + k_p (x_d − x)                  (eq. 15, task)
                joint velocity and acceleration limits      (eqs. 10–11, `joint_box`)
                the rows of its recipe's families           (`rows`: the ZMP δ inside over the
                                                             period and the brake after it, the
                                                             brake's rest, the ground's forces,
                                                             the joints' torques, the obstacles)

with M_v = Kᵀ M K the inertia seen by q̇_v and the rows linearised in v through
q̈_v ≈ (v − v_prev)/Δt (`linearisation`). The variance term is taken at the brake's rest
configuration, Â = (3/n)² A of eq. 13 so that λ weighs 9 × the variance for any number of
edges n, with λ(t) = λ0 sin(πt/T) while the path asks the end effector to move and 0 while
it asks it to stay ("if the robot is static, λ will be zero").

When no command meets the task within the rows, a second program drops the task equality and
follows it in least squares, the rows that have a slack price giving way as little as they can
(TASK_RELAXED); when no command keeps the brake certified either, a third brakes towards rest
as fast as the limits allow with the families' stopping rows (SAFE_STOP), a fourth with the
essential ones alone; if even that cannot be, a fifth brakes with the smallest largest twist
(LEAST_TIPPING_STOP). Given the trunk's measured tilt, a robot tilted off a support recovers
instead (RECOVERING: `recovery`), or, with the recovery off, says so (TILTED). Every solution
is checked against its constraints before it is used (`solvers`).
"""

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from pydrake.geometry import QueryObject

from stc_drake.config.planner import ControllerConfig
from stc_drake.geometry.arrays import checked_number, checked_vector
from stc_drake.geometry.differential_drive import BASE_POSE_SIZE, WHEEL_COUNT
from stc_drake.geometry.support_polygon import normalised_variance_matrix
from stc_drake.planning.clearance import Clearance
from stc_drake.planning.decision import ControllerStatus, StcQpResult
from stc_drake.planning.estimator import EstimatorSettings, steady_gain
from stc_drake.planning.ground_forces import GroundContacts, block_shortfall
from stc_drake.planning.joint_box import JointBox
from stc_drake.planning.linearisation import Linearisation
from stc_drake.planning.linearising import Linearising
from stc_drake.planning.pivot import pivot_terms
from stc_drake.planning.qp import BINDING_TOLERANCE, JOINT_LIMITS, RowBlock
from stc_drake.planning.recipe import has_stability_rows, has_variance_term, planner_uncertainty, stc_recipe
from stc_drake.planning.recovery import RECOVERY_EFFORT_WEIGHT, Recovery
from stc_drake.planning.rows import Phase, RowFamily, binding_names
from stc_drake.planning.rows.push_energy import PushEnergyRows
from stc_drake.planning.rows.rest import rest_twists
from stc_drake.planning.rows.uncertainty import StateChanges
from stc_drake.planning.rows.zmp import ZMP
from stc_drake.planning.solvers import SolverCascade
from stc_drake.planning.tilt import TILT_SIZE, Stance, stance
from stc_drake.planning.workspace import LEAST_TIPPING, MAIN, PLAIN_STOP, RECOVER, RELAXED, STOP, Workspace
from stc_drake.robots.robot_model import RobotModel

__all__ = ["ControllerStatus", "StcQp", "StcQpResult"]  # the decision's types are StcQp's words too

SPATIAL_FORCE_SIZE = 6  # [τ; f]
SMOOTHNESS_WITH_NOISE = 0.03  # controller.smoothness_weight where the state is measured with noise
NOISE_DEVIATIONS = 3.0  # a relaxed period within this many deviations of the state's error is the noise's
RELAXED_EFFORT_WEIGHT = 1e-3  # 1/kg: the nominal cost's weight when the task gives way
TIPPING_EFFORT_WEIGHT = 1e-3  # N·m/(kg·m²): the kinetic energy's weight in the least-tipping stop


class StcQp:
    """The STC-QP of one control period, apart from the systems framework (module docstring):
    its cost, its box, its recipe of row families and its cascade of programs.

    `solve(...)` takes the configuration, the previous command, the desired end-effector
    position and velocity and the time, and returns an StcQpResult; `linearisation`, `plan` and
    `stop` are its steps. The settings are checked when the scenario is resolved
    (`stc_drake.simulation.resolve`), not here. The arrays given to `solve`, `linearisation` and
    `noise_speed` are checked for their shapes and for NaN and ±inf; `solve_unchecked` skips
    that for a caller that has checked them (the StcQpController), and `plan`, `recover` and
    `stop`, the steps `solve` takes every period, take its checked arrays as they are. A caller
    that solves in several contexts at once gives each its own `workspace` (`new_workspace()`;
    the StcQpController keeps one per context); without one, this StcQp's own is used.

    Args:
        robot: The RobotModel.
        config: The controller's settings, with its period Δt (s).
        duration: T (s) of λ(t), the path's duration.
        recipe: The row families (`rows`), in the order of their rows; None for those of
            `config` (`recipe.stc_recipe`).

    Attributes:
        recipe: The row families.
        binding_families: The names the recipe's rows bind under, then "joint_limits".
    """

    def __init__(self, robot: RobotModel, config: ControllerConfig, duration: float,
                 recipe: Sequence[RowFamily] | None = None):
        self.robot, self.config, self.duration = robot, config, float(duration)
        self._dt = float(config.period)
        self.limits = JointBox(robot, config)
        self.braking_time = self.limits.braking_time
        self.uncertainty = planner_uncertainty(robot, config, self.limits)
        self.recipe = tuple(stc_recipe(robot, config, self.uncertainty) if recipe is None else recipe)
        self.binding_families = binding_names(self.recipe)
        self.clearance = Clearance(robot, config.obstacles, self.braking_time)
        self.linearise = Linearising(robot, self._dt, self.braking_time, push_terms=self.uncertainty.push is not None,
                                     pivot_terms=any(isinstance(family, PushEnergyRows) for family in self.recipe))
        self.recovery = Recovery(config.recovery, enabled=has_stability_rows(config))
        self._wheel_supports = GroundContacts.of(robot.polygon, robot.geometry).wheels
        self.solvers = SolverCascade(config.solver)
        self._variance = normalised_variance_matrix(robot.polygon.vertex_count)
        self._variance_weighed = has_variance_term(config)
        self._state_error = state_error(robot, config.estimator)
        self.smoothness_weight = (config.smoothness_weight if config.smoothness_weight is not None
                                  else SMOOTHNESS_WITH_NOISE if self._state_error is not None else 0.0)
        steps = np.maximum(-self.limits.step_lower, self.limits.step_upper)
        self._change_scales = (steps.max() / steps) ** 2  # (s_max/s_i)²
        self._workspace = self.new_workspace()

    def new_workspace(self) -> Workspace:
        """A fresh Workspace for one context."""
        return Workspace(self.robot)

    def solve(self, t: float, q: ArrayLike, previous_command: ArrayLike, desired_position: ArrayLike,
              desired_velocity: ArrayLike, *, external_force: ArrayLike | None = None,
              query_object: QueryObject | None = None, workspace: Workspace | None = None,
              tilt: ArrayLike | None = None, was_recovering: bool = False) -> StcQpResult:
        """The StcQpResult of one control period at time t (s): q (m, rad), the previous q̇_v
        (rad/s), the end effector's desired position (m) and velocity (m/s) in the world; the
        trunk's measured tilt (φ, ϑ, ω_x, ω_y) (rad, rad/s; `tilt`), or None for a robot on
        all its supports, and whether the last period recovered; the rest as `linearisation`'s.

        Raises:
            ValueError: Naming the first argument that has the wrong shape or an entry that is
                NaN or ±inf; or if a robot shape touches an obstacle in `query_object`
                (`Clearance.rows`).
        """
        what = "StcQp.solve"
        t = checked_number(t, f"{what}: t", "the time in s")
        q, previous_command = self._checked_state(what, q, previous_command)
        desired_position = checked_vector(desired_position, 3, f"{what}: desired_position",
                                          "the end effector's desired position in m, world frame")
        desired_velocity = checked_vector(desired_velocity, 3, f"{what}: desired_velocity",
                                          "the end effector's desired velocity in m/s, world frame")
        external_force = self._checked_force(what, external_force)
        if tilt is not None:
            tilt = checked_vector(tilt, TILT_SIZE, f"{what}: tilt",
                                  "the trunk's tilt (φ, ϑ, ω_x, ω_y) in rad and rad/s")
        return self.solve_unchecked(t, q, previous_command, desired_position, desired_velocity,
                                    external_force=external_force, query_object=query_object, workspace=workspace,
                                    tilt=tilt, was_recovering=was_recovering)

    def solve_unchecked(self, t: float, q: np.ndarray, previous_command: np.ndarray, desired_position: np.ndarray,
                        desired_velocity: np.ndarray, *, external_force: np.ndarray | None = None,
                        query_object: QueryObject | None = None, workspace: Workspace | None = None,
                        tilt: np.ndarray | None = None, was_recovering: bool = False) -> StcQpResult:
        """`solve` for arguments that are float arrays of the right shapes, every entry finite,
        unchecked: what the StcQpController calls every period with its inputs, which its ports
        size and it checks finite. Arguments, result and errors as `solve`'s."""
        workspace = workspace or self._workspace
        lin = self._linearisation(q, previous_command, external_force, query_object, workspace)
        task_velocity = desired_velocity + self.config.position_gain * (desired_position - lin.end_effector)
        standing = None if tilt is None else stance(self.robot.polygon, tilt)
        binding = unmet = frozenset()
        if self.recovery.recovering(standing, was_recovering):
            command, status = self.recover(lin, q, standing, workspace=workspace)
        else:
            command, status, names = self.plan(lin, q, task_velocity, self.stability_weight(t, desired_velocity),
                                               workspace=workspace)
            stopped = status in (ControllerStatus.SAFE_STOP, ControllerStatus.LEAST_TIPPING_STOP)
            binding, unmet = (frozenset(), names) if stopped else (names, frozenset())
            if self.recovery.tilted(standing) and status in (ControllerStatus.OK, ControllerStatus.TASK_RELAXED):
                status = ControllerStatus.TILTED
        matrix, offset = lin.command_wrench()
        within_noise = (status == ControllerStatus.TASK_RELAXED and self._state_error is not None and
                        np.linalg.norm(lin.task_jacobian @ command - task_velocity) <= self.noise_speed(lin, q))
        return StcQpResult(command=command, acceleration=(command - previous_command) / self._dt,
                           predicted_stability_twists=self.robot.polygon.twist_matrix @ (matrix @ command + offset),
                           status=status, linearisation=lin, binding=binding, unmet=unmet,
                           within_noise=within_noise)

    def noise_speed(self, linearisation: Linearisation, q: ArrayLike) -> float:
        """The end-effector speed (m/s) that the position feedback asks for the state's own error,
        NOISE_DEVIATIONS times its deviation: k_p ‖∂p/∂q ε‖, ε the error of each coordinate of the
        state planned from (the estimate's, σ √(L/(2 − L)), or the measurement's σ where it is
        planned from as it is; `controller.estimator`), 0 without noise; q (m, rad) is where
        `linearisation` is.

        Raises:
            ValueError: If q has the wrong shape or an entry that is NaN or ±inf.
        """
        q = checked_vector(q, self.robot.configuration_size, "StcQp.noise_speed: q", self._configuration_meaning)
        if self._state_error is None:
            return 0.0
        lever = linearisation.end_effector - np.array([q[0], q[1], 0.0])
        per_coordinate = np.column_stack([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-lever[1], lever[0], 0.0],
                                          linearisation.task_jacobian[:, WHEEL_COUNT:]])  # ∂p/∂q (m per m, rad)
        deviation = np.linalg.norm(np.linalg.norm(per_coordinate, axis=0) * self._state_error)
        return NOISE_DEVIATIONS * self.config.position_gain * float(deviation)

    def stability_weight(self, t: float, desired_velocity: ArrayLike | None = None) -> float:
        """λ(t) = λ0 sin(πt/T) on [0, T], 0 outside, and 0 while `desired_velocity` (m/s) is zero
        (None skips that test); 0 for the planner `none`, which has no variance term. Its
        arguments are not checked: `solve` calls it every period with its own, checked."""
        if not self._variance_weighed or not 0.0 <= t <= self.duration:
            return 0.0
        if desired_velocity is not None and not np.any(desired_velocity):
            return 0.0
        return self.config.stability_weight * math.sin(math.pi * t / self.duration)

    def linearisation(self, q: ArrayLike, previous_command: ArrayLike, *, external_force: ArrayLike | None = None,
                      query_object: QueryObject | None = None, workspace: Workspace | None = None) -> Linearisation:
        """The robot at configuration q (m, rad) after the previous command (rad/s), given a spatial
        force [τ; f] on the end effector (world frame at its origin; N·m, N; None for none) and a
        SceneGraph query for the obstacle rows (None for none), in `workspace`'s contexts.

        Raises:
            ValueError: Naming the first argument that has the wrong shape or an entry that is
                NaN or ±inf.
        """
        q, previous_command = self._checked_state("StcQp.linearisation", q, previous_command)
        external_force = self._checked_force("StcQp.linearisation", external_force)
        return self._linearisation(q, previous_command, external_force, query_object, workspace)

    def _linearisation(self, q, previous_command, external_force, query_object, workspace):
        """`linearisation` of checked arguments."""
        workspace = workspace or self._workspace
        clearance = (None if query_object is None else lambda context, K: self.clearance.rows(
            context, K, query_object, workspace.shape_facts))
        moved = None if self.uncertainty.state is None else [
            self.linearise(workspace.plant_context, q_moved, previous_command, external_force,
                           copies_context=workspace.copies_context).points
            for q_moved in self._states_read_off(q)]
        # Last, so that the plant's context is left at q.
        lin = self.linearise(workspace.plant_context, q, previous_command, external_force, clearance,
                             copies_context=workspace.copies_context)
        if moved is not None:
            points = lin.points
            count = len(moved) // 2
            lin.state_changes = StateChanges(
                np.reshape([other.matrices - points.matrices for other in moved], (count, 2, *points.matrices.shape)),
                np.reshape([other.offsets - points.offsets for other in moved], (count, 2, *points.offsets.shape)))
        return lin

    @property
    def _configuration_meaning(self) -> str:
        return f"the configuration q = (x_t, y_t, θ_t, {self.robot.arm_joint_count} arm joints) in m and rad"

    def _checked_state(self, what, q, previous_command):
        """(q, previous_command) as float vectors, checked (`arrays.checked_vector`)."""
        q = checked_vector(q, self.robot.configuration_size, f"{what}: q", self._configuration_meaning)
        previous_command = checked_vector(previous_command, self.robot.reduced_velocity_count,
                                          f"{what}: previous_command", "the robot's velocities q̇_v in rad/s")
        return q, previous_command

    @staticmethod
    def _checked_force(what, external_force):
        """The spatial force [τ; f] (N·m, N) as a float vector, checked; None for None."""
        if external_force is None:
            return None
        return checked_vector(external_force, SPATIAL_FORCE_SIZE, f"{what}: external_force",
                              "a spatial force [τ; f] on the end effector in N·m and N, world frame")

    def _states_read_off(self, q):
        """q with each arm joint of a declared error off by +δ_j, then by −δ_j, joint by joint."""
        error = self.uncertainty.state.joint_error
        for entry in np.flatnonzero(error):
            for sign in (1.0, -1.0):
                moved = np.array(q, dtype=float)
                moved[BASE_POSE_SIZE + entry - WHEEL_COUNT] += sign * error[entry]
                yield moved

    def command_twists(self, linearisation: Linearisation) -> tuple[np.ndarray, np.ndarray]:
        """(A_T, B_T) with ū = A_T v + B_T over this period (N·m; n × nv and n)."""
        matrix, offset = linearisation.command_wrench()
        twist_rows = self.robot.polygon.twist_matrix
        return twist_rows @ matrix, twist_rows @ offset

    def blocks(self, linearisation: Linearisation, phase: Phase, families=None) -> list[RowBlock]:
        """The RowBlocks of `families` (the recipe's by default) for a period, in order."""
        return [block for family in (self.recipe if families is None else families)
                for block in family.blocks(linearisation, phase)]

    def nominal_cost(self, linearisation: Linearisation, weight: float) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) of eq. 14 on v: the kinetic energy and λ times the twists' variance at rest; with a
        smoothness weight w, also w M̄ Σ_i ((v_i − v_prev,i) s_max/s_i)² (`ControllerConfig`)."""
        rest, rest_offset = rest_twists(linearisation, self.robot.polygon)
        weighted = weight * (rest.T @ self._variance)
        hessian, gradient = linearisation.mass_matrix + weighted @ rest, weighted @ rest_offset
        if self.smoothness_weight:
            mass = linearisation.mass_matrix
            change = self.smoothness_weight * np.trace(mass) / mass.shape[0] * self._change_scales
            hessian = hessian + np.diag(change)
            gradient = gradient - change * linearisation.previous
        return 2.0 * hessian, 2.0 * gradient

    def plan(self, linearisation: Linearisation, q: ArrayLike, task_velocity: ArrayLike, weight: float, *,
             workspace: Workspace | None = None) -> tuple[np.ndarray, ControllerStatus, frozenset]:
        """The command (rad/s), ControllerStatus and names for one period: the main program,
        then the relaxed one, then the stops. The names are those binding at the command (OK,
        TASK_RELAXED) or, for a stop, those it could not meet while moving (`unmet_families`;
        JOINT_LIMITS where the box leaves no moving command).

        Args:
            linearisation: The robot after the previous command.
            q: The configuration (m, rad).
            task_velocity: The end-effector velocity asked of J_v v (m/s, world).
            weight: λ of this period.
            workspace: Where to solve; None for this StcQp's own.
        """
        lin, workspace = linearisation, workspace or self._workspace
        previous, nv = lin.previous, lin.previous.size
        lower, upper = self.limits.command_box(q, previous)
        if (lower <= upper).all():
            blocks = self.blocks(lin, Phase.MOVING)
            hessian, gradient = self.nominal_cost(lin, weight)
            J = lin.task_jacobian
            main = workspace.program(MAIN, hessian, gradient, lower, upper, blocks, (J, task_velocity))
            solution = self.solvers.solve(main, _padded(previous, main.qp.size))
            if solution is not None:
                return solution[:nv], ControllerStatus.OK, frozenset(main.qp.binding(solution, values=main.values))
            relaxed = workspace.program(RELAXED, 2.0 * J.T @ J + RELAXED_EFFORT_WEIGHT * hessian,
                                        -2.0 * J.T @ task_velocity + RELAXED_EFFORT_WEIGHT * gradient,
                                        lower, upper, blocks, slacks=True)
            solution = self.solvers.solve(relaxed, _padded(previous, relaxed.qp.size), polished=False, relaxed=True)
            if solution is not None:
                return (solution[:nv], ControllerStatus.TASK_RELAXED,
                        frozenset(relaxed.qp.binding(solution, values=relaxed.values)))
            command, status = self.stop(lin, workspace=workspace)
            return command, status, unmet_families(blocks, command)
        return (*self.stop(lin, workspace=workspace), frozenset({JOINT_LIMITS}))

    def recover(self, linearisation: Linearisation, q: ArrayLike, pivoting: Stance, *,
                workspace: Workspace | None = None) -> tuple[np.ndarray, ControllerStatus]:
        """The command (rad/s) and status of a recovery about the edge the robot pivots on
        (`recovery`): the twist about it nearest the one that turns the tilt back critically
        damped, within the command box (with a wheel off the ground, the wheels braking as fast as
        they can), no other edge's twist above 0 and the ground's and the joints' rows as the plain
        stop holds them (RECOVERING); where that has no solution, the stop's (`stop`).

        Args:
            linearisation: The robot after the previous command.
            q: The configuration (m, rad).
            pivoting: The Stance of the measured tilt: its pivot, tilt and rate.
            workspace: Where to solve; None for this StcQp's own.
        """
        lin, workspace = linearisation, workspace or self._workspace
        previous, nv = lin.previous, lin.previous.size
        lower, upper = self.limits.command_box(q, previous)
        if not (lower <= upper).all():
            lower, upper = self.limits.braking_box(previous)
        if pivoting.lifted[list(self._wheel_supports)].any():  # a wheel in the air: the base brakes
            lower[:WHEEL_COUNT] = upper[:WHEEL_COUNT] = self.limits.decelerate(previous)[:WHEEL_COUNT]
        matrix, offset = self.command_twists(lin)
        pivot = pivoting.pivot
        pivots = lin.pivots or pivot_terms(self.robot.plant, workspace.plant_context, self.robot.polygon,
                                           self.robot.trunk_pose(q), lin.end_effector)  # the plant context is at q
        inertia = pivots.inertias[pivot]
        wanted = self.recovery.twist(inertia, pivoting.tilt, pivoting.rate)
        others = np.delete(np.arange(matrix.shape[0]), pivot)
        blocks = [RowBlock(matrix[others], -offset[others], family=ZMP),
                  *[block for family, held in self._held_as_the_plain_stop(lin) if not family.least_tipping
                    for block in held]]
        if (lower <= upper).all():
            row = matrix[pivot]
            hessian = 2.0 * (np.outer(row, row) + RECOVERY_EFFORT_WEIGHT * lin.mass_matrix)
            program = workspace.program(RECOVER, hessian, 2.0 * row * (offset[pivot] - wanted), lower, upper, blocks,
                                        slacks=True)
            solution = self.solvers.solve(program, _padded(previous, program.qp.size), polished=False)
            if solution is not None:
                return solution[:nv], ControllerStatus.RECOVERING
        return self.stop(lin, workspace=workspace)

    def _held_as_the_plain_stop(self, linearisation: Linearisation) -> list:
        """(family, its stopping RowBlocks) of each essential family, as the plain stop holds them:
        each giving way at its stop slack where it has one."""
        return [(family, [block if family.stop_slack is None else block._replace(slack=family.stop_slack)
                          for block in family.blocks(linearisation, Phase.STOPPING)])
                for family in self.recipe if family.essential]

    def stop(self, linearisation: Linearisation, *,
             workspace: Workspace | None = None) -> tuple[np.ndarray, ControllerStatus]:
        """The command (rad/s) and status of a stop from the previous command.

        SAFE_STOP: the smallest kinetic energy within the braking box with every family's
        stopping rows where a braking command meets them; else with the essential families'
        alone, those with a stop price giving way as little as they can. LEAST_TIPPING_STOP when
        no braking command keeps the ZMP inside: the one with the smallest largest twist of the
        least-tipping family (or, should even the braking box be empty, each joint braked on its
        own).
        """
        lin, workspace = linearisation, workspace or self._workspace
        previous, nv = lin.previous, lin.previous.size
        lower, upper = self.limits.braking_box(previous)
        if not np.all(lower <= upper):
            return self.limits.decelerate(previous), ControllerStatus.LEAST_TIPPING_STOP
        hessian, gradient = 2.0 * lin.mass_matrix, np.zeros(nv)
        essential = self._held_as_the_plain_stop(lin)
        plain = [block for _, blocks in essential for block in blocks]
        for kind, blocks in ((STOP, self.blocks(lin, Phase.STOPPING)), (PLAIN_STOP, plain)):
            program = workspace.program(kind, hessian, gradient, lower, upper, blocks, slacks=True)
            solution = self.solvers.solve(program, _padded(previous, program.qp.size), polished=False)
            if solution is not None:
                return solution[:nv], ControllerStatus.SAFE_STOP
        tipping = [family for family in self.recipe if family.least_tipping]
        if not tipping:
            return self.limits.decelerate(previous), ControllerStatus.SAFE_STOP
        # The least-tipping stop: one more variable s ≥ every stopping row of those families, minimised.
        twists = self.blocks(lin, Phase.STOPPING, tipping)
        matrix = np.concatenate([block.matrix for block in twists])
        bounded = RowBlock(matrix, np.concatenate([block.bound for block in twists]),
                           auxiliary=-np.ones((matrix.shape[0], 1)),
                           family=tuple(name for block in twists for name in block.families()))
        others = [block for family, blocks in essential if not family.least_tipping for block in blocks]
        program = workspace.program(LEAST_TIPPING, TIPPING_EFFORT_WEIGHT * hessian, np.append(gradient, 1.0),
                                    lower, upper, [bounded, *others], slacks=True)
        solution = self.solvers.solve(program, _padded(previous, program.qp.size), polished=False)
        return ((solution[:nv] if solution is not None else self.limits.decelerate(previous)),
                ControllerStatus.LEAST_TIPPING_STOP)


def unmet_families(blocks: Sequence[RowBlock], command: np.ndarray) -> frozenset:
    """The families whose moving rows a stop's `command` misses: what kept the robot from moving on.

    A block with a variable of its own (the ground's split of the forces, w) misses where no w
    meets its rows at `command`: then the two rows that bound w from either side and miss most
    together name the families (`_rows_no_split_meets`); one with more variables, where the best
    choice of them misses (`ground_forces.block_shortfall`).

    Args:
        blocks: The period's RowBlocks of Phase.MOVING.
        command: The stop's command v (rad/s).

    Returns:
        The names of the families with a row missed by more than BINDING_TOLERANCE.
    """
    unmet, split = set(), {}
    for block in blocks:
        if not block.count:
            continue
        room = block.bound - block.matrix @ command  # what the rows leave their own variables
        if block.own_variables == 0:
            unmet.update(block.families()[row] for row in np.flatnonzero(room < -BINDING_TOLERANCE))
        elif block.own_variables == 1:  # gathered by size, to be looked at together
            split.setdefault(block.count, []).append((block, room))
        elif block_shortfall(block._replace(bound=room)) > BINDING_TOLERANCE:
            unmet.update(block.families())
    for gathered in split.values():
        coefficients = np.array([block.auxiliary[:, 0] for block, _ in gathered])
        for k, rows in enumerate(_rows_no_split_meets(coefficients, np.array([room for _, room in gathered]))):
            unmet.update(gathered[k][0].families()[row] for row in rows)
    return frozenset(unmet)


def _rows_no_split_meets(coefficients: np.ndarray, room: np.ndarray) -> list:
    """For each line k of rows a_k·w ≤ room_k, w one free number: the rows that no w meets
    together by BINDING_TOLERANCE (in the rows' units), as the least largest miss over w says
    (`ground_forces.block_shortfall`'s LP): those without w that fail on their own, and the pair of
    a row bounding w from above and one from below whose least largest miss,
    (a_l r_u − a_u r_l)/(a_u − a_l), is the largest, where it exceeds the tolerance. (Over w in
    one dimension, the least largest miss of the rows with w is the largest of their pairs'.)"""
    upper, lower = coefficients > 1e-12, coefficients < -1e-12
    a_u, a_l = coefficients[:, :, np.newaxis], coefficients[:, np.newaxis, :]
    r_u, r_l = room[:, :, np.newaxis], room[:, np.newaxis, :]
    pairs = upper[:, :, np.newaxis] & lower[:, np.newaxis, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        miss = np.where(pairs, (a_l * r_u - a_u * r_l) / (a_u - a_l), -np.inf)
    worst = miss.reshape(miss.shape[0], -1).argmax(axis=1)
    highest, lowest = np.unravel_index(worst, miss.shape[1:])
    lines = np.arange(coefficients.shape[0])
    crossed = miss[lines, highest, lowest] > BINDING_TOLERANCE
    alone = ~(upper | lower) & (room < -BINDING_TOLERANCE)
    return [list(np.flatnonzero(alone[k])) + ([int(highest[k]), int(lowest[k])] if crossed[k] else [])
            for k in lines]


def state_error(robot: RobotModel, config) -> np.ndarray | None:
    """The deviation of each coordinate of the state planned from (m, rad), by `config` (an
    EstimatorConfig): the estimate's in steady state where it is enabled, the measurement's
    where not; None without noise."""
    settings = EstimatorSettings.of(robot, config)
    noise = settings.configuration_noise
    if not np.any(noise):
        return None
    if not config.enabled:
        return noise
    gain = steady_gain(settings.configuration_drift, noise)
    return noise * np.sqrt(gain / (2.0 - gain))


def _padded(command, size):
    """The command followed by zeros, `size` entries: a warm start for a program's x = (v, w…, σ…)."""
    return np.concatenate([command, np.zeros(size - command.size)])
