"""The robot at configuration q after the previous command, affine in the next one.

`linearise` evaluates the plant's dynamics once per period: the support wrench
F^S = inertia q̈_v + products + weight (paper eq. 5) as the next command v = q̇_v
changes it, with q̈_v = (v − v_prev)/Δt over the period, the velocity products
at the previous command and their rate, the wrench at rest and its rate, the
end effector's Jacobian, and any external force on the end effector through
J(q)ᵀF (eq. 4). Wrenches are [f; τ] in the trunk frame (N, N·m about its origin).
"""

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.framework import Context

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.frames import cross_matrix, world_to_trunk
from stc_drake.planning.pushes import PushTerms

FORCE_Z = 2  # the row of f_z in a wrench [f; τ]


@dataclass(frozen=True)
class Linearisation:
    """The robot at configuration q, affine in the next command v = q̇_v (rad/s).

    An external force on the end effector is part of bias, static and static_rate.

    Attributes:
        mass_matrix: M_v = Kᵀ M K (kg·m², per q̇_v).
        task_jacobian: J_v, world velocity of the end effector per q̇_v (3 × nv).
        end_effector: Its world position (m).
        inertia: Support wrench per unit q̈_v (6 × nv).
        bias: The support wrench at the previous command with q̈_v = 0 (6): gravity and the
            velocity products.
        products_rate: The velocity products' wrench per unit change of q̇_v from the previous
            command (6 × nv); they are quadratic in q̇_v, so bias + products_rate (v − v_prev)
            misses them by exactly the products of v − v_prev.
        static: The support wrench at rest at q (6).
        static_rate: The change of the wrench at rest per unit of q̇_v held for one second
            (6 × nv; the wheels' columns are zero unless an external force turns with respect to
            the trunk, since the base's pose does not move the centre of mass in the trunk frame).
        previous: The previous command (rad/s).
        period: Δt (s).
        joint_inertia: The joints' generalized forces per unit q̈_v (nv × nv; N·m, N for a
            prismatic joint).
        joint_bias: Theirs at the previous command with q̈_v = 0 (nv): the velocity products,
            gravity and the external force's J(q)ᵀF.
        joint_static: Theirs at rest at q (nv).
        joint_products_rate: The change of their velocity products per unit change of q̇_v (nv × nv).
        payload_terms: A callable returning the `unit_payload` terms (evaluated when first asked
            for), or None.
        clearance: (matrix, bound) of the obstacle rows matrix v ≤ bound (`clearance`), or None.
        push: What a horizontal force at the end effector adds (`pushes.PushTerms`), or None.
    """

    mass_matrix: np.ndarray
    task_jacobian: np.ndarray
    end_effector: np.ndarray
    inertia: np.ndarray
    bias: np.ndarray
    products_rate: np.ndarray
    static: np.ndarray
    static_rate: np.ndarray
    previous: np.ndarray
    period: float
    joint_inertia: np.ndarray | None = None
    joint_bias: np.ndarray | None = None
    joint_static: np.ndarray | None = None
    joint_products_rate: np.ndarray | None = None
    payload_terms: "Callable[[], PayloadTerms] | None" = field(default=None, repr=False, compare=False)
    clearance: tuple | None = None
    push: PushTerms | None = None

    @cached_property
    def unit_payload(self) -> "PayloadTerms | None":
        """What 1 kg more at the end effector's origin adds (PayloadTerms), or None."""
        return None if self.payload_terms is None else self.payload_terms()

    def with_payload(self, mass: float) -> "Linearisation":
        """This Linearisation of a robot carrying `mass` (kg) more at its end effector's origin
        (less, for a negative mass), the point mass moving with the end effector.

        Args:
            mass: The extra mass (kg).

        Returns:
            The Linearisation of the heavier robot (its velocity products those of this one).
        """
        extra = self.unit_payload
        return replace(self, payload_terms=lambda: extra,
                       inertia=self.inertia + mass * extra.inertia, bias=self.bias + mass * extra.static,
                       static=self.static + mass * extra.static,
                       static_rate=self.static_rate + mass * extra.static_rate,
                       joint_inertia=self.joint_inertia + mass * extra.joint_inertia,
                       joint_bias=self.joint_bias + mass * extra.joint_static,
                       joint_static=self.joint_static + mass * extra.joint_static)

    def command_wrench(self):
        """(matrix, offset) of the support wrench over this period: q̈_v = (v − v_prev)/Δt.

        Returns:
            (matrix, offset), 6 × nv and 6, with the support wrench [f; τ] = matrix v + offset
            (N, N·m).
        """
        return self._memo(("command wrench",), lambda: self._over_period(self.inertia, self.products_rate, self.bias))

    def braking_wrench(self, braking_time):
        """(matrix, offset) of the support wrench as the brake starts from v.

        There q̈_v = −v/T_b, the velocity products those of v.

        Args:
            braking_time: T_b (s).

        Returns:
            (matrix, offset), 6 × nv and 6, with the support wrench [f; τ] = matrix v + offset
            (N, N·m).
        """
        return self._memo(("braking wrench", braking_time), lambda: (
            -self.inertia / braking_time + self.products_rate, self.bias - self.products_rate @ self.previous))

    def command_joint_forces(self):
        """(matrix, offset) of the joints' generalized forces over this period, as `command_wrench`.

        Returns:
            (matrix, offset), nv × nv and nv, with the forces = matrix v + offset (N·m, N).
        """
        return self._memo(("command joint forces",), lambda: self._over_period(
            self.joint_inertia, self.joint_products_rate, self.joint_bias))

    def braking_joint_forces(self, braking_time):
        """(matrix, offset) of the joints' generalized forces as the brake starts from v, as
        `braking_wrench`.

        Args:
            braking_time: T_b (s).

        Returns:
            (matrix, offset), nv × nv and nv (N·m, N).
        """
        return self._memo(("braking joint forces", braking_time), lambda: (
            -self.joint_inertia / braking_time + self.joint_products_rate,
            self.joint_bias - self.joint_products_rate @ self.previous))

    def _over_period(self, inertia, products_rate, bias):
        """(matrix, offset) of inertia q̈_v + products at q̈_v = (v − v_prev)/Δt: matrix v + offset."""
        matrix = inertia / self.period + products_rate
        return matrix, bias - matrix @ self.previous

    def _memo(self, key, make):
        """make()'s (matrix, offset), made once per Linearisation (the rows of a period ask for
        the same ones several times) and read-only, so that no caller changes another's."""
        memo = self.__dict__.setdefault("_memoised", {})  # a frozen value's cache, as `cached_property`'s
        if key not in memo:
            terms = make()
            for array in terms:
                array.setflags(write=False)
            memo[key] = terms
        return memo[key]

    @property
    def weight(self):
        """f_z at rest (N): the robot's weight m·g, less any upward external force."""
        return float(self.static[FORCE_Z])


