"""Contact mode: the planner driving a dynamic plant that stands on, and can fall to, the ground."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from stc_drake import add_stc_planner, build_diagram, load_robot
from stc_drake.config.loading import load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.config.simulation import SimulationConfig
from stc_drake.errors import ScenarioError
from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.robots.synthetic import reference_model, write_model
from stc_drake.simulation.contact import LOADED_FORCE
from stc_drake.simulation.contact_robot import add_contact_robot, contact_plant, replayed_robot
from stc_drake.simulation.plant_state_adapter import PlantStateAdapter
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.run import SimulationResult, collect_result, simulate
from stc_drake.tools.cli import TIPPED_EXIT_CODE, main

pytestmark = pytest.mark.slow

GRAVITY = 9.81  # m/s², Drake's default
ROBOT_MASS = 10.23 + 2 * 0.2 + 2.321 + 2.15 + 2.923  # kg, docs/reference_robot.md
# Point contact of stiffness 5e5 N/m sinks the trunk by ~0.2 mm under the robot's weight;
# the centre of pressure and the ZMP are compared on planes that far apart.
SINKING = 3e-4  # m


def contact(scenario):
    scenario.simulation = SimulationConfig(mode="contact")
    return scenario


@pytest.fixture
def contact_run(paper_run):
    """The paper run `name` on contact physics (run once per session)."""
    return lambda name: paper_run(name, contact=True)


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_with_stc_the_robot_stays_on_all_three_supports(contact_run, name):
    result = contact_run(name)
    assert result.t[-1] == pytest.approx(11.0)  # T and the 1 s hold
    assert np.min(result.normal_forces) > 10.0
    assert np.max(result.tilt) < math.radians(0.5)
    assert np.max(result.tracking_error()) < 0.002
    assert result.tipped is False
    summary = result.summary()
    assert summary["lift_off_time"] is None and summary["tipped"] is False


@pytest.mark.parametrize("setting, value", [
    ("period", 0.05), ("period", 0.005), ("time_step", 0.002), ("friction", 0.3), ("feedforward", False)])
def test_simulation_2_stays_up_off_the_paper_settings(paper_scenario, setting, value):
    """Other control periods and plant steps, less friction, no feed-forward: still upright."""
    scenario = contact(paper_scenario("paper_sim2"))
    setattr(scenario.controller if setting == "period" else scenario.simulation, setting, value)
    result = simulate(scenario)
    assert np.min(result.normal_forces) > 10.0
    assert np.max(result.tilt) < math.radians(0.5)
    assert result.tipped is False
    # Without feed-forward the arm's PD holds gravity with a position error: 2.5 mm at the hand.
    assert np.max(result.tracking_error()) < (0.003 if setting == "feedforward" else 0.002)
    assert result.centre_of_pressure_error() < 0.001


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_an_infeasible_path_on_contact_physics_relaxes_the_task_and_stays_up(name):
    """The paper path in 2 s instead of 10 is beyond the joints: the task gives way, the robot
    stays level. (Simulation 2's lightly loaded left wheel slips as it brakes hard, and its
    contact force then alternates between 0 and about 60 N from one plant step to the next
    while the trunk stays still; see the README.)"""
    scenario = load_scenario(name, overrides=["path.duration=2.0", "simulation.mode=contact"])
    result = simulate(scenario)
    assert result.periods_by_status[ControllerStatus.TASK_RELAXED] > 100
    assert not result.tipped and np.max(result.tilt) < math.radians(0.5)
    assert np.min(result.margin) > scenario.controller.zmp_margin


@pytest.mark.parametrize("name", ["paper_sim1_no_stc", "paper_sim2_no_stc"])
def test_without_stc_the_robot_falls_over(contact_run, name):
    result = contact_run(name)
    assert result.tipped is True
    # Fallen: simulation 1's robot ends on its left wheel and its arm, 40° over;
    # simulation 2's on its back, 140° over.
    assert result.tilt[-1] > math.radians(30.0)
    assert np.min(result.normal_forces[-1]) < LOADED_FORCE
    # The fall starts where the ZMP leaves the polygon in the kinematic run (6.8 s, 7.4 s).
    assert 5.0 < result.lift_off_time() < result.t[-1] - 1.0


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2", "paper_sim1_no_stc"])
def test_centre_of_pressure_is_the_monitors_zmp_while_all_supports_are_loaded(contact_run, name):
    result = contact_run(name)
    assert np.count_nonzero(result.all_supports_loaded()) > 300
    assert result.centre_of_pressure_error() < 0.001


@pytest.mark.parametrize("name", ["paper_sim1", "paper_sim2"])
def test_robot_at_rest_stands_on_its_weight_under_its_centre_of_mass(contact_run, paper_scenario, name):
    """After the hold the ground carries m g, its centre of pressure under the centre of mass
    computed by hand from the measured configuration; the run started at the initial one."""
    scenario = paper_scenario(name)
    result = contact_run(name)
    robot = load_robot(scenario)
    context = robot.plant.CreateDefaultContext()
    q_end = result.configuration[-1]
    robot.plant.SetPositions(context, robot.plant_positions(q_end))
    assert np.max(np.abs(result.velocity_command[-1])) < 1e-4  # rad/s: braked to rest
    assert np.sum(result.normal_forces[-1]) == pytest.approx(ROBOT_MASS * GRAVITY, rel=1e-5)
    centre_of_mass = robot.centre_of_mass_in_trunk(context, q_end)[:2]
    np.testing.assert_allclose(result.centre_of_pressure[-1], centre_of_mass, atol=SINKING / 10)
    np.testing.assert_allclose(result.configuration[0], scenario.initial_configuration(), atol=SINKING)


@pytest.fixture(scope="module")
def adapter():
    builder = DiagramBuilder()
    _, _, _, robot, _ = contact_plant(builder, contact(Scenario()))
    return PlantStateAdapter(robot, initial_heading=0.3), robot


def test_plant_state_adapter_round_trips_the_configuration(adapter):
    adapter, robot = adapter
    geometry = robot.geometry
    rng = np.random.default_rng(7)
    context = adapter.CreateDefaultContext()
    for heading in [-7.0, -math.pi - 0.1, -1.0, 0.0, 2.0, math.pi + 0.2, 9.5, 40.0]:
        q = np.concatenate([rng.uniform(-5, 5, 2), [heading], rng.uniform(-1.5, 1.5, robot.arm_joint_count)])
        left = rng.uniform(-100, 100)
        # Wheel angles that turned the robot from 0.3 rad to the heading, give or take a slip.
        right = left + (heading - 0.3) * 2 * geometry.half_track / geometry.wheel_radius + rng.uniform(-10, 10)
        qdot_v = rng.uniform(-2, 2, robot.reduced_velocity_count)
        state = np.concatenate([robot.plant_positions(q, (left, right)), robot.velocity_map(q) @ qdot_v])
        adapter.get_plant_state_input_port().FixValue(context, state)
        np.testing.assert_allclose(adapter.get_configuration_output_port().Eval(context), q, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(adapter.get_velocity_output_port().Eval(context), qdot_v)
        np.testing.assert_array_equal(adapter.get_wheel_angles_output_port().Eval(context), [left, right])


def test_compose_the_planner_with_your_own_path_and_the_contact_plant():
    """A user's diagram: add_stc_planner, a TrajectorySource for the path, the contact robot."""
    scenario = contact(Scenario())
    duration, q0 = 3.0, scenario.initial_configuration()
    robot = load_robot(scenario)
    start = robot.end_effector_position_at(q0)
    goal = start + [0.15, -0.05, 0.0]
    path = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, duration], np.column_stack([start, goal]), np.zeros(3), np.zeros(3))

    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(path, output_derivative_order=1))
    split = builder.AddSystem(Demultiplexer([3, 3]))
    planner = add_stc_planner(builder, robot, scenario.controller, duration=duration)
    ports, plant, _ = add_contact_robot(builder, scenario=scenario, model=robot,
                                        command=planner.get_velocity_command_output_port(),
                                        acceleration=planner.get_acceleration_output_port())
    builder.Connect(source.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), planner.get_end_effector_desired_position_input_port())
    builder.Connect(split.get_output_port(1), planner.get_end_effector_desired_velocity_input_port())
    builder.Connect(ports.configuration, planner.get_configuration_input_port())
    builder.Connect(ports.velocity, planner.get_velocity_input_port())
    forces = LogVectorOutput(ports.signals["normal_forces"], builder, 0.02)
    margin = LogVectorOutput(planner.get_margin_output_port(), builder, 0.02)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration + 0.5)

    root = simulator.get_context()
    context = robot.plant.CreateDefaultContext()
    robot.plant.SetPositions(context, plant.GetPositions(plant.GetMyContextFromRoot(root)))  # as the plant has it
    assert np.linalg.norm(robot.end_effector_position(context) - goal) < 0.002
    assert np.min(forces.FindLog(root).data()) > LOADED_FORCE
    assert np.min(margin.FindLog(root).data()) > 0.0


