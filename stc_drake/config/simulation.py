"""How a scenario moves the robot: kinematically, or on contact physics."""

from dataclasses import dataclass

MODES = ("kinematic", "contact")


PERIOD_TOLERANCE = 1e-9  # relative: a control period this close to whole plant steps is whole


@dataclass
class SimulationConfig:
    """How a scenario moves the robot.

    All but `mode` apply to contact mode only.

    Attributes:
        mode: "kinematic" integrates the command exactly; "contact" drives a dynamic
            plant standing on the ground.
        time_step: Of the plant (s; the control period is whole steps of it).
        friction: The Coulomb coefficient between the ground and the robot (the caster
            stays frictionless).
        hold: How long the run goes on after the path ends (s), the planner braking to rest.
        feedforward: Add the inverse-dynamics torques of the commanded motion to the
            actuators' PD.
    """

    mode: str = "kinematic"
    time_step: float = 0.001
    friction: float = 0.9
    hold: float = 1.0
    feedforward: bool = True

    @property
    def contact(self) -> bool:
        """Whether the mode is contact."""
        return self.mode == "contact"