@dataclass(frozen=True)
class PayloadTerms:
    """What a point mass of 1 kg at the end effector's origin adds to a Linearisation.

    Attributes:
        inertia: To the support wrench per unit q̈_v (6 × nv): its inertia, moving with the end
            effector (J_v q̈_v; the velocity products left out).
        static: To the wrench at rest (6): its weight.
        static_rate: To the wrench at rest's rate per unit q̇_v (6 × nv).
        joint_inertia: To the joints' generalized forces per unit q̈_v (nv × nv).
        joint_static: To theirs at rest (nv).
    """

    inertia: np.ndarray
    static: np.ndarray
    static_rate: np.ndarray
    joint_inertia: np.ndarray
    joint_static: np.ndarray


class Linearising:
    """`linearise` for one robot (a RobotModel) and control period (s).

    What it needs is built once: no applied forces, and the arm joints' columns of the plant's
    velocities.

    Args:
        robot: The RobotModel.
        period: The control period Δt (s).
        push_terms: Whether each Linearisation carries its `push` terms (for a declared push).
    """

    def __init__(self, robot, period: float, push_terms: bool = False):
        self.robot = robot
        self.period = float(period)
        self.push_terms = push_terms
        self._no_forces = MultibodyForces(robot.plant)  # a constant, never written
        self._arm_velocities = np.array([joint.velocity_start() for joint in robot.arm_joints])
        # The commands whose K̇ q̇_v the products' rate takes: the previous one, then each wheel
        # one rad/s ahead, then each behind; and which of them each copy of `copies` takes
        # (copy k steps column k ahead, copy nv + k behind; the arm's columns leave K̇ q̇_v be).
        nv = robot.reduced_velocity_count
        wheel_steps = np.eye(WHEEL_COUNT, nv)
        self._bias_steps = np.vstack([np.zeros((1, nv)), wheel_steps, -wheel_steps])
        arm = [0] * (nv - WHEEL_COUNT)
        self._copy_biases = np.array([*range(1, 1 + WHEEL_COUNT), *arm,
                                      *range(1 + WHEEL_COUNT, 1 + 2 * WHEEL_COUNT), *arm])

    @cached_property
    def _copies_no_forces(self):
        """No applied forces on the robot's `copies` (a constant, never written)."""
        return MultibodyForces(self.robot.copies.plant)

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
        robot, plant, dt = self.robot, self.robot.plant, self.period
        if copies_context is not None and robot.copies is None:
            raise ValueError("copies_context: this robot has no plant copies (a joint is of a kind they cannot copy)")
        configuration = np.array(q, dtype=float)  # kept for the payload terms, which are evaluated when asked for
        # F^S = inertia q̈_v + products + weight (paper eq. 5), the velocity products at the
        # previous command; their change with q̇_v is `products_rate` below.
        K = robot.velocity_map(q)
        terms = robot.dynamics_terms(plant_context, q, previous_command, K)
        inertia, products, weight = robot.support_wrench_terms(q, terms)
        nv = robot.reduced_velocity_count
        # The wrench at rest is m g (0, 0, 1, c_y, −c_x, 0) for the centre of mass c in the
        # trunk frame, which only the arm joints move.
        world = plant.world_frame()
        com_jacobian = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, world, world)
        com_rate = world_to_trunk(q[2]) @ com_jacobian[:, self._arm_velocities]
        static_rate = np.zeros((6, nv))
        static_rate[3, WHEEL_COUNT:] = weight[2] * com_rate[1]
        static_rate[4, WHEEL_COUNT:] = -weight[2] * com_rate[0]
        plant_jacobian = robot.end_effector_jacobian(plant_context)  # per plant velocity
        end_effector_jacobian = plant_jacobian @ K
        end_effector = robot.end_effector_position(plant_context)
        joint_static = -robot.joint_generalized_forces(terms[2])
        if external_force is not None and np.any(external_force):
            share, share_rate = robot.external_support_terms_at(end_effector, q, end_effector_jacobian,
                                                                external_force)
            weight, static_rate = weight + share, static_rate + share_rate  # the wrench at rest, and so the bias
            joint_static = joint_static - robot.joint_generalized_forces(
                robot.end_effector_spatial_jacobian(plant_context).T @ np.asarray(external_force, dtype=float))
        push = self._push(end_effector, q, end_effector_jacobian) if self.push_terms else None
        rows = None if clearance is None else clearance(plant_context, K)
        products_rate = self._products_rate(plant_context, q, K, previous_command, copies_context)
        return Linearisation(
            products_rate=robot.trunk_wrench_matrix(q, products_rate),
            joint_inertia=robot.joint_generalized_forces(terms[0]),
            joint_bias=robot.joint_generalized_forces(terms[1]) + joint_static,
            joint_static=joint_static,
            joint_products_rate=robot.joint_generalized_forces(products_rate),
            payload_terms=lambda: self._unit_payload(configuration, plant_jacobian, end_effector_jacobian,
                                                     end_effector),
            mass_matrix=K.T @ terms[0],
            task_jacobian=end_effector_jacobian,
            end_effector=end_effector,
            inertia=inertia,
            bias=products + weight,
            static=weight,
            static_rate=static_rate,
            previous=np.array(previous_command, dtype=float),
            period=dt,
            clearance=None if rows is None else (rows.matrix, rows.bound),
            push=push,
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
        robot = self.robot
        gravity = robot.plant.gravity_field().gravity_vector()
        # Its weight is an external force m g at the end effector: the support wrench carries it.
        static, static_rate = robot.external_support_terms_at(end_effector, q, task_jacobian,
                                                              np.concatenate([np.zeros(3), gravity]))
        R_TW = world_to_trunk(q[2])
        lever = end_effector - np.array([q[0], q[1], robot.trunk_height])
        inertia = np.vstack([R_TW @ task_jacobian, R_TW @ cross_matrix(lever) @ task_jacobian])
        joint_rows = robot.joint_generalized_forces(plant_jacobian.T)  # nv × 3
        return PayloadTerms(inertia=inertia, static=static, static_rate=static_rate,
                            joint_inertia=joint_rows @ task_jacobian, joint_static=-joint_rows @ gravity)

    def _products_rate(self, plant_context, q, K, previous_command, copies_context=None):
        """d/dq̇_v of the velocity products' generalized forces at the previous command (plant rows × nv),
        in one call on the robot's `copies` when `copies_context` is given, else call by call on the
        plant (`plant_context` holds q, and is left at the previous command).

        They are quadratic in q̇_v, so a central difference of any step is exact.
        """
        robot, plant = self.robot, self.robot.plant
        v0 = K @ previous_command
        nv = robot.reduced_velocity_count
        # K̇ q̇_v depends on the wheel rates only: the arm's columns take the previous command's,
        # a wheel's the previous command's with that wheel one step ahead or behind. Copy k (or
        # call k) steps column k ahead, copy nv + k behind.
        biases = robot.velocity_map_biases(q, previous_command + self._bias_steps)[self._copy_biases]
        velocities = np.concatenate([v0 + K.T, v0 - K.T])
        if copies_context is not None:
            robot.copies.set_state(copies_context, plant.GetPositions(plant_context), velocities)
            forces = robot.copies.inverse_dynamics(copies_context, biases, self._copies_no_forces)
        else:
            forces = np.empty_like(velocities)
            for k, (velocity, bias) in enumerate(zip(velocities, biases)):
                plant.SetVelocities(plant_context, velocity)
                forces[k] = plant.CalcInverseDynamics(plant_context, bias, self._no_forces)
            plant.SetVelocities(plant_context, v0)
        return (0.5 * (forces[:nv] - forces[nv:])).T
