"""Where a control period's time goes: each stage of the controller's update timed in place.

    python tests/regression/period_stages.py paper_sim2 tiago_reach

Each scenario is simulated once, logged every control period, and every period is replayed
through the controller (`stc_drake.tools.bench_replays.controller_update_times`) five times,
with a wrapper round each stage's call adding up its time. Printed: each stage's mean µs per
period, the least of the five replays. The wrappers add about 2 µs a call, so that the stages
sum to more than the bench's median (`docs/performance.md`, "Where a period's time goes").
"""

import argparse
import collections
import functools
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from stc_drake.config.loading import load_scenario
from stc_drake.planning.dense_qp import DaqpModel
from stc_drake.planning.joint_box import JointBox
from stc_drake.planning.linearisation import Linearisation
from stc_drake.planning.linearising import Linearising
from stc_drake.planning.qp import Qp
from stc_drake.planning.rows.ground import GroundForceRows
from stc_drake.planning.rows.joint_torques import JointTorqueRows
from stc_drake.planning.rows.rest import RestRows
from stc_drake.planning.rows.zmp import ZmpRows
from stc_drake.planning.solvers import SolverCascade
from stc_drake.planning.stc_qp import StcQp
from stc_drake.planning.workspace import Workspace
from stc_drake.simulation.diagram import build_diagram
from stc_drake.simulation.run import collect_result
from stc_drake.tools.bench_replays import controller_update_times

STAGES = (  # (class, method, label), in the order a period calls them
    (StcQp, "solve", "StcQp.solve: all but the systems framework's part"),
    (Linearising, "plant_inputs", "the linearisation's inputs (plant_inputs)"),
    (Linearising, "plant_terms", "its Drake calls (plant_terms)"),
    (Linearising, "assemble", "its assembly at the period's points (assemble)"),
    (GroundForceRows, "blocks", "ground rows"),
    (ZmpRows, "blocks", "ZMP rows"),
    (JointTorqueRows, "blocks", "joint-torque rows"),
    (RestRows, "blocks", "rest rows"),
    (Workspace, "program", "the programs written in place (Workspace.program)"),
    (SolverCascade, "solve", "the cascade (DAQP, its checks, certification)"),
    (DaqpModel, "daqp_solve", "  of which DAQP itself"),
    (Qp, "binding", "binding families"),
    (StcQp, "nominal_cost", "cost"),
    (JointBox, "command_box", "command box"),
)
REPLAYS = 5
WHOLE = "the whole update (the controller's discrete update)"


def timed(spent, label, function):
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            spent[label] += time.perf_counter() - start
    return wrapper


def stage_costs(name):
    """{label: mean µs per period, least of REPLAYS} of scenario `name`: the whole update, each
    stage, and the linearisation's load points."""
    scenario = load_scenario(name)
    scenario.log_period = scenario.controller.period
    diagram = build_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(scenario.end_time)
    result = collect_result(diagram, simulator.get_context())
    spent = collections.defaultdict(float)
    originals = [(cls, method, getattr(cls, method)) for cls, method, _ in STAGES]
    points = Linearisation.points
    try:
        for cls, method, label in STAGES:
            setattr(cls, method, timed(spent, label, getattr(cls, method)))
        timed_points = functools.cached_property(timed(spent, "load points", points.func))
        timed_points.__set_name__(Linearisation, "points")
        Linearisation.points = timed_points
        periods, least = result.t.size - 1, {}
        for _ in range(REPLAYS):
            spent.clear()
            spent[WHOLE] = 1e-6 * float(np.sum(controller_update_times(diagram, result)))
            for label, seconds in spent.items():
                least[label] = min(least.get(label, np.inf), 1e6 * seconds / periods)
    finally:
        for cls, method, original in originals:
            setattr(cls, method, original)
        Linearisation.points = points
    return least


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="+")
    args = parser.parse_args(argv)
    costs = {name: stage_costs(name) for name in args.scenarios}
    labels = [WHOLE] + [label for _, _, label in STAGES] + ["load points"]
    print(f"{'µs per period, least of ' + str(REPLAYS) + ' replays':56s}" + "".join(f"{n:>16s}" for n in costs))
    for label in labels:
        print(f"{label:56s}" + "".join(f"{costs[n].get(label, 0.0):16.1f}" for n in costs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
