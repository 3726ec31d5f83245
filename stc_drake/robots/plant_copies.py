"""Copies of the robot's dynamics side by side in one plant: many velocities, one call.

The linearisation's velocity products' rate is a central difference of inverse dynamics
at one configuration, two calls per column of K: 10 calls a period on the reference robot,
20 on TIAGo. In one plant that holds that many copies of the robot's tree, each on its own
floating base and each set to its own velocity and acceleration, one call gives them all.
Drake walks each copy as it walks the robot, so each copy's forces are the robot's own to the
last bit; what one call saves is the calls' setting, dispatch and Python. The copies are of
the robot's plant, or of its merged plant (`MergedPlant`) where it has one, and
`check_plant_copies` holds each copy's mass matrix, velocity products and gravity forces to
the plant's when they are built.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, FixedOffsetFrame, JointIndex, MultibodyForces

from stc_drake.robots.dynamics_checks import require_same_term
from stc_drake.robots.merged_plant import COPIED_JOINTS, copied_joint

CHECK_VELOCITY = 0.5  # rad/s, m/s: copy c's velocities at the check are (c + 1) times this


@dataclass(frozen=True)
class PlantCopies:
    """`count` copies of a plant's tree in one finalized MultibodyPlant, and how its positions
    and velocities are the robot's plant's.

    Attributes:
        plant: The plant of the copies (no geometry, no actuators: dynamics only).
        count: How many copies it holds.
        positions: The robot plant's position index of each of its positions: every copy at the
            robot's positions q is q[positions].
        velocities: The robot plant's velocity index of each of its velocities.
        copy: The copy each of its velocities belongs to: the copies at velocities V (count ×
            the robot plant's velocities, a row per copy) are V[copy, velocities].
    """

    plant: MultibodyPlant
    count: int
    positions: np.ndarray
    velocities: np.ndarray
    copy: np.ndarray

    @classmethod
    def of(cls, robot_plant: MultibodyPlant, count: int, source: MultibodyPlant | None = None,
           positions: np.ndarray | None = None, velocities: np.ndarray | None = None) -> "PlantCopies | None":
        """`count` copies of `source` (the robot's plant itself, or its merged plant), checked
        against the robot's plant (`check_plant_copies`); None when a joint of `source` is not
        one of COPIED_JOINTS (a weld, or another kind).

        Args:
            robot_plant: The robot's finalized plant.
            count: How many copies (≥ 1).
            source: The finalized plant to copy, with the robot's dynamics; None for `robot_plant`.
            positions: The robot plant's index of each of the source's positions (None: the same).
            velocities: Likewise of each of its velocities.

        Returns:
            The PlantCopies, or None.

        Raises:
            ValueError: If `count` is not a positive whole number.
            RuntimeError: If a copy's dynamics are not the robot plant's (`check_plant_copies`).
        """
        if not (isinstance(count, (int, np.integer)) and count >= 1):
            raise ValueError(f"count: a positive whole number of copies, not {count!r}")
        source = robot_plant if source is None else source
        joints = [source.get_joint(JointIndex(index)) for index in range(source.num_joints())]
        if not all(isinstance(joint, COPIED_JOINTS) for joint in joints):
            return None
        identity_q, identity_v = np.arange(source.num_positions()), np.arange(source.num_velocities())
        positions = identity_q if positions is None else np.asarray(positions)
        velocities = identity_v if velocities is None else np.asarray(velocities)
        context = source.CreateDefaultContext()
        plant = MultibodyPlant(time_step=0.0)
        plant.mutable_gravity_field().set_gravity_vector(source.gravity_field().gravity_vector())
        pairs = []
        for number in range(count):
            instance = plant.AddModelInstance(f"copy {number}")
            bodies = {index: plant.AddRigidBody(source.get_body(BodyIndex(index)).name(), instance,
                                                source.get_body(BodyIndex(index)).CalcSpatialInertiaInBodyFrame(context))
                      for index in range(1, source.num_bodies())}

            frames = {}  # each frame once, however many joints it carries

            def copied(frame):
                """`frame` as a frame of its body's copy (the world's, on the world)."""
                if frame.index() not in frames:
                    body = plant.world_body() if frame.body().index() == 0 else bodies[int(frame.body().index())]
                    frames[frame.index()] = plant.AddFrame(FixedOffsetFrame(
                        f"{frame.name()} of {frame.body().name()}", body.body_frame(), frame.GetFixedPoseInBodyFrame(),
                        instance))
                return frames[frame.index()]

            for joint in joints:
                copy = copied_joint(joint, copied(joint.frame_on_parent()), copied(joint.frame_on_child()))
                pairs.append((number, joint, plant.AddJoint(copy)))
        plant.Finalize()
        copy_positions = np.zeros(plant.num_positions(), dtype=int)
        copy_velocities = np.zeros(plant.num_velocities(), dtype=int)
        copy_of = np.zeros(plant.num_velocities(), dtype=int)
        for number, joint, copy in pairs:
            q_from, v_from = joint.position_start(), joint.velocity_start()
            q_slice = slice(copy.position_start(), copy.position_start() + copy.num_positions())
            v_slice = slice(copy.velocity_start(), copy.velocity_start() + copy.num_velocities())
            copy_positions[q_slice] = positions[q_from:q_from + joint.num_positions()]
            copy_velocities[v_slice] = velocities[v_from:v_from + joint.num_velocities()]
            copy_of[v_slice] = number
        result = cls(plant, int(count), copy_positions, copy_velocities, copy_of)
        check_plant_copies(robot_plant, result)
        return result

    def set_state(self, context, positions: np.ndarray, velocity_rows: np.ndarray) -> None:
        """Puts every copy at the robot plant's `positions`, copy c at its velocities
        `velocity_rows[c]` (count × the robot plant's velocities), into a context of `plant`."""
        self.plant.SetPositionsAndVelocities(context, np.concatenate([
            positions[self.positions], velocity_rows[self.copy, self.velocities]]))

    def inverse_dynamics(self, context, acceleration_rows: np.ndarray, forces: MultibodyForces) -> np.ndarray:
        """Each copy's generalized forces (count × the robot plant's velocities, its order) for
        the state `set_state` put into `context` and copy c's accelerations
        `acceleration_rows[c]`, with the applied `forces` (a MultibodyForces of `plant`)."""
        rows = np.empty((self.count, self.plant.num_velocities() // self.count))
        rows[self.copy, self.velocities] = self.plant.CalcInverseDynamics(
            context, acceleration_rows[self.copy, self.velocities], forces)
        return rows


def check_plant_copies(robot_plant: MultibodyPlant, copies: PlantCopies) -> None:
    """Checks that each copy's mass matrix, velocity products (copy c at every velocity (c + 1)
    CHECK_VELOCITY) and gravity forces are the robot plant's at its default positions
    (`require_same_term`).

    Args:
        robot_plant: The robot's plant.
        copies: The PlantCopies made of it.

    Raises:
        RuntimeError: Naming the term and the copy, the entry that differs most and both values,
            if one differs.
    """
    nv, nq, count = robot_plant.num_velocities(), robot_plant.num_positions(), copies.count
    if copies.plant.num_velocities() != count * nv or copies.plant.num_positions() != count * nq:
        raise RuntimeError(f"{count} copies of the robot's plant have {copies.plant.num_positions()} positions and "
                           f"{copies.plant.num_velocities()} velocities, not {count} times its "
                           f"{nq} and {nv}")
    context, copies_context = robot_plant.CreateDefaultContext(), copies.plant.CreateDefaultContext()
    rows = CHECK_VELOCITY * np.outer(np.arange(1, count + 1), np.ones(nv))
    copies.set_state(copies_context, robot_plant.GetPositions(context), rows)
    products = copies.inverse_dynamics(copies_context, np.zeros((count, nv)), MultibodyForces(copies.plant))
    gravity = np.empty((count, nv))
    gravity[copies.copy, copies.velocities] = copies.plant.CalcGravityGeneralizedForces(copies_context)
    mass_matrix = copies.plant.CalcMassMatrix(copies_context)
    robot_mass_matrix = robot_plant.CalcMassMatrix(context)
    robot_gravity = robot_plant.CalcGravityGeneralizedForces(context)
    for number in range(count):
        robot_plant.SetVelocities(context, rows[number])
        own = np.flatnonzero(copies.copy == number)
        mass = np.empty((nv, nv))
        mass[np.ix_(copies.velocities[own], copies.velocities[own])] = mass_matrix[np.ix_(own, own)]
        route = f"copy {number} of the robot's plant"
        require_same_term("mass matrix", robot_mass_matrix, mass, route)
        # Inverse dynamics at zero acceleration: the velocity products, less the gravity forces.
        require_same_term("velocity products", robot_plant.CalcInverseDynamics(
            context, np.zeros(nv), MultibodyForces(robot_plant)), products[number], route)
        require_same_term("gravity forces", robot_gravity, gravity[number], route)
