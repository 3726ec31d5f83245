"""How far the ground's normal forces on contact physics stray from the planner's prediction.

The support-force floor `controller.min_support_force` must cover this error: a support the
planner keeps at N_min then carries at least N_min − error on the plant. For each scenario
(the reference robot: three supports, whose loads the support wrench fixes), the run goes on
contact physics; at every sample after the first period, the loads the planner's model
predicts for the measured configuration, the command and its acceleration are compared with
the plant's normal forces.

    python examples/support_force_floor.py [SCENARIO ...]

prints, per scenario, the largest and the 99th-percentile error (N) and the smallest load.
"""

import sys

import numpy as np

from stc_drake import GroundContacts, build_diagram, load_scenario, simulate

DEFAULT_SCENARIOS = ["paper_sim1", "paper_sim2", "push_force", "carry_payload",
                     "paper_sim2 path.duration=2.0"]


def load_errors(scenario_text: str) -> tuple[np.ndarray, np.ndarray]:
    """(|predicted − measured| per sample and support (N), measured loads (N)) of one contact run.

    Args:
        scenario_text: A bundled scenario's name, optionally followed by KEY=VALUE overrides.

    Returns:
        The two arrays, samples × supports, over the samples after the first control period.
    """
    name, *overrides = scenario_text.split()
    scenario = load_scenario(name, overrides=overrides + ["simulation.mode=contact"])
    diagram = build_diagram(scenario)
    result = simulate(scenario, diagram)
    robot, force = diagram.robot, diagram.resolved.external_force  # the planner's model, the hand's steady force
    contacts = GroundContacts.of(robot.polygon, robot.geometry)
    context = robot.plant.CreateDefaultContext()
    n = robot.polygon.vertex_count
    predicted = []
    for q, command, acceleration in zip(result.configuration, result.velocity_command, result.acceleration):
        f, tau = robot.support_wrench(context, q, command, acceleration, external_force=force)
        predicted.append(contacts.loads(np.concatenate([f, tau]))[:n])
    after_start = result.t > scenario.controller.period
    measured = result.normal_forces[after_start]
    return np.abs(np.array(predicted)[after_start] - measured), measured


def main(names):
    print(f"{'scenario':<32}{'largest (N)':>12}{'99 % (N)':>10}{'least load (N)':>16}")
    for name in names:
        errors, measured = load_errors(name)
        print(f"{name:<32}{np.max(errors):>12.2f}{np.percentile(errors, 99):>10.2f}{np.min(measured):>16.2f}")


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT_SCENARIOS)
