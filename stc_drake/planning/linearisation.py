"""The robot at configuration q after the previous command, affine in the next one.

`Linearising` evaluates the plant's dynamics once per period. What the rows ask of the
motion are its *loads*: the support wrench F^S = [f; τ] the ground must give (paper eq. 5;
trunk frame, N and N·m about the trunk origin) and the joints' generalized forces (in the
order of q̇_v; N·m, N for a prismatic joint), stacked in one vector of 6 + nv. They are

    loads = inertia q̈_v + products + static,

with q̈_v = (v − v_prev)/Δt over the period, the velocity products at the previous command
and their rate, the loads at rest and their rate, and any external force on the end effector
through J(q)ᵀF (eq. 4). `LoadPoints` gives them, affine in v, at each point of the period
where the rows hold: its start and end, and the brake's start (with and without the velocity
products) and rest (`stc_drake.planning.rows.zmp`).

A period's linearisation is three steps: `plant_inputs` lays out the plant's state (Python),
`plant_terms` makes the Drake calls on it and nothing else, and the rest assembles the loads.
"""

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cache, cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.framework import Context

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.frames import cross_matrix, world_to_trunk
from stc_drake.planning.rows.uncertainty import PushTerms

FORCE_Z = 2  # the row of f_z in a wrench [f; τ]
WRENCH = slice(0, 6)  # the support wrench's rows of a load vector
START, END, BRAKING, BRAKING_WITHOUT_PRODUCTS, REST = range(5)  # the points of LoadPoints


class LoadPoints(NamedTuple):
    """The loads at the points of a period where the rows hold, each affine in the command v:
    loads_p = matrices[p] v + offsets[p] (module docstring).

    The points, in order: this period's START and its END (the arm moved by vΔt); the brake's
    start from v with its velocity products (BRAKING) and without them
    (BRAKING_WITHOUT_PRODUCTS), q̈_v = −v/T_b; and its REST configuration q + v T_b.

    Attributes:
        matrices: (5 × (6 + nv) × nv).
        offsets: (5 × (6 + nv)).
        rest_times: How long the loads at rest's rate acts at each point (s): 0, Δt at the
            period's end, T_b at the brake's rest.
    """

    matrices: np.ndarray
    offsets: np.ndarray
    rest_times: np.ndarray


