"""The differential-drive base as a Drake system (paper eqs. 1 and 3)."""

import numpy as np

from stc_drake.integrators import HeldRateIntegrator
from stc_drake.kinematics import (
    BASE_POSE_SIZE,
    WHEEL_COUNT,
    DifferentialDriveGeometry,
    advance_base_pose,
    base_velocity,
)


class NonholonomicBase(HeldRateIntegrator):
    """The differential-drive base, driven by its wheel rates.

    Input `wheel_velocities` (ω_L, ω_R) in rad/s, positive driving forward.
    Outputs `pose` (x_t, y_t, θ_t): the trunk origin in the world ground plane (m)
    and the heading (rad); `wheel_angles` (rad); `velocity` (ẋ_t, ẏ_t, θ̇_t) in
    the world frame (m/s, rad/s). The axle centre never moves sideways (paper
    eq. 1); the pose follows the exact arc for wheel rates held between samples.
    """

    def __init__(self, geometry=None, initial_pose=(0.0, 0.0, 0.0), period=0.02):
        self.geometry = geometry or DifferentialDriveGeometry()
        initial = np.concatenate([np.asarray(initial_pose, dtype=float), np.zeros(WHEEL_COUNT)])
        super().__init__("wheel_velocities", WHEEL_COUNT, initial, period)
        self._pose_output = self._declare_slice_output("pose", 0, BASE_POSE_SIZE)
        self._wheel_angle_output = self._declare_slice_output(
            "wheel_angles", BASE_POSE_SIZE, WHEEL_COUNT)
        self._velocity_output = self.DeclareVectorOutputPort(
            "velocity", BASE_POSE_SIZE, self._calc_velocity,
            prerequisites_of_calc={self._current_value_cache.ticket(), self._rate_input.ticket()})

    def advance(self, value, rate, duration):
        pose = advance_base_pose(value[:BASE_POSE_SIZE], rate, duration, self.geometry)
        return np.concatenate([pose, value[BASE_POSE_SIZE:] + duration * rate])

    def set_pose(self, context, pose, wheel_angles=(0.0, 0.0)):
        """Sets the base pose (x_t, y_t, θ_t) and wheel angles at the last sample."""
        self.set_value(context, np.concatenate([pose, wheel_angles]))

    def get_wheel_velocities_input_port(self):
        return self.get_rate_input_port()

    def get_pose_output_port(self):
        return self._pose_output

    def get_wheel_angles_output_port(self):
        return self._wheel_angle_output

    def get_velocity_output_port(self):
        return self._velocity_output

    def _calc_velocity(self, context, output):
        theta = self.current_value(context)[2]
        output.SetFromVector(base_velocity(theta, self._rate_input.Eval(context), self.geometry))
