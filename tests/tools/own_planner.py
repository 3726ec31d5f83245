"""A planner of one's own, as a user writes one (`controller.planner: own_planner:add_resolved_rate_planner`):
resolved-rate control, v = J_v⁺ (ẋ_d + k_p (x_d − x)) by damped least squares, each period's
change scaled to the acceleration limits and the command to the velocity limits. It knows
nothing of the ZMP. In an StcPlanner, which adds the path, the ZMP monitor and the counts.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from stc_drake import add_stc_planner

DAMPING = 1e-3  # m/s per rad/s: the damped least squares' λ²


class ResolvedRate(LeafSystem):
    """The resolved-rate controller (module docstring); its status is always OK (0)."""

    def __init__(self, robot, config):
        super().__init__()
        self.robot, self.period, self.gain = robot, config.period, config.position_gain
        self.context = robot.plant.CreateDefaultContext()
        nv = robot.reduced_velocity_count
        self.velocity_limit = np.minimum(*np.abs(robot.velocity_limits()))
        self.step_limit = np.minimum(*np.abs(robot.acceleration_limits())) * config.period
        self.configuration = self.DeclareVectorInputPort("configuration", robot.configuration_size)
        self.position = self.DeclareVectorInputPort("end_effector_desired_position", 3)
        self.velocity = self.DeclareVectorInputPort("end_effector_desired_velocity", 3)
        self.command = self.DeclareDiscreteState(nv)
        self.acceleration = self.DeclareDiscreteState(nv)
        self.status = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
        self.DeclareStateOutputPort("velocity_command", self.command)
        self.DeclareStateOutputPort("acceleration", self.acceleration)
        self.DeclareStateOutputPort("status", self.status)

    def _update(self, context, state):
        q = self.configuration.Eval(context)
        previous = context.get_discrete_state(self.command).get_value()
        self.robot.set_state(self.context, q, previous)
        jacobian = self.robot.end_effector_jacobian(self.context) @ self.robot.velocity_map(q)
        error = self.position.Eval(context) - self.robot.end_effector_position(self.context)
        wanted = self.velocity.Eval(context) + self.gain * error
        command = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + DAMPING * np.eye(3), wanted)
        step = command - previous
        step *= min(1.0, np.min(self.step_limit / np.maximum(np.abs(step), 1e-12)))
        command = previous + step
        command *= min(1.0, np.min(self.velocity_limit / np.maximum(np.abs(command), 1e-12)))
        state.set_value(self.command, command)
        state.set_value(self.acceleration, (command - previous) / self.period)


def add_resolved_rate_planner(builder, robot, controller_config, *, monitor_config=None, path=None, start=None,
                              duration=None, external_force_size=3):
    """`add_stc_planner`'s signature and ports, with the resolved-rate controller."""
    return add_stc_planner(builder, robot, controller_config, monitor_config=monitor_config, path=path,
                           start=start, duration=duration, external_force_size=external_force_size,
                           controller=ResolvedRate(robot, controller_config))


def add_portless_planner(builder, robot, controller_config, **unused):
    """A factory whose system lacks the planner's ports: the benchmark must name it."""
    return builder.AddNamedSystem("portless", ResolvedRate(robot, controller_config))
