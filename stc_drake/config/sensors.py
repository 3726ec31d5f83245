"""What the robot's sensors get wrong: the noise of a measured state and of the trunk's tilt
(SI units but for degrees)."""

from dataclasses import dataclass


@dataclass
class StateNoiseConfig:
    """Standard deviations of the Gaussian noise on a measured state, one draw per control period:
    the base's pose from a localiser, the joints' angles and rates from their encoders.

    Attributes:
        position: On the base's x_t and y_t (m).
        heading_deg: On the base's heading θ_t (degrees).
        joint_angle_deg: On every revolute joint's angle (degrees).
        joint_position: On every prismatic joint's position (m).
        velocity: On every measured rate of q̇_v: the wheels' and the joints' (rad/s, m/s).
    """

    position: float = 0.0
    heading_deg: float = 0.0
    joint_angle_deg: float = 0.0
    joint_position: float = 0.0
    velocity: float = 0.0

    # Keys of earlier versions, refused with what replaces them (`config.schema`).
    RETIRED_KEYS = {
        "angle_deg": "one angle for the heading and every joint is split: heading_deg (the base's heading, "
                     "a localiser's) and joint_angle_deg (the revolute joints', their encoders'); position "
                     "is the base's x and y alone, joint_position the prismatic joints'",
    }

    @property
    def any(self) -> bool:
        """Whether any of the noise is set."""
        return self != StateNoiseConfig()


@dataclass
class ImuNoiseConfig:
    """Standard deviations of the Gaussian noise on the trunk's tilt as an IMU measures it, one
    draw per control period.

    Attributes:
        tilt_deg: On its roll and its pitch (degrees).
        rate_deg_s: On their rates, the trunk's angular velocity about its x and y axes (degrees/s).
    """

    tilt_deg: float = 0.0
    rate_deg_s: float = 0.0
