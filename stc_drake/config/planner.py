"""The planner's settings: the controller, its obstacle dampers, the monitor and the path
(SI units)."""

import math
from dataclasses import dataclass, field
from typing import Optional

from stc_drake.config.sensors import StateNoiseConfig

SOLVERS = ("daqp", "osqp")  # controller.solver: DAQP first (the default), or the reference path alone
# controller.planner: the named planners (`stc_drake.planning.recipe`); `module:function` names one's own.
PLANNER_NAMES = ("viable", "one_step", "static", "none")


@dataclass
class ObstacleAvoidanceConfig:
    """The velocity dampers that keep the robot clear of obstacles.

    Attributes:
        influence_distance: d_i (m): pairs nearer than this are constrained.
        safety_distance: d_s (m): the least distance kept.
        gain: ξ (m/s): the approach speed allowed at d_i; 0 takes (d_i − d_s)/T_b, the
            most the brake honours.
        max_pairs: How many of the nearest robot–obstacle pairs are constrained.
    """

    influence_distance: float = 0.6
    safety_distance: float = 0.03
    gain: float = 0.0
    max_pairs: int = 16


def damper_gain(config: ObstacleAvoidanceConfig, braking_time: float) -> float:
    """ξ (m/s): the configured gain, or (d_i − d_s)/T_b when it is 0.

    (d_i − d_s)/T_b is the most a brake of time constant `braking_time` honours.

    Args:
        config: The obstacle dampers' settings.
        braking_time: T_b (s).

    Returns:
        ξ (m/s).
    """
    return config.gain or (config.influence_distance - config.safety_distance) / braking_time


@dataclass
class TractionConfig:
    """The wheels' grip: the ground force each wheel needs stays inside a friction cone.

    Attributes:
        enabled: Impose the traction rows.
        friction: μ, the Coulomb friction the planner assumes between wheel and ground; below
            the contact plant's (0.9 by default), so that a small error in the predicted loads
            or forces does not make a wheel slip.
        load_sharing: How the loads on more than three supports are shared: "free" (the rows
            ask that some split of the support wrench meet them) or "stiff" (the split of
            equally stiff supports on a rigid ground, which holds at the floor a support the
            "free" split would let lift). Three supports have one split only.
    """

    enabled: bool = True
    friction: float = 0.6
    load_sharing: str = "free"


@dataclass
class PushImpulseConfig:
    """A push declared by its size and how long it lasts: a force of up to `force` (N), in any
    direction, at the end effector for up to `duration` (s); 0 and 0 declare none.

    Attributes:
        force: Its largest force (N).
        duration: Its longest duration (s).
    """

    force: float = 0.0
    duration: float = 0.0

    @property
    def declared(self) -> bool:
        """Whether a push is declared."""
        return self.force > 0 and self.duration > 0


@dataclass
class UncertaintyConfig:
    """The model errors the planner's rows hold for: every robot within these bounds.

    Attributes:
        payload_mass: The mass at the end effector may be off by this either way (kg).
        centre_of_mass: The centre of mass may be off by this along the trunk's x and y (m).
        mass_scale: Every mass and inertia may be off by this fraction either way.
        push_force: A horizontal force of up to this (N), in any direction, may push the end
            effector at any time without the planner being told, for as long as it likes.
        push: A push of a force for a time (PushImpulseConfig): the robot keeps the room over
            each edge that the energy such a push gives it cannot take it over.
        joint_angle_deg: The state the planner reads (its estimate) may have each revolute
            joint's angle off the true one by up to this (degrees).
        joint_position: And each prismatic joint's position by up to this (m).
    """

    payload_mass: float = 0.0
    centre_of_mass: float = 0.0
    mass_scale: float = 0.0
    push_force: float = 0.0
    push: PushImpulseConfig = field(default_factory=PushImpulseConfig)
    joint_angle_deg: float = 0.0
    joint_position: float = 0.0


@dataclass
class DriftConfig:
    """How far the true robot may move off its command in one control period, as a standard
    deviation: its tracking error, slip and model error (SI units but for degrees).

    The defaults are twice what the reference robot departs by on contact physics at the
    paper's period (1e-5 m and 0.0015° per period, simulation 2).

    Attributes:
        position: Of the base's x and y and of a prismatic joint's position (m per period).
        angle_deg: Of the base's heading and of a revolute joint's angle (degrees per period).
        velocity: Of a measured rate from the rate commanded (rad/s, m/s).
    """

    position: float = 2e-5
    angle_deg: float = 0.003
    velocity: float = 0.05


@dataclass
class EstimatorConfig:
    """The estimate of the state the controller plans from (`stc_drake.planning.estimator`): the
    motion commanded, corrected by the measurement.

    Attributes:
        enabled: Estimate the state; false plans from the measurement as it is.
        measurement_noise: The measurement's noise (StateNoiseConfig), from which the filter's
            gains follow; None takes a scenario's simulation.faults.state_noise (none outside a
            scenario). Without noise the estimate is the measurement.
        delay_periods: How many control periods late the measurement is; None takes a scenario's
            simulation.faults.delay_periods (0 outside a scenario).
        drift: How far the robot may move off its command in a period (DriftConfig).
    """

    enabled: bool = True
    measurement_noise: Optional[StateNoiseConfig] = None
    delay_periods: Optional[int] = None
    drift: DriftConfig = field(default_factory=DriftConfig)