@pytest.mark.parametrize("text, words", [
    ("simulation: {mode: contact, time_step: 0}\n", ["simulation.time_step", "positive"]),
    ("simulation: {mode: contact, time_step: -0.001}\n", ["simulation.time_step"]),
    ("simulation: {mode: contact, time_step: 0.05}\n", ["simulation.time_step", "controller.period"]),
    ("simulation: {mode: contact, time_step: 0.003}\n", ["simulation.time_step", "whole steps"]),
    ("simulation: {time_step: 0}\n", ["simulation.time_step", "positive"]),
    ("simulation: {mode: contact, friction: -0.1}\n", ["simulation.friction", "≥ 0"]),
    ("simulation: {mode: contact, hold: -1}\n", ["simulation.hold"]),
    ("simulation: {mode: dynamic}\n", ["simulation.mode", "kinematic, contact"]),
])
def test_bad_contact_settings_are_rejected_with_the_field_named(tmp_path, text, words):
    """One error naming the field; a kinematic scenario's values are checked too."""
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as error:
        build_diagram(load_scenario(path))
    for word in words:
        assert word in str(error.value)


def test_cli_simulate_contact_reports_the_fall_and_fails_on_it(tmp_path, capsys):
    assert main(["simulate", "paper_sim2_no_stc", "--contact", "--fail-on-tip", "--out", str(tmp_path)]) \
        == TIPPED_EXIT_CODE
    captured = capsys.readouterr()
    assert "fell over on contact physics" in captured.err
    result = SimulationResult.load(tmp_path / "result.npz")
    assert result.contact and result.tipped is True
    # Summary lines: a label in 28 columns, the value, the unit.
    printed = {line[:28].strip(): line[28:].split()[0] for line in captured.out.splitlines()
               if line.startswith(("tipped", "lift-off time", "max tilt"))}
    assert printed["tipped"] == "yes"
    assert float(printed["lift-off time"]) == pytest.approx(result.lift_off_time())
    assert float(printed["max tilt"]) == pytest.approx(np.degrees(np.max(result.tilt)), abs=1e-3)
    assert (tmp_path / "figure.png").stat().st_size > 0 and (tmp_path / "recording.html").stat().st_size > 0


