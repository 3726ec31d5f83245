"""What the planner adds to a contact run's wall time: against the contact plant with its joints
held, and against the contact robot replaying the run's motion without a planner."""

import time
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator

from stc_drake.robots.model_files import load_robot
from stc_drake.simulation.contact_robot import held_robot, replayed_robot, settle
from stc_drake.simulation.diagram import build_diagram
from stc_drake.tools.bench_replays import simulation_times


def held_plant_times(scenario, runs):
    """Wall time (s) of each of `runs` simulations, as long as the scenario's, of its contact
    plant alone: the robot settled at its initial pose (where the contact run starts) with
    every joint held by its PD, no planner."""
    model = load_robot(scenario)
    settled = settle(scenario, model)
    walls = []
    for _ in range(runs):
        diagram, context, robot = held_robot(scenario, model)
        robot.plant.SetPositions(robot.plant.GetMyMutableContextFromRoot(context), settled.positions)
        start = time.perf_counter()
        Simulator(diagram, context).AdvanceTo(scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


def replayed_robot_times(scenario, result, runs):
    """Wall time (s) of each of `runs` simulations of the contact robot of `scenario` driven
    by the planner's outputs of its contact run `result` (logged every control period), no
    planner: the same motion, at the cost of the robot alone (`replayed_robot`)."""
    model = load_robot(scenario)
    walls = []
    for _ in range(runs):
        diagram, context, _ = replayed_robot(scenario, model, result.t, result.velocity_command, result.acceleration)
        start = time.perf_counter()
        Simulator(diagram, context).AdvanceTo(scenario.end_time)
        walls.append(time.perf_counter() - start)
    return np.array(walls)


def contact_figures(scenario, runs):
    """Wall time and real-time factor of the scenario run in contact mode, and what the planner
    adds to the wall time of the same contact plant with its joints held, and to that of the
    contact robot replaying the run's motion without a planner, as a dict."""
    contact = replace(scenario, simulation=replace(scenario.simulation, mode="contact"),
                      log_period=scenario.controller.period)
    diagram = build_diagram(contact)
    walls, result = simulation_times(diagram, runs)
    held = held_plant_times(contact, runs)
    replayed = replayed_robot_times(contact, result, runs)
    wall = float(np.median(walls))
    return {"time_step_s": contact.simulation.time_step, "simulated_s": contact.end_time,
            "wall_s": wall, "real_time_factor": float(contact.end_time / wall),
            "held_wall_s": float(np.median(held)),
            "planner_share": float(wall / np.median(held) - 1.0),
            "replayed_wall_s": float(np.median(replayed)),
            "planner_share_of_motion": float(wall / np.median(replayed) - 1.0),
            "tipped": bool(result.tipped)}
