"""Faults on contact physics: a true robot unlike the planner's model, a late and noisy state,
and a push the planner is not told of (`simulation.faults`).

        plant_state_adapter ─▶ configuration, velocity ─▶ measurement ─▶ planner
                                 (true: logged)            noise, delay

The plant's bodies take their true masses in the context (`perturb_plant`); a different
payload mass and ground friction are part of the model the contact plant is built from
(`true_scenario`). The noise is a pure function of the seed and the period's index, the
delay a ring of past measurements in the context's discrete state, so a run is the same
each time and nothing lives outside the context.
"""

import copy

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import BasicVector, Context, InputPort, LeafSystem, OutputPort

from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import FaultsConfig


def true_scenario(scenario: Scenario) -> Scenario:
    """The scenario the contact plant is built from: its payload mass and ground friction the
    faults' where they set them."""
    faults = scenario.simulation.faults
    true = copy.deepcopy(scenario)
    if faults.payload_mass is not None:
        true.payload.mass = faults.payload_mass
    if faults.friction is not None:
        true.simulation.friction = faults.friction
    return true


def perturb_plant(plant, context: Context, instance, base_body_name: str, faults: FaultsConfig) -> None:
    """Sets the true masses and inertias of the robot's bodies in the plant's `context`.

    Every body of `instance` gets faults.mass_scale times its mass and inertia; the base body's
    centre of mass moves by faults.centre_of_mass_offset (m, in its frame).

    Args:
        plant: The contact MultibodyPlant.
        context: Its context (in the diagram's).
        instance: The robot's model instance.
        base_body_name: The robot's base body.
        faults: The FaultsConfig.
    """
    offset = np.asarray(faults.centre_of_mass_offset, dtype=float)
    if faults.mass_scale == 1.0 and not np.any(offset):
        return
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        inertia = body.default_spatial_inertia()
        mass = inertia.get_mass()
        if mass == 0.0:
            continue
        centre = inertia.get_com()
        if body.name() == base_body_name:
            centre = centre + offset
        # The unit inertia about the centre of mass kept: a body of the same shape, scaled in mass.
        unit_about_centre = inertia.Shift(inertia.get_com()).get_unit_inertia()
        about_centre = SpatialInertia(faults.mass_scale * mass, np.zeros(3), unit_about_centre)
        body.SetSpatialInertiaInBodyFrame(context, about_centre.Shift(-centre))


class Measurement(LeafSystem):
    """The state the planner measures: the true one with noise, some control periods late.

    Inputs `configuration` (m, rad) and `velocity` (rad/s), the true state; outputs of the same
    names, measured. The noise is Gaussian with the given standard deviations, drawn once per
    control period from (seed, period index). With a delay of k ≥ 1 periods the output holds, from
    each update at t, the measurement taken at t − (k − 1)Δt, so that the controller's update at
    t + Δt reads the state of k periods before; with no delay it is the current state plus the
    current period's noise.

    Args:
        configuration_noise: Standard deviation per entry of q.
        velocity_noise: Standard deviation per entry of q̇_v.
        period: The control period Δt (s).
        delay_periods: k ≥ 0.
        seed: The noise's seed.

    .. pydrake_system::

        name: Measurement
        input_ports:
        - configuration
        - velocity
        output_ports:
        - configuration
        - velocity
    """

    def __init__(self, configuration_noise: ArrayLike, velocity_noise: ArrayLike, period: float,
                 delay_periods: int, seed: int):
        super().__init__()
        self._noise = np.concatenate([configuration_noise, velocity_noise]).astype(float)
        self._nq = len(configuration_noise)
        self._period, self._delay, self._seed = float(period), int(delay_periods), int(seed)
        size = self._noise.size
        self._configuration_input = self.DeclareVectorInputPort("configuration", self._nq)
        self._velocity_input = self.DeclareVectorInputPort("velocity", size - self._nq)
        if self._delay:
            self._ring = self.DeclareDiscreteState(self._delay * size)
            self.DeclareInitializationDiscreteUpdateEvent(self._fill)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._shift)
        self.DeclareVectorOutputPort("configuration", self._nq, self._calc_configuration)
        self.DeclareVectorOutputPort("velocity", size - self._nq, self._calc_velocity)

    def get_configuration_input_port(self) -> InputPort:
        return self._configuration_input

    def get_velocity_input_port(self) -> InputPort:
        return self._velocity_input

    def get_configuration_output_port(self) -> OutputPort:
        return self.GetOutputPort("configuration")

    def get_velocity_output_port(self) -> OutputPort:
        return self.GetOutputPort("velocity")

    def noise(self, period_index: int) -> np.ndarray:
        """The noise of one control period: [on q; on q̇_v]."""
        return self._noise * np.random.default_rng([self._seed, period_index]).standard_normal(self._noise.size)

    def _measured_now(self, context):
        index = int(round(context.get_time() / self._period))
        state = np.concatenate([self._configuration_input.Eval(context), self._velocity_input.Eval(context)])
        return state + self.noise(index)

    def _fill(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._ring).SetFromVector(np.tile(self._measured_now(context), self._delay))

    def _shift(self, context, discrete_state):
        size = self._noise.size
        ring = context.get_discrete_state(self._ring).get_value()
        discrete_state.get_mutable_vector(self._ring).SetFromVector(
            np.concatenate([ring[size:], self._measured_now(context)]))

    def _measured(self, context):
        if self._delay:
            return context.get_discrete_state(self._ring).get_value()[:self._noise.size]
        return self._measured_now(context)

    def _calc_configuration(self, context, output: BasicVector):
        output.SetFromVector(self._measured(context)[:self._nq])

    def _calc_velocity(self, context, output: BasicVector):
        output.SetFromVector(self._measured(context)[self._nq:])


class EndEffectorPushes(LeafSystem):
    """The forces on the end effector on the plant: a constant one, and a timed push.

    Output `applied_forces`: the list of ExternallyAppliedSpatialForce for the plant's
    applied_spatial_force input, at the end effector's origin, world frame.

    Args:
        end_effector_frame: The plant's end-effector frame.
        constant_force: Always applied (N, world frame).
        push: The PushConfig applied on [time, time + duration) (s).

    .. pydrake_system::

        name: EndEffectorPushes
        output_ports:
        - applied_forces
    """

    def __init__(self, end_effector_frame, constant_force: ArrayLike, push):
        super().__init__()
        self._body = end_effector_frame.body().index()
        self._point = end_effector_frame.GetFixedPoseInBodyFrame().translation()
        self._constant = np.asarray(constant_force, dtype=float)
        self._push = (float(push.time), float(push.time + push.duration), np.asarray(push.force, dtype=float))
        self.DeclareAbstractOutputPort("applied_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc_forces)

    def get_applied_forces_output_port(self) -> OutputPort:
        return self.GetOutputPort("applied_forces")

    def force_at(self, t: float) -> np.ndarray:
        """The total force (N, world frame) at time t (s)."""
        start, end, push = self._push
        return self._constant + (push if start <= t < end else 0.0)

    def _calc_forces(self, context, output):
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body
        force.p_BoBq_B = self._point
        force.F_Bq_W = SpatialForce(np.zeros(3), self.force_at(context.get_time()))
        output.set_value([force])
