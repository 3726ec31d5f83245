"""A load carried in the hand: a rigid body welded to the end-effector frame.

The payload is part of the plant, so everything that reads the plant (the
controller's linearisation, the monitor's support wrench, the contact
simulation) carries it without further ado.
"""

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, RotationalInertia, SpatialInertia

from stc_drake.config.robot import PayloadConfig

PAYLOAD_BODY = "payload"
PAYLOAD_COLOUR = np.array([0.85, 0.55, 0.1, 1.0])  # RGBA
PAYLOAD_DENSITY = 1000.0  # kg/m³, for the size of the sphere drawn at its centre of mass


def add_payload(plant: MultibodyPlant, instance: ModelInstanceIndex, end_effector_frame: str,
                config: PayloadConfig) -> None:
    """Welds the payload of `config` to the frame `end_effector_frame` of model `instance`.

    Nothing is added when its mass is 0. Registers a sphere at its centre of mass
    for illustration when the plant has a SceneGraph.

    Args:
        plant: The plant, not yet finalized.
        instance: The robot's model instance.
        end_effector_frame: The name of the frame the payload is welded to.
        config: The payload.

    Raises:
        ValueError: If the model has no frame `end_effector_frame`.
    """
    if not config.present:
        return
    try:
        frame = plant.GetFrameByName(end_effector_frame, instance)
    except RuntimeError:
        raise ValueError(f"payload: the model has no end-effector frame '{end_effector_frame}'") from None
    inertia = SpatialInertia.MakeFromCentralInertia(
        config.mass, np.asarray(config.centre_of_mass, dtype=float), RotationalInertia(*config.inertia))
    body = plant.AddRigidBody(PAYLOAD_BODY, instance, inertia)
    plant.WeldFrames(frame, body.body_frame(), RigidTransform())
    if plant.geometry_source_is_registered():
        radius = (3.0 * config.mass / (4.0 * np.pi * PAYLOAD_DENSITY)) ** (1.0 / 3.0)
        plant.RegisterVisualGeometry(body, RigidTransform(config.centre_of_mass), Sphere(radius),
                                     PAYLOAD_BODY, PAYLOAD_COLOUR)
