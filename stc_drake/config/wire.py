"""The wire between the planner and a robot: its LCM buses, its channels, its safety rules,
and the faults a run over it can be given (SI units; periods are the controller's)."""

from dataclasses import dataclass, field

NULL_LCM_URL = "memq://null"  # Drake's LCM that is never pumped: a simulation touches no network
DEFAULT_BUS = "default"


@dataclass
class LcmBusConfig:
    """One LCM bus, as Drake's `DrakeLcmParams` has it.

    Attributes:
        lcm_url: Where its messages go: `memq://null` (nowhere; the default), `memq://` (one
            process), or `udpm://239.255.76.67:7667?ttl=0` (this machine's loopback) and the like.
        channel_suffix: Appended to every channel's name, so that several robots share one bus.
        defer_initialization: Open the bus at the first message, not at once.
    """

    lcm_url: str = NULL_LCM_URL
    channel_suffix: str = ""
    defer_initialization: bool = False


@dataclass
class WireConfig:
    """The channels and the safety rules of the planner's wire to a robot.

    Attributes:
        bus: Which of the scenario's lcm_buses carries it.
        status_channel: The robot's `robot_status` messages (before the bus's channel_suffix).
        command_channel: The planner's `robot_command` messages.
        max_status_age_periods: The planner commands SAFE_STOP when the newest status it has is
            older than this many control periods (> 1).
        command_lifetime_periods: A command's valid_until is the utime of the status it answers
            plus this many control periods, and the robot's driver applies no command answering a
            status older than that; it brakes instead (> 1).
        jump_position: A measured base position (m) or prismatic joint (m) this far from where
            the last command takes it is reported as a jump.
        jump_angle_deg: The same for the heading and revolute joints (degrees).
        first_status_timeout: How long the planner's station waits for the robot's first status
            when its simulation starts (s).
    """

    bus: str = DEFAULT_BUS
    status_channel: str = "STC_STATUS"
    command_channel: str = "STC_COMMAND"
    max_status_age_periods: float = 2.0
    command_lifetime_periods: float = 2.0
    jump_position: float = 0.05
    jump_angle_deg: float = 5.0
    first_status_timeout: float = 10.0


@dataclass
class OutageConfig:
    """A stretch of time in which a channel's messages are lost where they arrive.

    Attributes:
        time: When it begins (s).
        duration: How long it lasts (s); 0 is none.
    """

    time: float = 0.0
    duration: float = 0.0

    def covers(self, t: float) -> bool:
        """Whether a message arriving at `t` (s) is lost."""
        return self.time <= t < self.time + self.duration


@dataclass
class WireFaultsConfig:
    """What the wire loses and delays, in a run over it (`simulate --over-lcm`, `stc-drake
    robot`, `stc-drake plan`). Each acts where its messages arrive.

    Attributes:
        drop_commands: The robot loses the commands arriving in this outage (OutageConfig).
        drop_status: The planner loses the statuses arriving in this one.
        status_latency_periods: Every status reaches the planner this many control periods later
            than it would (a whole number ≥ 0): as `delay_periods`, but on the wire.
        command_latency_periods: Every command reaches the robot this many control periods
            later than it would (a whole number ≥ 0).
    """

    drop_commands: OutageConfig = field(default_factory=OutageConfig)
    drop_status: OutageConfig = field(default_factory=OutageConfig)
    status_latency_periods: int = 0
    command_latency_periods: int = 0

    @property
    def any(self) -> bool:
        """Whether any wire fault is set."""
        return self != WireFaultsConfig()
