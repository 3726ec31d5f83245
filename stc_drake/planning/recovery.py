"""The recovery: when the robot tilts off its supports, a program of its own turns it back.

A robot that pivots about edge e of its support polygon is one rigid body hinged there, its
joints held to their commanded motion. The ground then gives no moment about e, so that the
moment the motion asks of it, the stability twist u_e of the standing robot (N·m; ≤ 0 is what
the ground can give), turns the robot about the edge instead:

    I_e θ̈ = u_e(q, q̇_v, q̈_v),

I_e the whole robot's moment of inertia about the edge (kg·m², `pivot.pivot_terms`) and θ its
tilt about it (rad, > 0 tipping further). Gravity alone gives u_e = −W d_e for a centre of mass
d_e inside the edge, the restoring moment; the motion's own inertia adds to it. The planner's
u_e is affine in the command v over the period (`StcQp.command_twists`), and the recovery asks
of it the twist that turns the tilt back critically damped at ω_r (RECOVERY_FREQUENCY),

    u_e* = −I_e (ω_r² θ + 2 ω_r θ̇),

as near as the limits allow:

    minimise    (ū_e(v) − u_e*)² + ε vᵀ M_v v
    subject to  the command box (velocity, acceleration and position limits)
                ū_j(v) ≤ 0 for every other edge j (never tip the robot over another)
                the ground's and the joints' rows as the stops hold them

A greedy least ū_e drives the joints to their limits and leaves a robot that the brake, later,
tips over the same edge; the target asks for no more than the tilt needs. The recovery starts
when the measured tilt passes `tilt_deg`, and ends, the path resuming, when the tilt is under
`resume_tilt_deg` and its rate under `resume_rate_deg_s` (`controller.recovery`).
"""

import math

from stc_drake.config.planner import RecoveryConfig
from stc_drake.planning.tilt import Stance

RECOVERY_EFFORT_WEIGHT = 1e-2  # (N·m)²/J: ε, the kinetic energy's weight against the twist's miss
RECOVERY_FREQUENCY = 6.0  # rad/s: ω_r of the tilt's critically damped return


class Recovery:
    """When to recover (module docstring).

    Args:
        config: The RecoveryConfig.
        enabled: Whether the planner recovers at all (the planner without the stability
            conditions does not).
    """

    def __init__(self, config: RecoveryConfig, enabled: bool = True):
        self.enabled = bool(enabled and config.enabled)
        self.tilt = math.radians(config.tilt_deg)
        self.resume_tilt = math.radians(config.resume_tilt_deg)
        self.resume_rate = math.radians(config.resume_rate_deg_s)

    def tilted(self, stance: Stance | None) -> bool:
        """Whether the robot is off its supports: tilted past `tilt_deg`."""
        return stance is not None and stance.tilt > self.tilt

    def recovering(self, stance: Stance | None, was_recovering: bool) -> bool:
        """Whether this period recovers: tilted past `tilt_deg`, or recovering still and not yet
        back under `resume_tilt_deg` at a rate under `resume_rate_deg_s`."""
        if not self.enabled or stance is None:
            return False
        if stance.tilt > self.tilt:
            return True
        return was_recovering and not (stance.tilt < self.resume_tilt and abs(stance.rate) < self.resume_rate)

    @staticmethod
    def twist(inertia: float, tilt: float, rate: float) -> float:
        """u_e* = −I_e (ω_r² θ + 2 ω_r θ̇) (N·m) of a tilt θ (rad) and its rate θ̇ (rad/s) about an
        edge of moment of inertia I_e (kg·m²)."""
        return -inertia * (RECOVERY_FREQUENCY ** 2 * tilt + 2.0 * RECOVERY_FREQUENCY * rate)
