"""A load carried in the hand: a rigid body welded to the end-effector frame.

The payload is part of the plant, so everything that reads the plant (the
controller's linearisation, the monitor's support wrench, the contact
simulation) carries it without further ado.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, RotationalInertia, SpatialInertia

PAYLOAD_BODY = "payload"
PAYLOAD_COLOUR = np.array([0.85, 0.55, 0.1, 1.0])  # RGBA
PAYLOAD_DENSITY = 1000.0  # kg/m³, for the size of the sphere drawn at its centre of mass


@dataclass
class PayloadConfig:
    """mass (kg; 0 is no payload); centre_of_mass in the end-effector frame (m);
    inertia: the principal moments Ixx, Iyy, Izz about the centre of mass, along
    the end-effector frame's axes (kg·m²)."""

    mass: float = 0.0
    centre_of_mass: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    inertia: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    @property
    def present(self) -> bool:
        return self.mass > 0.0


def check_payload_config(config: PayloadConfig) -> None:
    """Raises ValueError naming the payload field that is not a physical body."""
    if not (np.isfinite(config.mass) and config.mass >= 0):
        raise ValueError(f"payload.mass must be finite and ≥ 0 (kg; 0 is no payload), got {config.mass}")
    if len(config.centre_of_mass) != 3 or not np.all(np.isfinite(config.centre_of_mass)):
        raise ValueError("payload.centre_of_mass needs 3 finite numbers (m, end-effector frame), "
                         f"got {config.centre_of_mass}")
    moments = np.asarray(config.inertia, dtype=float)
    if moments.shape != (3,) or not np.all(np.isfinite(moments)) or np.any(moments < 0):
        raise ValueError(f"payload.inertia needs 3 finite moments ≥ 0 (Ixx, Iyy, Izz in kg·m²), got {config.inertia}")
    total = moments.sum()
    if np.any(2.0 * moments > total + 1e-12 * max(total, 1e-300)):
        raise ValueError(f"payload.inertia {config.inertia}: no moment may exceed the sum of the other two "
                         "(the triangle inequality of a rigid body)")


def add_payload(plant: MultibodyPlant, instance: ModelInstanceIndex, end_effector_frame: str,
                config: PayloadConfig) -> None:
    """Welds the payload of `config` to the frame `end_effector_frame` of model `instance`
    in an unfinalized plant; nothing when its mass is 0. Registers a sphere at its centre
    of mass for illustration when the plant has a SceneGraph."""
    check_payload_config(config)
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