def test_cli_compare_refuses_runs_of_two_modes(tmp_path, capsys):
    contact_file = tmp_path / "contact.yaml"
    contact_file.write_text("simulation: {mode: contact}\n")
    assert main(["compare", "paper_sim2", str(contact_file), "--out", str(tmp_path / "out")]) == 2
    assert "compare runs of one mode" in capsys.readouterr().err


def test_contact_plant_takes_the_scenarios_friction_and_keeps_the_caster_frictionless():
    scenario = contact(Scenario())
    scenario.simulation.friction = 0.5
    _, scene_graph, _, _, _ = contact_plant(DiagramBuilder(), scenario)
    inspector = scene_graph.model_inspector()
    friction = {inspector.GetName(g): inspector.GetProximityProperties(g).GetProperty(
        "material", "coulomb_friction").dynamic_friction() for g in inspector.GetAllGeometryIds()
        if inspector.GetProximityProperties(g) is not None}
    assert friction["ground"] == 0.5
    assert friction["stc_robot::left_wheel_tyre"] == friction["stc_robot::right_wheel_tyre"] == 0.5
    assert friction["stc_robot::caster"] == 0.0


def test_contact_mode_gives_a_joint_without_an_actuator_one_with_the_scenarios_gains(tmp_path):
    """The reference model with the arm's second transmission left out."""
    tree = reference_model()
    root = tree.getroot()
    root.remove(next(t for t in root.iter("transmission") if t.find("joint").get("name") == "arm_joint_2"))
    model = write_model(tree, tmp_path / "no_arm_2_actuator.urdf")
    scenario = contact(Scenario(model_url=model))
    refused = "joint 'arm_joint_2' has no PD gains.*robot.actuator_gains.arm_joint_2"
    for build in (resolve, build_diagram):  # refused when the scenario is resolved, before any plant is built
        with pytest.raises(ScenarioError, match=refused):
            build(scenario)
    scenario.robot.actuator_gains = {"arm_joint_2": [1500.0, 150.0]}
    plant = build_diagram(scenario).contact_plant
    (actuator,) = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
                   if plant.get_joint_actuator(i).joint().name() == "arm_joint_2"]
    assert (actuator.get_controller_gains().p, actuator.get_controller_gains().d) == (1500.0, 150.0)
    scenario.robot.actuator_gains = {"arm_joint_2": [0.0, 150.0]}
    with pytest.raises(ScenarioError, match=r"robot.actuator_gains.arm_joint_2: needs \[p, d\] with p > 0"):
        build_diagram(scenario)
    scenario.robot.actuator_gains = {}
    scenario.simulation.mode = "kinematic"  # the kinematic planner needs no actuators
    build_diagram(scenario)