@dataclass
class RecoveryConfig:
    """What the controller does when the trunk's measured tilt says that the robot is not standing
    on all its supports (`stc_drake.planning.recovery`).

    Attributes:
        enabled: Recover: a program of its own drives the tilt back to zero, then the path
            resumes. False (the default: on the pushed soak it saved no run, docs/pushes.md) goes
            on planning as if standing, the status saying TILTED. The planner without the
            stability conditions never recovers.
        tilt_deg: The tilt that starts a recovery (degrees).
        resume_tilt_deg: The tilt under which the path resumes (degrees) ...
        resume_rate_deg_s: ... with the tilt's rate under this (degrees/s).
    """

    enabled: bool = False
    tilt_deg: float = 1.0
    resume_tilt_deg: float = 0.25
    resume_rate_deg_s: float = 2.0


@dataclass
class ControllerConfig:
    """Parameters of the STC-QP controller (SI units).

    Attributes:
        planner: Which planner: "viable" (the default), "one_step" (the paper's STC at the
            period's end alone), "static" (the centre of mass inside), "none" (no stability
            rows, λ0 = 0), or "module:function" for one's own, a function with
            `add_stc_planner`'s signature and its planner's ports (`stc_drake.planning.recipe`).
        period: Control period Δt (s).
        stability_weight: λ0 of λ(t) = λ0 sin(πt/T), the weight of 9 × the variance
            of the twists against the kinetic energy.
        smoothness_weight: w ≥ 0 of the command's change in the cost: w M̄ Σ_i ((v_i − v_prev,i)
            s_max/s_i)², M̄ the mean of M_v's diagonal and s_i each entry's acceleration step
            (each change as a share of its limit). It keeps a noisy state from flipping light
            joints between their acceleration limits. None takes 0.03 where the state is measured
            with noise (`estimator.measurement_noise`) and 0, the paper's cost, elsewhere.
        enforce_stc: Impose the stability conditions (the ZMP inside, a safe stop in reach).
        acceleration_scale: α_i in (0, 1] per entry of q̇_v (eq. 11), the wheels first;
            empty means 1 for all.
        position_gain: k_p (1/s) on the end-effector position error; 0 gives the
            paper's open-loop form.
        zmp_margin: δ (m), how far inside every edge the ZMP keeps.
        static_margin: s (m) ≥ δ, how far inside every edge the centre of mass keeps at rest.
        braking_time: T_b (s) of the brake that certifies each command; 0 takes the
            longest any joint needs to stop from its velocity limit, so that the brake
            never limits a speed the joints allow.
        obstacles: The velocity dampers that keep the robot clear of obstacles
            (ObstacleAvoidanceConfig; they act when a geometry query is given).
        traction: The wheels' friction cones (TractionConfig).
        min_support_force: N_min (N): every support keeps at least this normal load over the
            period and along the brake; 0 drops the floor.
        enforce_torque_limits: Keep every joint's torque within its effort limit (N·m, N for a
            prismatic joint): the model's actuator limit or robot.effort_limits.
        torque_reserve: The fraction of every effort limit the plan leaves to the feedback that
            tracks it (the actuators' PD): the plan keeps within (1 − reserve) of each limit.
        uncertainty: The model errors the stability, ground and torque rows hold for
            (UncertaintyConfig; 0, the nominal model, by default).
        estimator: The estimate of the state the controller plans from (EstimatorConfig).
        recovery: What it does when the robot tilts off a support (RecoveryConfig).
        solver: Which solver takes a period's QPs first: "daqp" (a dense active-set solver,
            exact on these small QPs; OSQP and Clarabel where it fails) or "osqp" (the
            reference path: OSQP, then Clarabel, through Drake).
    """

    planner: str = "viable"
    period: float = 0.02
    stability_weight: float = 0.05
    smoothness_weight: Optional[float] = None
    enforce_stc: bool = True
    acceleration_scale: list[float] = field(default_factory=list)
    position_gain: float = 5.0
    zmp_margin: float = 0.002
    static_margin: float = 0.01
    braking_time: float = 0.0
    obstacles: ObstacleAvoidanceConfig = field(default_factory=ObstacleAvoidanceConfig)
    traction: TractionConfig = field(default_factory=TractionConfig)
    min_support_force: float = 2.0
    enforce_torque_limits: bool = True
    torque_reserve: float = 0.2
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    solver: str = "daqp"


@dataclass
class MonitorConfig:
    """Settings of the ZMP monitor.

    Attributes:
        replan_margin: The stability margin (m) below which re-planning is requested.
    """

    replan_margin: float = 0.01


PAPER_DURATION = 10.0  # s
PAPER_DISPLACEMENT = 6.0 * PAPER_DURATION / (25.0 * math.pi)  # m, along world x
PAPER_LIFT = PAPER_DURATION / (20.0 * math.pi)  # m


@dataclass
class PathConfig:
    """Duration T (s), world displacement d (m) and lift h (m) of the path, or its waypoints.

    Attributes:
        duration: T (s).
        displacement: d (m), world frame.
        lift: h (m).
        waypoints: [t, dx, dy, dz] rows (s, m, world frame): where the end effector should be,
            as an offset from its start, at each time t in (0, T], increasing. A cubic through
            the start at 0 and each in turn, at rest at both ends (`planning.path`), replaces
            the cosine move; displacement and lift are then not used. Empty: the cosine move.
    """

    duration: float = PAPER_DURATION
    displacement: list[float] = field(default_factory=lambda: [PAPER_DISPLACEMENT, 0.0, 0.0])
    lift: float = PAPER_LIFT
    waypoints: list[list[float]] = field(default_factory=list)
