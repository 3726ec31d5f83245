"""Each system's docstring lists its ports, as Drake's `.. pydrake_system::` blocks do."""

import re

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import DiagramBuilder

from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import ControllerConfig, PathConfig
from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import SimulationConfig
from stc_drake.config.wire import WireConfig, WireFaultsConfig
from stc_drake.hardware.planner_side import CommandSender, StatusReader
from stc_drake.hardware.robot_side import CommandGuard, StatusSender
from stc_drake.hardware.station import make_station
from stc_drake.planning.controller import StcQpController
from stc_drake.planning.monitor import ZmpMonitor
from stc_drake.planning.path import EndEffectorPathSource
from stc_drake.planning.planner import StcPlanner
from stc_drake.simulation.contact_robot import contact_plant
from stc_drake.simulation.diagram import StcDiagram
from stc_drake.simulation.feedforward import InverseDynamicsFeedforward
from stc_drake.simulation.integrators import JointIntegrator, NonholonomicBase
from stc_drake.simulation.joint_reference import JointReference
from stc_drake.simulation.kinematic_robot import PlantPositions
from stc_drake.simulation.plant_state_adapter import PlantStateAdapter
from stc_drake.simulation.support_contacts import SupportContacts
from stc_drake.simulation.visualization import StabilityVisualizer, start_meshcat


def systems(robot):
    """One instance of every system stc-drake defines."""
    contact = Scenario(simulation=SimulationConfig(mode="contact"))
    _, _, _, contact_robot, P = contact_plant(DiagramBuilder(), contact)
    return [
        StcQpController(robot, ControllerConfig(), 10.0),
        ZmpMonitor(robot),
        EndEffectorPathSource(PathConfig()),
        JointIntegrator(np.zeros(3), 0.02),
        NonholonomicBase(robot.geometry),
        PlantPositions(robot),
        StcPlanner(robot, ControllerConfig(), path=PathConfig()),
        StcPlanner(robot, ControllerConfig(), duration=10.0),
        JointReference(np.zeros(5), 0.001, P),
        PlantStateAdapter(contact_robot),
        InverseDynamicsFeedforward(robot, P, 0.02, 0.001),
        SupportContacts(contact_robot, [None, None, None], [[], []]),
        StcDiagram(Scenario()),
        StcDiagram(contact),
        StcDiagram(load_scenario("obstacle_course:around")),
        StabilityVisualizer(start_meshcat(), robot, 0.02),
        StatusSender(robot, 0.02),
        CommandGuard(robot, 0.02, 0.00075, WireFaultsConfig()),
        StatusReader(robot, 0.02, 0.01975, WireConfig(), WireFaultsConfig()),
        CommandSender(robot, 0.02, 0.00025, WireConfig()),
        make_station(Scenario()),
        make_station(contact, hardware=True, lcm=DrakeLcm("memq://")),
    ]


def documented_ports(system):
    """(input ports, output ports) of the `.. pydrake_system::` block in the class docstring."""
    doc = type(system).__doc__ or ""
    block = re.search(r"\.\. pydrake_system::\n(.*)", doc, re.S)
    assert block, f"{type(system).__name__} has no pydrake_system block"
    lists = {"input_ports": [], "output_ports": []}
    current = None
    for line in block.group(1).splitlines():
        stripped = line.strip()
        if stripped in ("input_ports:", "output_ports:"):
            current = lists[stripped[:-1]]
        elif stripped.startswith("- ") and current is not None:
            current.append(stripped[2:].split()[0])
        elif stripped and not stripped.startswith("name:"):
            current = None
    assert lists["input_ports"] or lists["output_ports"], f"{type(system).__name__}: an empty block"
    return lists["input_ports"], lists["output_ports"]


def test_every_system_documents_its_ports(robot):
    for system in systems(robot):
        inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
        outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
        documented_inputs, documented_outputs = documented_ports(system)
        # A block may mark ports that only some instances have with "(optional)"; all must be listed.
        assert set(inputs) <= set(documented_inputs), (type(system).__name__, inputs)
        assert set(outputs) <= set(documented_outputs), (type(system).__name__, outputs)
        assert set(documented_inputs) | set(documented_outputs) <= set(inputs) | set(outputs) | optional(system)


def optional(system):
    doc = type(system).__doc__
    return set(re.findall(r"- (\w+) \(optional\)", doc))


def test_the_public_api_is_typed():
    """Every function and constructor that `stc_drake` exports has annotated parameters."""
    import enum
    import inspect

    import stc_drake
    missing = []
    for name in stc_drake.__all__:
        item = getattr(stc_drake, name)
        function = item.__init__ if inspect.isclass(item) else item
        if not inspect.isfunction(function) or (inspect.isclass(item) and issubclass(item, enum.Enum)):
            continue  # an enum's or a pybind base's constructor
        for parameter in list(inspect.signature(function).parameters.values())[1 if inspect.isclass(item) else 0:]:
            if parameter.annotation is inspect.Parameter.empty and parameter.kind is not parameter.VAR_KEYWORD:
                missing.append(f"{name}({parameter.name})")
        if not inspect.isclass(item) and inspect.signature(function).return_annotation is inspect.Signature.empty:
            missing.append(f"{name} -> ?")
    assert not missing, missing