def test_every_joint_without_gains_is_named_in_one_error(tmp_path):
    """The reference model with two of its arm's transmissions left out."""
    tree = reference_model()
    root = tree.getroot()
    for name in ("arm_joint_1", "arm_joint_3"):
        root.remove(next(t for t in root.iter("transmission") if t.find("joint").get("name") == name))
    scenario = contact(Scenario(model_url=write_model(tree, tmp_path / "two_without_actuators.urdf")))
    with pytest.raises(ScenarioError, match=r"joints 'arm_joint_1', 'arm_joint_3' have no PD gains.*"
                                            r"robot.actuator_gains: \{arm_joint_1: \[p, d\], arm_joint_3: \[p, d\]\}"):
        resolve(scenario)


def test_contact_settings_a_period_of_whole_steps_is_accepted():
    scenario = contact(Scenario())
    scenario.controller.period, scenario.simulation.time_step = 0.0015, 0.0005  # 3 steps, give or take a rounding
    assert build_diagram(scenario).contact_plant.time_step() == 0.0005
    kinematic = Scenario()
    kinematic.controller.period = 0.0005  # below the unused plant step: fine in kinematic mode
    assert build_diagram(kinematic).contact_plant is None


def test_tilt_and_heading_of_a_tilted_trunk_against_its_rotation_matrix(robot):
    """Quaternion formulas (unnormalised quaternions too) against Drake's RotationMatrix:
    the tilt is the angle of the trunk's z axis from the world's, the heading that of its x
    axis projected onto the ground."""
    from pydrake.math import RollPitchYaw, RotationMatrix
    rng = np.random.default_rng(3)
    positions = robot.plant_positions(np.zeros(robot.configuration_size))
    start = robot.base_body.floating_positions_start()
    for _ in range(50):
        roll, pitch, yaw = rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)
        R = RotationMatrix(RollPitchYaw(roll, pitch, yaw)).matrix()
        quaternion = RotationMatrix(R).ToQuaternion().wxyz() * rng.uniform(0.5, 2.0) * rng.choice([-1, 1])
        positions[start:start + 4] = quaternion
        expected_tilt = np.arccos(np.clip(R[2, 2], -1, 1))
        assert robot.trunk_tilt_from_plant(positions) == pytest.approx(expected_tilt, abs=1e-9)
        expected_heading = np.arctan2(R[1, 0], R[0, 0])
        assert robot.configuration_from_plant(positions)[2] == pytest.approx(expected_heading, abs=1e-9)
        pose = robot.trunk_pose_from_plant(positions)
        np.testing.assert_allclose(pose.rotation().matrix(), R, atol=1e-12)


