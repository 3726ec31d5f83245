"""The robot's plant with every welded body merged into the body it hangs from.

A model's fixed links (covers, sensors, a held head, a payload at the end effector) are
bodies of their own in a MultibodyPlant, and every inverse-dynamics call walks them all:
TIAGo's plant has 39 bodies, 27 of them welded, and a call with its state set costs about
three times as much as on the reference robot's 7 bodies. Merged, each body that moves
carries the spatial inertia of everything welded to it, and the dynamics are the same in 12
bodies (the world's among them). The merged plant is
built from the robot's own plant (its joints, frames and inertias at its default state), so
the plant stays the one model of the robot; `check_merged_plant` holds the merged plant's mass
matrix, velocity products and gravity forces to the plant's when it is built.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    FixedOffsetFrame,
    ModelInstanceIndex,
    MultibodyForces,
    PrismaticJoint,
    QuaternionFloatingJoint,
    RevoluteJoint,
    SpatialInertia,
)

from stc_drake.robots.dynamics_checks import require_same_term

CHECK_VELOCITY = 0.5  # rad/s, m/s: every velocity of the state the check compares the velocity products at
COPIED_JOINTS = (RevoluteJoint, PrismaticJoint, QuaternionFloatingJoint)  # the moving joints a merged plant copies


@dataclass(frozen=True)
class MergedPlant:
    """A finalized MultibodyPlant with the robot's welded bodies merged, and how its
    positions and velocities are the plant's.

    Attributes:
        plant: The merged plant (no geometry, no actuators: dynamics only).
        positions: The plant's position index of each merged position: q_merged = q[positions].
        velocities: Likewise of each velocity: v_merged = v[velocities], and the plant's
            generalized forces are τ[velocities] = τ_merged.
    """

    plant: MultibodyPlant
    positions: np.ndarray
    velocities: np.ndarray

    @classmethod
    def of(cls, plant: MultibodyPlant) -> "MergedPlant | None":
        """The MergedPlant of a finalized plant, checked against it (`check_merged_plant`), or
        None when no body is welded to another, or a joint that moves is of a kind other than
        COPIED_JOINTS (the plant then serves as it is).

        Args:
            plant: The robot's finalized plant.

        Returns:
            The MergedPlant, or None.

        Raises:
            RuntimeError: If the merged plant's positions, velocities or dynamics are not the
                plant's (`check_merged_plant`).
        """
        joints = [plant.get_joint(index) for instance in range(plant.num_model_instances())
                  for index in plant.GetJointIndices(ModelInstanceIndex(instance))]
        moving = [joint for joint in joints if joint.num_velocities()]
        if len(moving) == len(joints) or not all(isinstance(joint, COPIED_JOINTS) for joint in moving):
            return None
        context = plant.CreateDefaultContext()
        inboard = {joint.child_body().index(): joint for joint in joints}

        def mobilized(body):
            """The body that `body` is welded to, through any chain of welds, that moves (or the world)."""
            while body.index() in inboard and not inboard[body.index()].num_velocities():
                body = inboard[body.index()].parent_body()
            return body

        world = plant.world_body()
        groups = {}
        for index in range(plant.num_bodies()):
            body = plant.get_body(BodyIndex(index))
            root = mobilized(body)
            if root.index() != world.index():
                groups.setdefault(root.index(), (root, []))[1].append(body)
        merged = MultibodyPlant(time_step=0.0)
        merged.mutable_gravity_field().set_gravity_vector(plant.gravity_field().gravity_vector())
        bodies = {}
        for root, members in groups.values():
            inertia = SpatialInertia.Zero()
            for body in members:
                X_RB = plant.CalcRelativeTransform(context, root.body_frame(), body.body_frame())
                # The member's inertia about its origin, in its frame, re-expressed in the root's
                # frame and shifted to the root's origin.
                inertia += body.CalcSpatialInertiaInBodyFrame(context).ReExpress(X_RB.rotation()).Shift(
                    -X_RB.translation())
            bodies[root.index()] = merged.AddRigidBody(root.name(), inertia)

        frames = {}  # each frame once, however many joints it carries

        def merged_frame(frame):
            """`frame` as a frame of the merged body it is welded to."""
            if frame.index() not in frames:
                root = mobilized(frame.body())
                body = merged.world_body() if root.index() == world.index() else bodies[root.index()]
                frames[frame.index()] = merged.AddFrame(FixedOffsetFrame(
                    f"{frame.name()} of {frame.body().name()}", body.body_frame(),
                    plant.CalcRelativeTransform(context, root.body_frame(), frame)))
            return frames[frame.index()]

        pairs = []
        for joint in moving:
            copy = copied_joint(joint, merged_frame(joint.frame_on_parent()), merged_frame(joint.frame_on_child()))
            pairs.append((joint, merged.AddJoint(copy)))
        merged.Finalize()
        positions = np.zeros(merged.num_positions(), dtype=int)
        velocities = np.zeros(merged.num_velocities(), dtype=int)
        for joint, copy in pairs:
            positions[copy.position_start():copy.position_start() + copy.num_positions()] = np.arange(
                joint.position_start(), joint.position_start() + joint.num_positions())
            velocities[copy.velocity_start():copy.velocity_start() + copy.num_velocities()] = np.arange(
                joint.velocity_start(), joint.velocity_start() + joint.num_velocities())
        if merged.num_velocities() != plant.num_velocities() or merged.num_positions() != plant.num_positions():
            raise RuntimeError(f"the plant with its welded bodies merged has {merged.num_positions()} positions and "
                               f"{merged.num_velocities()} velocities, the plant {plant.num_positions()} and "
                               f"{plant.num_velocities()}")
        result = cls(merged, positions, velocities)
        check_merged_plant(plant, result)
        return result

    def set_state(self, context, positions: np.ndarray, velocities: np.ndarray) -> None:
        """Puts the plant's positions and velocities into a context of the merged plant."""
        self.plant.SetPositionsAndVelocities(context, np.concatenate([positions[self.positions],
                                                                       velocities[self.velocities]]))

    def generalized_forces(self, merged_forces: np.ndarray) -> np.ndarray:
        """The plant's generalized forces of the merged plant's (same units, the plant's order)."""
        forces = np.empty(merged_forces.size)
        forces[self.velocities] = merged_forces
        return forces


