"""Linearising the robot once a period: the plant's Drake calls at the period's state, and the
loads of `linearisation` made of them.

A period's linearisation is three steps: `plant_inputs` lays out the plant's state (Python),
`plant_terms` makes the Drake calls on it and nothing else (the benchmark times them alone),
and `assemble` makes the Linearisation of their results.
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.framework import Context

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.frames import cross_matrix, world_to_trunk
from stc_drake.planning.linearisation import FORCE_Z, WRENCH, Linearisation, PayloadTerms
from stc_drake.planning.pivot import pivot_terms
from stc_drake.planning.rows.uncertainty import PushTerms


class PlantInputs(NamedTuple):
    """A period's inputs to the plant, laid out: the state, the accelerations of the inverse
    dynamics, and those of the robot's copies (`plant_copies`), or call by call.

    Attributes:
        velocity_map: K_plant(q) (plant velocities × nv).
        state: The plant's positions and velocities at (q, v_prev).
        bias_acceleration: K̇ q̇_v at the previous command (one per plant velocity).
        copies_state: The copies' positions and velocities, or None without copies.
        copies_acceleration: Their accelerations, or None without copies.
        velocities: The plant's velocities of each of the 2 nv stepped commands (2 nv × plant
            velocities), laid out on the copies or given one call at a time.
        accelerations: Their accelerations, likewise.
    """

    velocity_map: np.ndarray
    state: np.ndarray
    bias_acceleration: np.ndarray
    copies_state: np.ndarray | None
    copies_acceleration: np.ndarray | None
    velocities: np.ndarray
    accelerations: np.ndarray


class PlantTerms(NamedTuple):
    """What the plant's Drake calls give at a period's PlantInputs.

    Attributes:
        mass_matrix: M (plant velocities²).
        products: The velocity products M K̇ q̇_v + C v at the previous command.
        gravity: The gravity forces τ_g.
        centre_of_mass_jacobian: The centre of mass's world velocity per plant velocity (3 × …).
        end_effector_jacobian: The end effector's world velocity per plant velocity (3 × …).
        end_effector: The end effector's world position (m).
        stepped_products: The velocity products at each of the 2 nv stepped commands (rows, in
            the robot plant's velocity order).
    """

    mass_matrix: np.ndarray
    products: np.ndarray
    gravity: np.ndarray
    centre_of_mass_jacobian: np.ndarray
    end_effector_jacobian: np.ndarray
    end_effector: np.ndarray
    stepped_products: np.ndarray


class Linearising:
    """`linearise` for one robot (a RobotModel), control period (s) and brake (s).

    What it needs is built once: no applied forces, and the rows of the plant's generalized
    forces that make the loads.

    Args:
        robot: The RobotModel.
        period: The control period Δt (s).
        braking_time: T_b (s) of the brake that certifies a command.
        push_terms: Whether each Linearisation carries its `push` terms (for a declared push).
        pivot_terms: Whether each carries its `pivots` (for a push declared by its impulse).
    """

    def __init__(self, robot, period: float, braking_time: float, push_terms: bool = False,
                 pivot_terms: bool = False):
        self.robot = robot
        self.period = float(period)
        self.braking_time = float(braking_time)
        self.push_terms, self.pivot_terms = push_terms, pivot_terms
        plant = robot.plant
        self._no_forces = MultibodyForces(plant)  # a constant, never written
        self._copies_no_forces = None if robot.copies is None else MultibodyForces(robot.copies.plant)
        joints = robot.wheel_joints + robot.arm_joints
        self._arm_velocities = np.array([joint.velocity_start() for joint in robot.arm_joints])
        base = robot.base_body.floating_velocities_start_in_v()
        # A floating body's generalized forces are [τ; f] in the world frame: the loads' rows
        # are its force, then its moment (turned into the trunk frame), then the joints'.
        self._load_rows = np.array([base + 3, base + 4, base + 5, base, base + 1, base + 2,
                                    *[joint.velocity_start() for joint in joints]])
        self._world, self._frame = plant.world_frame(), robot.end_effector_frame
        # The commands whose K̇ q̇_v the products' rate takes: the previous one, then each wheel
        # one rad/s ahead, then each behind; and which of them each copy of `copies` takes
        # (copy k steps column k ahead, copy nv + k behind; the arm's columns leave K̇ q̇_v be).
        nv = robot.reduced_velocity_count
        wheel_steps = np.eye(WHEEL_COUNT, nv)
        self._bias_steps = np.vstack([np.zeros((1, nv)), wheel_steps, -wheel_steps])
        arm = [0] * (nv - WHEEL_COUNT)
        self._copy_biases = np.array([*range(1, 1 + WHEEL_COUNT), *arm,
                                      *range(1 + WHEEL_COUNT, 1 + 2 * WHEEL_COUNT), *arm])

    def __call__(self, plant_context: Context, q: ArrayLike, previous_command: ArrayLike,
                 external_force: ArrayLike | None = None, clearance: Callable | None = None, *,
                 copies_context: Context | None = None) -> Linearisation:
        """The Linearisation at configuration q after `previous_command`.

        Args:
            plant_context: Scratch context of the robot's plant (its state is overwritten).
            q: The configuration (x_t, y_t, θ_t, q_m…) (m, rad).
            previous_command: q̇_v of the last period (rad/s).
            external_force: A constant spatial force [τ; f] on the end effector, world frame at
                its origin (N·m, N), or None.
            clearance: A callable (plant_context, K) → ClearanceRows of the obstacle rows at q,
                or None for no obstacle rows.
            copies_context: Scratch context of the robot's `copies`, on which the velocity
                products' rate is then taken in one call; None takes it call by call on the plant
                (the same numbers, but that TIAGo's copies, of its merged plant, sum them in
                another order).

        Returns:
            The Linearisation.

        Raises:
            ValueError: If `clearance` does (`Clearance.rows`: a robot shape touches an obstacle), or
                a `copies_context` is given for a robot without copies.
        """
        inputs = self.plant_inputs(q, previous_command, copies=copies_context is not None)
        terms = self.plant_terms(plant_context, copies_context, inputs)
        return self.assemble(plant_context, q, previous_command, inputs, terms, external_force, clearance)

    def plant_inputs(self, q: ArrayLike, previous_command: ArrayLike, *, copies: bool = True) -> PlantInputs:
        """The PlantInputs at configuration q after `previous_command` (rad/s), for the robot's
        copies or (`copies` False) call by call.

        Raises:
            ValueError: If `copies` is asked of a robot without copies.
        """
        robot = self.robot
        if copies and robot.copies is None:
            raise ValueError("copies_context: this robot has no plant copies (a joint is of a kind they cannot copy)")
        K = robot.velocity_map(q)
        v0 = K @ previous_command
        state = np.concatenate([robot.plant_positions(q), v0])
        # K̇ q̇_v depends on the wheel rates only: the arm's columns take the previous command's,
        # a wheel's the previous command's with that wheel one step ahead or behind. Copy k (or
        # call k) steps column k ahead, copy nv + k behind.
        biases = robot.velocity_map_biases(q, previous_command + self._bias_steps)
        velocities, accelerations = np.concatenate([v0 + K.T, v0 - K.T]), biases[self._copy_biases]
        copies_state = copies_acceleration = None
        if copies:
            layout = robot.copies
            positions = state[:robot.plant.num_positions()]
            copies_state = np.concatenate([positions[layout.positions], velocities[layout.copy, layout.velocities]])
            copies_acceleration = accelerations[layout.copy, layout.velocities]
        return PlantInputs(K, state, biases[0], copies_state, copies_acceleration, velocities, accelerations)

    def plant_terms(self, plant_context: Context, copies_context: Context | None, inputs: PlantInputs) -> PlantTerms:
        """The Drake calls of a period at its laid-out `inputs`, and nothing else: the plant's
        state, inverse dynamics, mass matrix and gravity forces, the centre of mass's and the end
        effector's Jacobians and the end effector's pose, and the velocity products of the 2 nv
        stepped commands (on the robot's copies in one call, else call by call, after which
        `plant_context` is at the previous command)."""
        plant, world = self.robot.plant, self._world
        plant.SetPositionsAndVelocities(plant_context, inputs.state)
        products = plant.CalcInverseDynamics(plant_context, inputs.bias_acceleration, self._no_forces)
        mass_matrix = plant.CalcMassMatrix(plant_context)
        gravity = plant.CalcGravityGeneralizedForces(plant_context)
        centre_of_mass = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, world, world)
        end_effector_jacobian = plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self._frame, np.zeros(3), world, world)
        end_effector = self._frame.CalcPoseInWorld(plant_context).translation()
        if copies_context is not None:
            copies = self.robot.copies
            copies.plant.SetPositionsAndVelocities(copies_context, inputs.copies_state)
            forces = copies.plant.CalcInverseDynamics(copies_context, inputs.copies_acceleration,
                                                      self._copies_no_forces)
            stepped = np.empty_like(inputs.velocities)
            stepped[copies.copy, copies.velocities] = forces
        else:
            stepped = np.empty_like(inputs.velocities)
            for k, (velocity, acceleration) in enumerate(zip(inputs.velocities, inputs.accelerations)):
                plant.SetVelocities(plant_context, velocity)
                stepped[k] = plant.CalcInverseDynamics(plant_context, acceleration, self._no_forces)
            plant.SetVelocities(plant_context, inputs.state[plant.num_positions():])
        return PlantTerms(mass_matrix, products, gravity, centre_of_mass, end_effector_jacobian, end_effector, stepped)

    def assemble(self, plant_context, q, previous_command, inputs: PlantInputs, terms: PlantTerms,
                 external_force=None, clearance=None) -> Linearisation:
        """The Linearisation of the plant's `terms` at `inputs` (arguments as `__call__`'s)."""
        robot, nv = self.robot, self.robot.reduced_velocity_count
        K = inputs.velocity_map
        # Each load per plant generalized force: the inertia M K, the products' rate (a central
        # difference of the stepped commands' products, exact since they are quadratic in q̇_v),
        # the velocity products and the gravity forces.
        stepped = terms.stepped_products
        generalized = np.concatenate([terms.mass_matrix @ K, 0.5 * (stepped[:nv] - stepped[nv:]).T,
                                      terms.products[:, np.newaxis], -terms.gravity[:, np.newaxis]], axis=1)
        loads = generalized[self._load_rows]
        R_TW = world_to_trunk(q[2])
        loads[:3], loads[3:6] = R_TW @ loads[:3], R_TW @ loads[3:6]
        size = loads.shape[0]
        load_terms = np.zeros((3, size, nv))
        load_terms[0], load_terms[1] = loads[:, :nv], loads[:, nv:2 * nv]
        constants = loads[:, 2 * nv:].T.copy()  # the products, then the loads at rest
        # The wrench at rest is m g (0, 0, 1, c_y, −c_x, 0) for the centre of mass c in the
        # trunk frame, which only the arm joints move.
        weight = constants[1, FORCE_Z]
        com_rate = R_TW[:2] @ terms.centre_of_mass_jacobian[:, self._arm_velocities]
        load_terms[2, 3, WHEEL_COUNT:] = weight * com_rate[1]
        load_terms[2, 4, WHEEL_COUNT:] = -weight * com_rate[0]
        plant_jacobian = terms.end_effector_jacobian
        task_jacobian = plant_jacobian @ K
        end_effector = terms.end_effector
        if external_force is not None and np.any(external_force):
            share, share_rate = robot.external_support_terms_at(end_effector, q, task_jacobian, external_force)
            constants[1, WRENCH] += share  # the loads at rest, and so the bias
            load_terms[2, WRENCH] += share_rate
            constants[1, 6:] -= robot.joint_generalized_forces(
                robot.end_effector_spatial_jacobian(plant_context).T @ np.asarray(external_force, dtype=float))
        constants[0] += constants[1]  # the bias: the products and the loads at rest
        configuration = np.array(q, dtype=float)  # kept for the payload terms, which are evaluated when asked for
        return Linearisation(
            mass_matrix=K.T @ generalized[:, :nv],
            task_jacobian=task_jacobian,
            end_effector=end_effector,
            load_terms=load_terms,
            load_constants=constants,
            previous=np.array(previous_command, dtype=float),
            period=self.period,
            braking_time=self.braking_time,
            payload_terms=lambda: self._unit_payload(configuration, plant_jacobian, task_jacobian, end_effector),
            clearance=None if clearance is None else clearance(plant_context, K).as_rows(),
            push=self._push(end_effector, q, task_jacobian) if self.push_terms else None,
            pivots=(pivot_terms(robot.plant, plant_context, robot.polygon, robot.trunk_pose(q), end_effector)
                    if self.pivot_terms else None),
        )

    def _push(self, end_effector, q, task_jacobian):
        """The PushTerms of a horizontal world force at the end effector, at configuration q."""
        terms = [self.robot.external_support_terms_at(end_effector, q, task_jacobian, force)
                 for force in ((0.0, 0.0, 0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 1.0, 0.0))]
        return PushTerms(share=np.column_stack([share for share, _ in terms]),
                         rates=np.stack([rate for _, rate in terms]))

    def _unit_payload(self, q, plant_jacobian, task_jacobian, end_effector):
        """The PayloadTerms of 1 kg at the end effector's origin, at configuration q, from the end
        effector's Jacobian per plant velocity and per q̇_v and its world position."""
        robot, nv = self.robot, self.robot.reduced_velocity_count
        gravity = robot.plant.gravity_field().gravity_vector()
        # Its weight is an external force m g at the end effector: the support wrench carries it.
        static, static_rate = robot.external_support_terms_at(end_effector, q, task_jacobian,
                                                              np.concatenate([np.zeros(3), gravity]))
        R_TW = world_to_trunk(q[2])
        lever = end_effector - np.array([q[0], q[1], robot.trunk_height])
        joint_rows = robot.joint_generalized_forces(plant_jacobian.T)  # nv × 3
        terms = np.zeros((3, 6 + nv, nv))
        terms[0] = np.vstack([R_TW @ task_jacobian, R_TW @ cross_matrix(lever) @ task_jacobian,
                              joint_rows @ task_jacobian])
        terms[2, WRENCH] = static_rate
        return PayloadTerms(load_terms=terms, load_static=np.concatenate([static, -joint_rows @ gravity]))