@pytest.mark.slow
def test_wheels_that_slip_under_a_level_trunk_are_slip_not_a_fall():
    """Simulation 1's path in 2 s on a ground of μ = 0.3, half the planned 0.6: the wheels slide
    at up to 6 cm/s and their contact forces chatter to 0 N, while the trunk stays level."""
    result = simulate(load_scenario("paper_sim1", overrides=[
        "simulation.mode=contact", "path.duration=2", "simulation.friction=0.3"]))
    assert np.max(result.wheel_slip) > 0.02 and np.any(result.slipping())
    assert np.min(result.normal_forces) < LOADED_FORCE  # the chatter a fall verdict once took for lift-off
    assert np.degrees(np.max(result.tilt)) < 1.0
    assert not result.tipped


def test_the_planners_logged_outputs_replayed_move_the_robot_as_the_run_did():
    """A contact run's velocity_command and acceleration, logged every control period, drive
    `replayed_robot` through the run's motion to the last bit: the bench times the robot on
    it without the planner. The true robot is heavier than declared, so the replay must set
    the faults' masses as the run does."""
    scenario = load_scenario("paper_sim2", overrides=[
        "simulation.mode=contact", "simulation.hold=0.2", "simulation.faults.mass_scale=1.1",
        "path.duration=0.6", "path.displacement=[0.05, 0.0, 0.02]"])
    scenario.log_period = scenario.controller.period
    diagram = build_diagram(scenario)
    simulator = Simulator(diagram)
    diagram.set_true_robot(simulator.get_mutable_context())
    simulator.AdvanceTo(scenario.end_time)
    result = collect_result(diagram, simulator.get_context())
    run_state = diagram.contact_plant.GetPositionsAndVelocities(
        diagram.contact_plant.GetMyContextFromRoot(simulator.get_context()))

    replay, context, plant = replayed_robot(scenario, load_robot(scenario), result.t, result.velocity_command,
                                            result.acceleration)
    Simulator(replay, context).AdvanceTo(scenario.end_time)
    np.testing.assert_array_equal(plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context)), run_state)
    replayed_forces = replay.GetSubsystemByName("log_normal_forces").FindLog(context).data().T
    np.testing.assert_array_equal(replayed_forces, result.normal_forces)  # logged as the run logs them
    assert np.abs(result.velocity_command).max() > 0.1  # rad/s: the robot did move

    with pytest.raises(ValueError, match=r"times: a run logged at its control period \(0\.02 s\)"):
        replayed_robot(scenario, load_robot(scenario), result.t[::2], result.velocity_command[::2],
                       result.acceleration[::2])
    with pytest.raises(ValueError, match=r"accelerations: one row of 5 per sample time"):
        replayed_robot(scenario, load_robot(scenario), result.t, result.velocity_command, result.acceleration[:, :4])