@cache
def _point_coefficients(period: float, braking_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The LoadPoints of a period as weights: matrices on (inertia, products' rate, rest rate),
    offsets on (bias, static, inertia v_prev, products' rate v_prev), and the rest times."""
    dt, brake = period, braking_time
    matrices = np.array([[1 / dt, 1, 0], [1 / dt, 1, dt], [-1 / brake, 1, 0], [-1 / brake, 0, 0], [0, 0, brake]])
    offsets = np.array([[1, 0, -1 / dt, -1], [1, 0, -1 / dt, -1], [1, 0, 0, -1], [0, 1, 0, 0], [0, 1, 0, 0]])
    for weights in (matrices, offsets):
        weights.flags.writeable = False
    return matrices, offsets.astype(float), np.array([0.0, dt, 0.0, 0.0, brake])


@dataclass(eq=False)
class Linearisation:
    """The robot at configuration q, affine in the next command v = q̇_v (rad/s).

    The loads (module docstring) stack the support wrench [f; τ] and the joints' generalized
    forces; an external force on the end effector is part of their bias, static and static rate.

    Attributes:
        mass_matrix: M_v = Kᵀ M K (kg·m², per q̇_v).
        task_jacobian: J_v, world velocity of the end effector per q̇_v (3 × nv).
        end_effector: Its world position (m).
        load_terms: (3 × (6 + nv) × nv) the loads' inertia, per unit q̈_v; their velocity
            products' rate, per unit change of q̇_v from the previous command (the products are
            quadratic in q̇_v, so bias + rate (v − v_prev) misses them by exactly the products of
            v − v_prev); and the change of the loads at rest per unit of q̇_v held for one second
            (the joints' rows zero; the wheels' columns zero unless an external force turns with
            respect to the trunk, since the base's pose does not move the centre of mass in the
            trunk frame).
        load_constants: (2 × (6 + nv)) the loads at the previous command with q̈_v = 0 (the
            velocity products, gravity and the external force: the bias), and at rest at q.
        previous: The previous command (rad/s).
        period: Δt (s).
        braking_time: T_b (s) of the brake that certifies a command (`rows.zmp`).
        payload_terms: A callable returning the `unit_payload` terms (evaluated when first asked
            for), or None.
        clearance: (matrix, bound) of the obstacle rows matrix v ≤ bound (`clearance`), or None.
        push: What a horizontal force at the end effector adds (`PushTerms`), or None.
        derived: What the row families derive from this Linearisation once a period (the
            payload's models), by name.
    """

    mass_matrix: np.ndarray
    task_jacobian: np.ndarray
    end_effector: np.ndarray
    load_terms: np.ndarray
    load_constants: np.ndarray
    previous: np.ndarray
    period: float
    braking_time: float
    payload_terms: "Callable[[], PayloadTerms] | None" = None
    clearance: tuple | None = None
    push: PushTerms | None = None
    derived: dict = field(default_factory=dict, init=False, repr=False)

    @cached_property
    def points(self) -> LoadPoints:
        """The LoadPoints of this period: one product of the loads' terms for the matrices, one for
        the offsets."""
        on_matrices, on_offsets, rest_times = _point_coefficients(self.period, self.braking_time)
        terms = self.load_terms
        _, size, nv = terms.shape
        matrices = (on_matrices @ terms.reshape(3, -1)).reshape(-1, size, nv)
        rates = terms[:2] @ self.previous  # the inertia's and the products' rate's at v_prev
        offsets = on_offsets @ np.concatenate([self.load_constants, rates])
        return LoadPoints(matrices, offsets, rest_times)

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
        return replace(self, payload_terms=lambda: extra, load_terms=self.load_terms + mass * extra.load_terms,
                       load_constants=self.load_constants + mass * extra.load_static)

    @property
    def load_inertia(self) -> np.ndarray:
        """The loads per unit q̈_v ((6 + nv) × nv)."""
        return self.load_terms[0]

    @property
    def load_products_rate(self) -> np.ndarray:
        """The velocity products' loads per unit change of q̇_v ((6 + nv) × nv)."""
        return self.load_terms[1]

    @property
    def load_static_rate(self) -> np.ndarray:
        """The change of the loads at rest per unit of q̇_v held for one second ((6 + nv) × nv)."""
        return self.load_terms[2]

    @property
    def load_bias(self) -> np.ndarray:
        """The loads at the previous command with q̈_v = 0 (6 + nv)."""
        return self.load_constants[0]

    @property
    def load_static(self) -> np.ndarray:
        """The loads at rest at q (6 + nv)."""
        return self.load_constants[1]

    def command_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the support wrench over this period, q̈_v = (v − v_prev)/Δt: [f; τ] =
        matrix v + offset (6 × nv and 6; N, N·m)."""
        return self.points.matrices[START, WRENCH], self.points.offsets[START, WRENCH]

    def command_joint_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the joints' generalized forces over this period (nv × nv and nv; N·m, N)."""
        return self.points.matrices[START, 6:], self.points.offsets[START, 6:]

    def braking_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the support wrench as the brake starts from v: q̈_v = −v/T_b, the
        velocity products those of v."""
        return self.points.matrices[BRAKING, WRENCH], self.points.offsets[BRAKING, WRENCH]

    def braking_joint_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the joints' generalized forces as the brake starts from v."""
        return self.points.matrices[BRAKING, 6:], self.points.offsets[BRAKING, 6:]

    @property
    def inertia(self) -> np.ndarray:
        """The support wrench per unit q̈_v (6 × nv)."""
        return self.load_inertia[WRENCH]

    @property
    def bias(self) -> np.ndarray:
        """The support wrench at the previous command with q̈_v = 0 (6)."""
        return self.load_bias[WRENCH]

    @property
    def products_rate(self) -> np.ndarray:
        """The velocity products' wrench per unit change of q̇_v (6 × nv)."""
        return self.load_products_rate[WRENCH]

    @property
    def static(self) -> np.ndarray:
        """The support wrench at rest at q (6)."""
        return self.load_static[WRENCH]

    @property
    def static_rate(self) -> np.ndarray:
        """The change of the wrench at rest per unit of q̇_v held for one second (6 × nv)."""
        return self.load_static_rate[WRENCH]

    @property
    def joint_inertia(self) -> np.ndarray:
        """The joints' generalized forces per unit q̈_v (nv × nv)."""
        return self.load_inertia[6:]

    @property
    def joint_bias(self) -> np.ndarray:
        """The joints' generalized forces at the previous command with q̈_v = 0 (nv)."""
        return self.load_bias[6:]

    @property
    def joint_products_rate(self) -> np.ndarray:
        """The change of the joints' velocity products per unit change of q̇_v (nv × nv)."""
        return self.load_products_rate[6:]

    @property
    def joint_static(self) -> np.ndarray:
        """The joints' generalized forces at rest at q (nv)."""
        return self.load_static[6:]

    @property
    def weight(self) -> float:
        """f_z at rest (N): the robot's weight m·g, less any upward external force."""
        return float(self.load_static[FORCE_Z])


class PayloadTerms(NamedTuple):
    """What a point mass of 1 kg at the end effector's origin adds to a Linearisation's loads.

    Attributes:
        load_terms: As `Linearisation.load_terms` (3 × (6 + nv) × nv): its inertia, moving with
            the end effector (J_v q̈_v), no velocity products (left out), and the rate of its
            weight's share.
        load_static: At rest (6 + nv): its weight; the bias gains as much.
    """

    load_terms: np.ndarray
    load_static: np.ndarray


class PlantInputs(NamedTuple):
    """A period's inputs to the plant, laid out: the state, the accelerations of the inverse
    dynamics, and those of the robot's copies (`plant_copies`), or call by call.

    Attributes:
        velocity_map: K_plant(q) (plant velocities × nv).
        state: The plant's positions and velocities at (q, v_prev).
        bias_acceleration: K̇ q̇_v at the previous command (one per plant velocity).
        copies_state: The copies' positions and velocities, or None without copies.
        copies_acceleration: Their accelerations, or None without copies.
        velocities: Without copies, the plant's velocities of each call (2 nv × plant velocities).
        accelerations: Without copies, the accelerations of each call.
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
    """

    def __init__(self, robot, period: float, braking_time: float, push_terms: bool = False):
        self.robot = robot
        self.period = float(period)
        self.braking_time = float(braking_time)
        self.push_terms = push_terms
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
