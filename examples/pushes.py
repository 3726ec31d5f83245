"""Pushes: the room a declared impulse keeps against the exact pivot, and the recovery on a pushed run.

    python examples/pushes.py                     # the figures of docs/pushes.md
    python examples/pushes.py --headings 45       # one pushed heading
    python examples/pushes.py --off-paper         # the 45° push off the paper's settings

The room (`stc_drake.planning.pivot.push_room`) is printed beside the exact pivot's threshold
(`exact_room`) for an 18 kg robot, its centre of mass 0.32 m up, 3.5 kg·m² about the edge and
the hand 0.7 m from it. The recovery rows are simulation 2 from the arm at (60°, 20°, −60°) on
contact physics, pushed at the hand by 20 N for 0.3 s at 3 s towards each heading, with the
recovery off and on.
"""

import argparse
import math

from stc_drake import load_scenario, simulate
from stc_drake.planning.pivot import exact_room, push_room

GRAVITY = 9.81  # m/s²
ROBOT = {"weight": 18.0 * GRAVITY, "height": 0.32, "inertia": 3.5, "lever": 0.7}  # N, m, kg·m², m
PUSHES = ((20.0, 0.3), (15.0, 0.2))  # (N, s)
HEADINGS = (45.0, 270.0, 315.0)  # degrees, world frame
ARM_DEG = [60.0, 20.0, -60.0]
OFF_PAPER = {  # label: scenario overrides
    "control period 10 ms": ["controller.period=0.01"],
    "control period 5 ms": ["controller.period=0.005"],
    "IMU noise 0.1°, 1°/s": ['simulation.faults.imu_noise={"tilt_deg": 0.1, "rate_deg_s": 1.0}'],
    "state noise 1 mm / 0.5°, 1 period late": [
        'simulation.faults.state_noise={"position": 0.001, "heading_deg": 0.5, "joint_angle_deg": 0.5}',
        "simulation.faults.delay_periods=1"],
    "every mass 10 % heavier": ["simulation.faults.mass_scale=1.1"],
}


def rooms(pushes=PUSHES):
    """[(force (N), duration (s), room (m), exact threshold (m))] of the ROBOT."""
    weight, height, inertia, lever = ROBOT["weight"], ROBOT["height"], ROBOT["inertia"], ROBOT["lever"]
    return [(force, duration, float(push_room(force, duration, [lever], [inertia], weight, height)[0]),
             exact_room(force, duration, lever, inertia, weight, height)) for force, duration in pushes]


def pushed_run(heading_deg: float, recovery: bool, overrides=()):
    """Simulation 2 from ARM_DEG on contact physics, pushed by 20 N for 0.3 s at 3 s towards
    `heading_deg` (degrees), the recovery on or off, with further scenario `overrides`: its
    SimulationResult."""
    heading = math.radians(heading_deg)
    push = [20.0 * math.cos(heading), 20.0 * math.sin(heading), 0.0]
    return simulate(load_scenario("paper_sim2", overrides=[
        'simulation.mode="contact"', f"initial_arm_deg={ARM_DEG}", f"simulation.faults.push.force={push}",
        "simulation.faults.push.duration=0.3", "simulation.faults.push.time=3.0", "simulation.hold=1.0",
        f"controller.recovery.enabled={str(recovery).lower()}", *overrides]))


def off_paper(heading_deg: float = 45.0):
    """Prints, for each OFF_PAPER setting, the pushed run with the recovery off and on: the largest
    tilt, whether it is done, the stops, the saturated samples, the largest wheel slip and how
    often the wheels' acceleration turns round; returns {label: (result off, result on)}."""
    runs = {label: (pushed_run(heading_deg, False, overrides), pushed_run(heading_deg, True, overrides))
            for label, overrides in OFF_PAPER.items()}
    print(f"\npushed towards {heading_deg:g}°, recovery off → on")
    for label, results in runs.items():
        off, on = (result.summary() for result in results)
        stops = [summary["safe_stop_periods"] + summary["least_tipping_stop_periods"] for summary in (off, on)]
        print(f"{label}: largest tilt {off['max_tilt_deg']:.2f}° → {on['max_tilt_deg']:.2f}°, done "
              f"{off['done']} → {on['done']}, stop periods {stops[0]} → {stops[1]}, saturated samples "
              f"{off['saturated_samples']} → {on['saturated_samples']}, wheel slip {1e3 * off['max_wheel_slip']:.1f} → "
              f"{1e3 * on['max_wheel_slip']:.1f} mm/s, wheel acceleration turns {off['wheel_sign_changes_per_s']:.1f}"
              f" → {on['wheel_sign_changes_per_s']:.1f}/s")
    return runs


def main(headings=HEADINGS, pushes=PUSHES):
    """Prints both tables; returns (the rooms, {heading: (result off, result on)})."""
    found = rooms(pushes)
    print("push              room (mm)  exact threshold (mm)")
    for force, duration, room, exact in found:
        print(f"{force:4.0f} N for {duration:.1f} s  {1e3 * room:9.1f}  {1e3 * exact:20.1f}")
    runs = {heading: (pushed_run(heading, False), pushed_run(heading, True)) for heading in headings}
    print("\nheading  largest tilt, off (TILTED periods)  largest tilt, on  recovering for  both done")
    for heading, (off, on) in runs.items():
        summary_off, summary_on = off.summary(), on.summary()
        recovering = sum(length for _, length in on.recoveries())
        print(f"{heading:5.0f}°  {summary_off['max_tilt_deg']:9.2f}° ({summary_off['tilted_periods']:3d})"
              f"{summary_on['max_tilt_deg']:30.2f}°  {recovering:12.2f} s  "
              f"{'yes' if summary_off['done'] and summary_on['done'] else 'no'}")
    return found, runs


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--headings", type=float, nargs="+", default=list(HEADINGS),
                        help="push headings (degrees, world frame)")
    parser.add_argument("--off-paper", action="store_true", help="also the 45° push off the paper's settings")
    args = parser.parse_args()
    main(tuple(args.headings))
    if args.off_paper:
        off_paper()
