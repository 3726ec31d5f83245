"""What the estimate and a declared state error cost a period, on the reference robot and TIAGo.

    python tests/regression/estimator_costs.py

prints the CPU time (µs, least of five rounds) of one StateEstimator output after a new
command, with and without a delay, and of one StcQp.solve without and with a declared state
error (`controller.uncertainty.joint_angle_deg`), which linearises the robot twice more per arm
joint.
"""

import dataclasses
import time
import warnings

import numpy as np

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import EstimatorConfig, UncertaintyConfig
from stc_drake.config.sensors import StateNoiseConfig
from stc_drake.planning.estimator import EstimatorSettings, StateEstimator
from stc_drake.planning.stc_qp import StcQp
from stc_drake.robots.model_files import load_robot

ROUNDS, CALLS = 5, 200
NOISE = StateNoiseConfig(position=1e-3, heading_deg=0.5, joint_angle_deg=0.5, joint_position=1e-3)


def least(call) -> float:
    """The least of ROUNDS rounds' CPU time per call (µs)."""
    rounds = []
    for _ in range(ROUNDS):
        start = time.process_time()
        for k in range(CALLS):
            call(k)
        rounds.append((time.process_time() - start) / CALLS)
    return 1e6 * min(rounds)


def estimate_cost(robot, q, delay):
    settings = EstimatorSettings.of(robot, EstimatorConfig(measurement_noise=NOISE, delay_periods=delay))
    estimator = StateEstimator(robot, settings, 0.02, q)
    context = estimator.CreateDefaultContext()
    estimator.get_measured_configuration_input_port().FixValue(context, q)
    estimator.get_measured_velocity_input_port().FixValue(context, np.zeros(robot.reduced_velocity_count))
    command = estimator.get_velocity_command_input_port()
    output = estimator.get_configuration_output_port()

    def call(k):
        command.FixValue(context, np.full(robot.reduced_velocity_count, 1e-3 * k))  # a new command: recomputed
        output.Eval(context)
    return least(call)


def solve_cost(robot, scenario, q, declared):
    qp = StcQp(robot, dataclasses.replace(scenario.controller, uncertainty=declared), 10.0)
    rest = np.zeros(robot.reduced_velocity_count)
    end_effector = qp.linearisation(q, rest).end_effector
    return least(lambda k: qp.solve(1.0, q, rest, end_effector, np.zeros(3)))


def main():
    warnings.simplefilter("ignore")
    for name in ("paper_sim2", "tiago_reach"):
        scenario = load_scenario(name)
        robot = load_robot(scenario)
        q = scenario.initial_configuration(robot)
        nominal = solve_cost(robot, scenario, q, UncertaintyConfig())
        declared = solve_cost(robot, scenario, q, UncertaintyConfig(joint_angle_deg=0.1, joint_position=1e-3))
        print(f"{name}: an estimate {estimate_cost(robot, q, 0):.0f} µs, a period late "
              f"{estimate_cost(robot, q, 1):.0f} µs; StcQp.solve {nominal:.0f} µs, with a state error "
              f"declared {declared:.0f} µs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
