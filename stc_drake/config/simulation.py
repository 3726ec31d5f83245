"""How a scenario moves the robot: kinematically, or on contact physics."""

from dataclasses import dataclass, field
from typing import Optional

from stc_drake.config.sensors import ImuNoiseConfig, StateNoiseConfig
from stc_drake.config.wire import WireFaultsConfig

MODES = ("kinematic", "contact")


PERIOD_TOLERANCE = 1e-9  # relative: a control period this close to whole plant steps is whole


@dataclass
class PushConfig:
    """A push on the end effector that the planner is not told of.

    Attributes:
        time: When it starts (s).
        duration: How long it lasts (s); 0 is no push.
        force: The force (N, world frame, at the end effector's origin).
    """

    time: float = 0.0
    duration: float = 0.0
    force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class FaultsConfig:
    """How the contact plant and the measurements differ from what the planner assumes.

    The plant gets the true, perturbed robot; the planner keeps the nominal one.

    Attributes:
        mass_scale: Every robot body's mass and inertia on the plant, times this (1 is nominal).
        payload_mass: The payload's true mass (kg), or None for the scenario's payload.mass.
        centre_of_mass_offset: The true trunk centre of mass, moved by this (m, trunk frame).
        friction: The true Coulomb coefficient of the ground, or None for simulation.friction.
        state_noise: Noise on the measured state (StateNoiseConfig), drawn from simulation.seed.
        imu_noise: Noise on the trunk's measured tilt and its rates (ImuNoiseConfig), drawn from
            simulation.seed; the tilt is measured without delay.
        delay_periods: The measured state reaches the planner this many control periods late.
        push: A push the planner is not told of (PushConfig).
        wire: What the wire to the robot loses and delays, in a run over it (WireFaultsConfig).
    """

    mass_scale: float = 1.0
    payload_mass: Optional[float] = None
    centre_of_mass_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    friction: Optional[float] = None
    state_noise: StateNoiseConfig = field(default_factory=StateNoiseConfig)
    imu_noise: ImuNoiseConfig = field(default_factory=ImuNoiseConfig)
    delay_periods: int = 0
    push: PushConfig = field(default_factory=PushConfig)
    wire: WireFaultsConfig = field(default_factory=WireFaultsConfig)

    @property
    def any(self) -> bool:
        """Whether any fault is set."""
        return self != FaultsConfig()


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
        faults: What the plant and the measurements get wrong (FaultsConfig).
        seed: The seed of the state noise.
    """

    mode: str = "kinematic"
    time_step: float = 0.001
    friction: float = 0.9
    hold: float = 1.0
    feedforward: bool = True
    faults: FaultsConfig = field(default_factory=FaultsConfig)
    seed: int = 0

    @property
    def contact(self) -> bool:
        """Whether the mode is contact."""
        return self.mode == "contact"
