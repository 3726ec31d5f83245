"""The logged signals of a run, in one table.

Each is named as the port it is logged from. The diagram exports and logs exactly
these under those names, `SimulationResult` holds them under the same names (the npz
keys too), and `collect_result` reads them back by this
table: a scalar signal becomes one value per sample, a status an integer.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Signal:
    """A logged signal: its `name`, what it means with its unit and frame, and its form
    in a result (`vector`, `scalar` or `status`)."""

    name: str
    meaning: str
    form: str = "vector"
    contact_only: bool = False


SIGNALS = (
    Signal("configuration", "configuration (x_t, y_t, θ_t, q_m…) (m, rad); in contact mode, of the measured robot"),
    Signal("velocity_command", "the controller's command (ω_L, ω_R, q̇_m…) (rad/s)"),
    Signal("acceleration", "the controller's acceleration: its command's change over the period (rad/s²)"),
    Signal("stability_twists", "the monitor's stability twists (N·m, ≤ 0 inside the polygon)"),
    Signal("predicted_stability_twists", "the controller's predicted stability twists ū (N·m)"),
    Signal("zmp", "the monitor's zero-moment point (x, y), trunk frame (m)"),
    Signal("margin", "the ZMP's distance inside the nearest edge (m, positive inside)", "scalar"),
    Signal("replan", "1 when the monitor asks for re-planning, else 0", "scalar"),
    Signal("status", "the ControllerStatus of the controller's last period", "status"),
    Signal("end_effector_desired_position", "the desired end-effector position, world frame (m)"),
    Signal("wheel_angles", "the wheel joints' angles, left then right (rad)"),
    Signal("normal_forces", "the ground's normal force on each support polygon vertex (N)", contact_only=True),
    Signal("centre_of_pressure", "the ground contact forces' centre of pressure (x, y), trunk frame (m)",
           contact_only=True),
    Signal("tilt", "the trunk's z axis from the vertical (rad)", "scalar", contact_only=True),
    Signal("wheel_slip", "the speed at which each wheel's contact slides over the ground, left then right (m/s)",
           contact_only=True),
    Signal("joint_torques", "the actuators' torques, in the order of q̇_v (N·m, N for a prismatic joint)",
           contact_only=True),
    Signal("measured_tilt", "the trunk's tilt from the vertical as its IMU measures it, the monitor's (rad)",
           "scalar", contact_only=True),
    Signal("support_heights", "each support's height above the lowest by the measured tilt, the monitor's (m)",
           contact_only=True),
    Signal("true_state_margin", "the ZMP's margin at the robot's true state (m, positive inside; `margin` is "
           "the monitor's on the state the planner reads)", "scalar", contact_only=True),
)
# Logged for collect_result only: the contact plant's state, which places the end effector.
PLANT_STATE = "plant_state"


def signals(contact):
    """The signals a kinematic (contact False) or contact-mode run logs."""
    return [signal for signal in SIGNALS if contact or not signal.contact_only]


def as_result_field(signal, samples):
    """The logged samples (samples × size) of `signal` in the form SimulationResult holds."""
    if signal.form == "scalar":
        return samples[:, 0]
    if signal.form == "status":
        return samples[:, 0].astype(int)
    return samples
