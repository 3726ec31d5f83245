"""The port contract of a planner system, so that a planner of one's own runs where ours does.

`add_stc_planner` adds an StcPlanner; a planner of one's own (`controller.planner:
module:function`) is a function with the same signature that adds a system with the same ports
(PLANNER_INPUTS, PLANNER_OUTPUTS and, without a path of its own, PATH_INPUTS; with one,
`end_effector_desired_position` out). The easy way to write one is a controller of one's own in
an StcPlanner (`StcPlanner(..., controller=...)`): it needs only CONTROLLER_INPUTS and
CONTROLLER_OUTPUTS, and the StcPlanner adds the path, the ZMP monitor and the counts.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem, OutputPort, System

from stc_drake.planning.decision import ControllerStatus

PLANNER_INPUTS = ("configuration", "velocity", "end_effector_external_force", "geometry_query", "trunk_tilt")
PATH_INPUTS = ("end_effector_desired_position", "end_effector_desired_velocity")  # a planner without a path
PLANNER_OUTPUTS = ("velocity_command", "acceleration", "predicted_stability_twists", "status", "periods_by_status",
                   "periods_by_binding", "relaxed_periods_by_binding", "relaxed_periods_within_noise",
                   "support_wrench", "stability_twists", "zmp", "margin", "measured_tilt", "support_heights",
                   "replan")
# What an StcPlanner offers beyond the contract; a planner of one's own may leave them out.
OPTIONAL_PLANNER_OUTPUTS = ("stopped_periods_by_cause",)
CONTROLLER_INPUTS = ("configuration", *PATH_INPUTS)
CONTROLLER_OUTPUTS = ("velocity_command", "acceleration", "status")
# What an StcPlanner takes from its controller where it has them, and otherwise makes itself.
CONTROLLER_OPTIONAL_INPUTS = ("end_effector_external_force", "geometry_query", "trunk_tilt")
COUNT_OUTPUTS = ("periods_by_status", "periods_by_binding", "relaxed_periods_by_binding",
                 "relaxed_periods_within_noise")


def missing_ports(system: System, inputs: tuple, outputs: tuple) -> list[str]:
    """The names of `inputs` and `outputs` that `system` lacks, as 'input NAME' and 'output NAME'."""
    return ([f"input {name}" for name in inputs if not system.HasInputPort(name)]
            + [f"output {name}" for name in outputs if not system.HasOutputPort(name)])


def check_planner_ports(system: System, *, has_path: bool, what: str = "the planner") -> None:
    """Raises ValueError naming every port of the planner contract (module docstring) that
    `system` lacks.

    Args:
        system: The planner system.
        has_path: Whether it has a path of its own (it then gives `end_effector_desired_position`).
        what: What the message calls the system.
    """
    inputs = PLANNER_INPUTS + (() if has_path else PATH_INPUTS)
    outputs = PLANNER_OUTPUTS + (("end_effector_desired_position",) if has_path else ())
    missing = missing_ports(system, inputs, outputs)
    if missing:
        raise ValueError(f"{what} '{system.get_name()}' does not give the planner's ports: it lacks "
                         f"{', '.join(missing)} (stc_drake.planning.planner_ports)")


class StatusCounter(LeafSystem):
    """How many control periods ended in each ControllerStatus, for a controller that does not
    count them: at each period (s) it adds one to the count of the `status` input.

    Inputs: `status` (a ControllerStatus, as a number). Outputs: `periods_by_status`, one count
    per ControllerStatus, in its order.

    Args:
        period: Δt (s), the controller's.
    """

    def __init__(self, period: float):
        super().__init__()
        self._status_input = self.DeclareVectorInputPort("status", 1)
        self._counts = self.DeclareDiscreteState(len(ControllerStatus))
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), float(period), self._count)
        self._counts_output = self.DeclareStateOutputPort("periods_by_status", self._counts)

    def get_periods_by_status_output_port(self) -> OutputPort:
        return self._counts_output

    def _count(self, context, discrete_state):
        status = self._status_input.Eval(context)[0]
        if not (np.isfinite(status) and float(status).is_integer() and 0 <= status < len(ControllerStatus)):
            raise ValueError(f"{self.get_name()}: input 'status' is no ControllerStatus: {status}")
        counts = discrete_state.get_mutable_vector(self._counts)
        counts.SetAtIndex(int(status), counts.GetAtIndex(int(status)) + 1.0)