def copied_joint(joint, parent, child):
    """A new joint of `joint`'s kind (one of COPIED_JOINTS), name and axis between the frames
    `parent` and `child` of another plant."""
    if isinstance(joint, RevoluteJoint):
        return RevoluteJoint(joint.name(), parent, child, joint.revolute_axis())
    if isinstance(joint, PrismaticJoint):
        return PrismaticJoint(joint.name(), parent, child, joint.translation_axis())
    return QuaternionFloatingJoint(joint.name(), parent, child)


def check_merged_plant(plant: MultibodyPlant, merged: MergedPlant) -> None:
    """Checks that the merged plant's mass matrix, velocity products (C v, at every velocity
    CHECK_VELOCITY) and gravity forces are the plant's at its default positions
    (`require_same_term`).

    Args:
        plant: The robot's plant.
        merged: The MergedPlant made of it.

    Raises:
        RuntimeError: Naming the term, the entry that differs most and both values, if one differs.
    """
    context, merged_context = plant.CreateDefaultContext(), merged.plant.CreateDefaultContext()
    velocities = np.full(plant.num_velocities(), CHECK_VELOCITY)
    plant.SetVelocities(context, velocities)
    merged.set_state(merged_context, plant.GetPositions(context), velocities)
    order = merged.velocities
    rest, merged_rest = np.zeros(plant.num_velocities()), np.zeros(merged.plant.num_velocities())
    mass_matrix = np.empty((plant.num_velocities(),) * 2)
    mass_matrix[np.ix_(order, order)] = merged.plant.CalcMassMatrix(merged_context)
    terms = {
        "mass matrix": (plant.CalcMassMatrix(context), mass_matrix),
        "velocity products": (plant.CalcInverseDynamics(context, rest, MultibodyForces(plant)),
                              merged.generalized_forces(merged.plant.CalcInverseDynamics(
                                  merged_context, merged_rest, MultibodyForces(merged.plant)))),
        "gravity forces": (plant.CalcGravityGeneralizedForces(context),
                           merged.generalized_forces(merged.plant.CalcGravityGeneralizedForces(merged_context))),
    }
    for name, (expected, got) in terms.items():
        require_same_term(name, expected, got, "the plant with its welded bodies merged")
