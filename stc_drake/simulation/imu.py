"""The trunk's tilt as an IMU on it measures it: its roll and pitch from the vertical and their
rates, with the noise of `simulation.faults.imu_noise`.

        plant_state ─▶ trunk_imu ─▶ trunk_tilt (roll, pitch, their rates) ─▶ planner, monitor

The noise is a pure function of the seed and the period's index, as the state's is
(`faults.Measurement`), from a stream of its own; the tilt is measured without delay.
"""

import numpy as np
from numpy.typing import ArrayLike
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import BasicVector, InputPort, LeafSystem, OutputPort

from stc_drake.planning.ports import eval_finite_inputs
from stc_drake.planning.tilt import TILT_SIZE
from stc_drake.robots.robot_model import RobotModel

IMU_STREAM = 1  # the noise's stream, apart from the state's


class TrunkImu(LeafSystem):
    """The trunk's measured tilt.

    Input `plant_state` [positions; velocities] of the contact plant that `robot` (a RobotModel
    of it) describes. Output `trunk_tilt` (roll φ, pitch ϑ, ω_x, ω_y): the trunk's roll and
    pitch (rad) of its roll-pitch-yaw angles in the world, R = R_z(ψ) R_y(ϑ) R_x(φ), and its
    angular velocity about its own x and y axes (rad/s), as a gyroscope on it reads them; each
    with Gaussian noise of the standard deviations given, drawn once per control period.

    Args:
        robot: The RobotModel of the contact plant.
        tilt_noise: The noise's standard deviation on φ and ϑ (rad).
        rate_noise: On ω_x and ω_y (rad/s).
        period: The control period Δt (s).
        seed: The noise's seed.

    .. pydrake_system::

        name: TrunkImu
        input_ports:
        - plant_state
        output_ports:
        - trunk_tilt
    """

    def __init__(self, robot: RobotModel, tilt_noise: float = 0.0, rate_noise: float = 0.0, period: float = 0.02,
                 seed: int = 0):
        super().__init__()
        self._robot = robot
        plant = robot.plant
        self._positions = plant.num_positions()
        self._base_velocities = robot.base_body.floating_velocities_start_in_v() + plant.num_positions()
        self._noise = np.array([tilt_noise, tilt_noise, rate_noise, rate_noise], dtype=float)
        self._period, self._seed = float(period), int(seed)
        self._state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("trunk_tilt", TILT_SIZE, self._calc_tilt, {self._state_input.ticket()})

    def get_plant_state_input_port(self) -> InputPort:
        return self._state_input

    def get_trunk_tilt_output_port(self) -> OutputPort:
        return self.GetOutputPort("trunk_tilt")

    def true_tilt(self, state: ArrayLike) -> np.ndarray:
        """(φ, ϑ, ω_x, ω_y) of a plant state, without noise (rad, rad/s)."""
        state = np.asarray(state, dtype=float)
        rotation = self._robot.trunk_pose_from_plant(state[:self._positions]).rotation()
        angles = RollPitchYaw(rotation)
        rate = rotation.matrix().T @ state[self._base_velocities:self._base_velocities + 3]  # in the trunk frame
        return np.array([angles.roll_angle(), angles.pitch_angle(), rate[0], rate[1]])

    def noise(self, period_index: int) -> np.ndarray:
        """The noise of one control period on (φ, ϑ, ω_x, ω_y)."""
        if not self._noise.any():
            return np.zeros(TILT_SIZE)
        return self._noise * np.random.default_rng([self._seed, period_index, IMU_STREAM]).standard_normal(TILT_SIZE)

    def _calc_tilt(self, context, output: BasicVector):
        (state,) = eval_finite_inputs(self, context, (self._state_input,))
        index = int(round(context.get_time() / self._period))
        output.SetFromVector(self.true_tilt(state) + self.noise(index))
