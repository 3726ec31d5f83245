"""Whole contact runs over LCM in one process (one `DrakeLcm("memq://")`), against the same runs
without a wire, and with the wire's faults."""

import copy
import warnings

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmSubscriberSystem
from pydrake.systems.primitives import LogVectorOutput

from stc_drake import add_stc_planner
from stc_drake.config.loading import load_scenario
from stc_drake.errors import ScenarioError, WireWarning
from stc_drake.hardware.messages import BRAKING, ReadableCommand, ReadableStatus, robot_status
from stc_drake.hardware.over_lcm import publish_first_status, simulate_over_lcm
from stc_drake.hardware.processes import PlannerProcess, RobotProcess
from stc_drake.hardware.rates import acceleration_reach
from stc_drake.hardware.robot_side import CommandGuard
from stc_drake.hardware.station import STATION_INPUTS, STATION_OUTPUTS, add_robot_driver, make_station
from stc_drake.planning.decision import ControllerStatus
from stc_drake.simulation.resolve import resolve
from stc_drake.simulation.run import simulate
from stc_drake.tools.cli import main

pytestmark = pytest.mark.slow  # each runs contact physics
SIGNALS = ("configuration", "velocity_command", "acceleration", "margin", "normal_forces", "tilt", "joint_torques")
SAME_ARITHMETIC = 1e-12  # the wire carries every double as it is, to the same plant steps


def short_sim2():
    """The paper's simulation 2 on contact physics, its path done in 4 s."""
    scenario = load_scenario("paper_sim2", overrides=["simulation.mode=contact", "path.duration=4.0",
                                                      "simulation.hold=0.5"])
    return scenario


def assert_same_run(a, b):
    for name in SIGNALS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=SAME_ARITHMETIC, err_msg=name)
    np.testing.assert_array_equal(a.status, b.status)


def test_over_lcm_is_the_contact_run_when_the_wire_adds_no_delay():
    """The status of the state at kΔt goes out half a plant step before kΔt and the command is
    taken in three quarters of a step after it, before the plant's next step: the timing of the
    planner's own output, so the two runs are one."""
    scenario = short_sim2()
    direct = simulate(scenario)
    wired = simulate_over_lcm(scenario)
    assert_same_run(direct, wired.result)
    periods = round(scenario.end_time / scenario.controller.period)
    assert wired.wire.robot["applied"] == wired.wire.planner_command["sent"] == periods
    assert wired.wire.planner_status["received"] == periods + 1 and wired.wire.planner_status["missed"] == 0
    assert wired.wire.timing["latency"]["max"] > 0 and wired.wire.latency.size == periods


def test_a_status_a_period_late_is_the_run_that_declares_a_period_of_delay():
    """A status one period late on the wire is a measurement one period late
    (simulation.faults.delay_periods: 1, which the planner is told of): declared as
    controller.estimator.delay_periods: 1, the two runs are one."""
    scenario = short_sim2()
    delayed = copy.deepcopy(scenario)
    delayed.simulation.faults.delay_periods = 1
    late = copy.deepcopy(scenario)
    late.simulation.faults.wire.status_latency_periods = 1
    late.controller.estimator.delay_periods = 1
    wired = simulate_over_lcm(late)
    assert_same_run(simulate(delayed), wired.result)
    assert wired.wire.planner_status["missed"] == 1  # the first period plans from the status at the start


def test_commands_lost_for_half_a_second_brake_the_robot_which_stands_and_resumes():
    """paper_sim2 (10 s) with every command from 4.0 to 4.5 s lost: the robot holds the last
    command a period, then brakes at the acceleration limits; it stands, and once commands come
    again the planner plans on from the braked rates and the run ends done."""
    scenario = load_scenario("paper_sim2", overrides=["simulation.mode=contact"])
    scenario.simulation.faults.wire.drop_commands.time = 4.0
    scenario.simulation.faults.wire.drop_commands.duration = 0.5
    run = simulate_over_lcm(scenario)
    counts, result = run.wire.robot, run.result
    assert counts["lost"] == 25 and counts["held"] == 1 and counts["braked"] == 24 and counts["ramped"] == 0
    assert not result.tipped and result.done()
    assert np.max(result.tilt) < np.radians(0.1)  # a tenth of a degree: it stands on its supports
    logs = run.wire.logs
    reach = acceleration_reach(resolve(scenario).robot) * scenario.controller.period
    # The robot's rates never change by more than a_max Δt a period, and brake at it in the outage.
    assert np.all(np.abs(np.diff(logs["robot_rates"], axis=0)) <= reach * (1 + 1e-6) + 1e-12)
    braking = (logs["driver_state"] == BRAKING) & (logs["t"] > 0)  # at t = 0 it has no command yet
    assert np.count_nonzero(braking) == 24 and np.allclose(logs["t"][braking], 4.04 + 0.02 * np.arange(24))
    fastest = np.argmax(np.abs(logs["robot_rates"][braking][0, :2]))
    assert np.all(np.diff(np.abs(logs["robot_rates"][braking][:, fastest])) < -0.99 * reach[fastest])


def test_a_status_stream_that_stops_gives_safe_stops_and_a_robot_at_rest():
    scenario = short_sim2()
    scenario.simulation.faults.wire.drop_status.time = 2.0
    scenario.simulation.faults.wire.drop_status.duration = 10.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = simulate_over_lcm(scenario)
    stops = [w for w in caught if issubclass(w.category, WireWarning)]
    assert len(stops) == 1 and "stops safely" in str(stops[0].message)
    period = scenario.controller.period
    stale_from = 2.0 + 2 * period  # the status of 2.0 s is the newest; two periods on it is stale
    expected = round((scenario.end_time - stale_from) / period)
    assert abs(run.wire.planner_command["safe_stops"] - expected) <= 1
    assert run.wire.planner_status["lost"] == round((scenario.end_time - 2.0) / period)
    assert not run.result.tipped
    logs = run.wire.logs
    assert np.all(logs["sent_status"][logs["t"] > stale_from + 1.5 * period] == ControllerStatus.SAFE_STOP)
    assert np.all(logs["sent_status"][logs["t"] < 2.0] != ControllerStatus.SAFE_STOP)
    np.testing.assert_array_equal(logs["robot_rates"][-1], 0.0)  # braked to rest
    assert np.max(np.abs(run.result.configuration[-1] - run.result.configuration[-10])) < 1e-4


def test_unreadable_bytes_are_refused_and_counted_not_a_crash():
    """A packet of another type on the command channel: the robot's guard refuses it."""
    robot = resolve(short_sim2()).robot
    lcm = DrakeLcm("memq://")
    builder = DiagramBuilder()
    builder.AddSystem(LcmInterfaceSystem(lcm))
    subscriber = builder.AddSystem(LcmSubscriberSystem.Make("STC_COMMAND", ReadableCommand, lcm))
    guard = builder.AddSystem(CommandGuard(robot, 0.02, 0.00075, short_sim2().simulation.faults.wire))
    builder.Connect(subscriber.get_output_port(), guard.get_command_message_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    lcm.Publish("STC_COMMAND", robot_status().encode())  # a status where a command belongs
    with pytest.warns(WireWarning, match="do not decode as a robot_command"):
        simulator.AdvanceTo(0.021)
    counts = guard.counts(guard.GetMyContextFromRoot(simulator.get_context()))
    assert counts["refused"] == 1 and counts["applied"] == 0
    assert ReadableStatus.decode(b"\x00" * 3).num_joints == -1


def test_the_two_processes_in_turn_on_one_bus_are_the_over_lcm_run():
    """`stc-drake robot` and `stc-drake plan` build these two diagrams; advanced in turn on one
    memq:// bus they give the run over LCM in one diagram."""
    scenario = short_sim2()
    scenario.path.duration, scenario.simulation.hold = 1.0, 0.2
    lcm = DrakeLcm("memq://")
    robot = RobotProcess(scenario, lcm=lcm)
    planner = PlannerProcess(scenario, lcm=lcm)
    robot.publish_first_status()
    planner.simulator.Initialize()
    robot.simulator.Initialize()
    period, step, end = scenario.controller.period, scenario.simulation.time_step, scenario.end_time
    for k in range(round(end / period)):
        planner.simulator.AdvanceTo(k * period + 0.625 * step)  # takes status k, sends command k
        lcm.HandleSubscriptions(0)
        robot.simulator.AdvanceTo(min((k + 1) * period - 0.375 * step, end))  # takes it, sends status k + 1
        lcm.HandleSubscriptions(0)
    robot.simulator.AdvanceTo(end)
    planner.simulator.AdvanceTo(end)
    wired = simulate_over_lcm(scenario)
    planned, moved = planner.result(), robot.result()
    np.testing.assert_allclose(planned.result.velocity_command, wired.result.velocity_command, rtol=0,
                               atol=SAME_ARITHMETIC)
    np.testing.assert_allclose(moved.signals["normal_forces"], wired.result.normal_forces, rtol=0,
                               atol=SAME_ARITHMETIC)
    assert moved.counts == wired.wire.robot and not moved.tipped


def test_the_stations_two_faces_have_the_same_ports():
    scenario = short_sim2()
    simulated = make_station(scenario)
    wired = make_station(scenario, hardware=True, lcm=DrakeLcm("memq://"))
    for station in (simulated, wired):
        assert [station.get_input_port(i).get_name() for i in range(station.num_input_ports())] == list(STATION_INPUTS)
        assert [station.get_output_port(i).get_name()
                for i in range(station.num_output_ports())] == list(STATION_OUTPUTS)
    with pytest.raises(ValueError, match="memq://null, which carries nothing"):
        make_station(scenario, hardware=True)


def test_wire_faults_need_a_wire():
    scenario = short_sim2()
    scenario.simulation.faults.wire.command_latency_periods = 1
    with pytest.raises(ScenarioError, match="simulation.faults.wire: only a run over a wire"):
        simulate(scenario)


def test_simulate_over_lcm_writes_a_contact_runs_outputs_and_the_wires(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", "paper_sim2", "--contact", "--over-lcm", "--out", str(out), "--set",
                 "path.duration=1.0", "--set", "simulation.hold=0.2"])
    assert code == 0
    assert {path.name for path in out.iterdir()} == {"result.npz", "figure.png", "recording.html", "wire.txt"}
    with np.load(out / "result.npz") as data:
        assert int(data["wire_command_sent"]) == 60 and int(data["wire_robot_applied"]) == 60
        assert data["wire_latency"].shape == (60,) and float(data["wire_latency_p99"]) > 0
        assert data["normal_forces"].shape[1] == 3
    printed = capsys.readouterr().out
    assert "commands applied" in printed and "latency p99" in printed and "jitter" not in printed


def test_the_processes_refuse_a_bus_that_reaches_no_other_process(capsys):
    assert main(["plan", "paper_sim2", "--lcm", "memq://"]) == 2
    assert "stays inside one process" in capsys.readouterr().err
    assert main(["robot", "paper_sim2"]) == 2
    assert "memq://null, which carries nothing" in capsys.readouterr().err


def test_the_planners_status_counts_safe_stops_of_its_own_apart_from_the_wires():
    """The planner's own statuses are its own: a wire stop is the sender's, counted there."""
    scenario = short_sim2()
    scenario.simulation.faults.wire.drop_status.time = 1.0
    scenario.simulation.faults.wire.drop_status.duration = 0.3
    with pytest.warns(WireWarning, match="stops safely"):
        run = simulate_over_lcm(scenario)
    assert run.wire.planner_command["safe_stops"] > 0
    assert run.result.periods_by_status[ControllerStatus.SAFE_STOP] == 0


def test_the_suites_guard_refuses_a_bus_beyond_the_process(monitor_lcm_urls):
    """The autouse fixture of tests/conftest.py stops a test that would open udpm://."""
    scenario = short_sim2()
    scenario.lcm_buses["default"].lcm_url = "udpm://239.255.76.67:7667?ttl=0"
    with pytest.raises(AssertionError, match="tests talk over memq:// only"):
        make_station(scenario, hardware=True)
    scenario.lcm_buses["default"].lcm_url = "memq://"
    make_station(scenario, hardware=True)
    assert monitor_lcm_urls == ["memq://"]


def connect_planner(builder, resolved, station):
    """The planner's side of a diagram of one's own, the same for either face of the station."""
    scenario = resolved.scenario
    planner = add_stc_planner(builder, resolved.robot, scenario.controller, monitor_config=scenario.monitor,
                              path=scenario.path, start=resolved.end_effector_start)
    for name in STATION_INPUTS:
        builder.Connect(planner.GetOutputPort(name), station.GetInputPort(name))
    for name in ("configuration", "velocity", "trunk_tilt", "applied_command"):
        builder.Connect(station.GetOutputPort(name), planner.GetInputPort(name))
    return LogVectorOutput(planner.GetOutputPort("velocity_command"), builder, scenario.controller.period)


def test_the_planners_side_is_the_same_code_on_either_face_of_the_station():
    """A diagram of one's own: the planner wired to make_station's simulated robot, and the same
    wiring to its hardware face with a robot's driver on one memq:// bus, command alike, and
    alike the StcDiagram's contact run."""
    scenario = short_sim2()
    scenario.path.duration, scenario.simulation.hold = 1.0, 0.2
    resolved = resolve(scenario)
    commands = []
    for hardware in (False, True):
        builder = DiagramBuilder()
        lcm = DrakeLcm("memq://")
        if hardware:
            builder.AddSystem(LcmInterfaceSystem(lcm))
            driver = add_robot_driver(builder, resolved.scenario, resolved.robot, lcm)
        station = builder.AddSystem(make_station(scenario, hardware=hardware, lcm=lcm, robot=resolved.robot))
        logger = connect_planner(builder, resolved, station)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        if hardware:
            publish_first_status(driver, lcm, scenario.wire.status_channel, context)
        simulator = Simulator(diagram, context)
        simulator.AdvanceTo(scenario.end_time)
        commands.append(logger.FindLog(simulator.get_context()).data().T)
    np.testing.assert_allclose(commands[1], commands[0], rtol=0, atol=SAME_ARITHMETIC)
    direct = simulate(scenario)
    np.testing.assert_allclose(commands[0], direct.velocity_command, rtol=0, atol=SAME_ARITHMETIC)


def test_the_robot_waits_for_the_planner_and_says_so_when_none_comes():
    robot = RobotProcess(short_sim2(), lcm=DrakeLcm("memq://"))
    with pytest.raises(TimeoutError, match="no command on STC_COMMAND within 0.05 s"):
        robot.wait_for_planner(0.05)


def test_a_command_a_period_late_is_a_period_of_delay_the_robot_measures():
    """Commands a period late on the wire are applied Δt + 3h/4 after the state they answer: the
    robot's guard says the planner should declare one period of delay; on time, none."""
    scenario = short_sim2()
    scenario.path.duration, scenario.simulation.hold = 1.0, 0.2
    on_time = simulate_over_lcm(scenario).wire
    scenario.simulation.faults.wire.command_latency_periods = 1
    late = simulate_over_lcm(scenario).wire
    period, step = scenario.controller.period, scenario.simulation.time_step
    assert on_time.delay_periods == 0 and late.delay_periods == 1
    assert on_time.command_age[1] == pytest.approx(0.75 * step, abs=1e-9)
    assert late.command_age[1] == pytest.approx(period + 0.75 * step, abs=1e-9)
    assert late.robot["applied"] == on_time.robot["applied"] - 1  # the last command is still on its way


def test_the_simulated_face_gives_its_plant_the_faults_masses():
    scenario = short_sim2()
    scenario.simulation.faults.mass_scale = 1.2
    station = make_station(scenario)
    context = station.CreateDefaultContext()
    plant = station.contact_plant
    nominal = plant.CalcTotalMass(plant.GetMyContextFromRoot(context))
    station.set_true_robot(context)
    assert plant.CalcTotalMass(plant.GetMyContextFromRoot(context)) == pytest.approx(1.2 * nominal, rel=1e-12)


def test_a_packet_too_short_to_read_stops_nothing():
    """Three bytes on each channel, between the messages of a run: refused where a system reads
    them, skipped by the timing's listener, and the run goes on."""
    lcm = DrakeLcm("memq://")
    from stc_drake.config.wire import WireConfig
    from stc_drake.hardware.timing import WireClock
    clock = WireClock(lcm, WireConfig(), 0.02, paced=False)
    for channel in ("STC_STATUS", "STC_COMMAND"):
        lcm.Publish(channel, b"\x00\x01\x02")
    lcm.HandleSubscriptions(0)
    assert clock.latencies == [] and clock.command_intervals == []


def test_a_station_given_its_robot_still_checks_the_wires_settings():
    scenario = short_sim2()
    scenario.wire.max_status_age_periods = 0.5
    with pytest.raises(ScenarioError, match="wire.max_status_age_periods must be more than one control period"):
        make_station(scenario, hardware=True, lcm=DrakeLcm("memq://"), robot=resolve(short_sim2()).robot)


def test_over_lcm_is_the_contact_run_off_the_papers_settings_too():
    """A 5 ms period, a heavier robot, a noisy and a period-late measurement, a push: the robot's
    first status is its Measurement's once initialized (its line of late measurements filled), and
    the two runs are still one."""
    scenario = short_sim2()
    scenario.path.duration, scenario.simulation.hold = 1.5, 0.2
    scenario.controller.period = 0.005
    faults = scenario.simulation.faults
    faults.mass_scale, faults.delay_periods = 1.1, 1
    faults.state_noise.position, faults.state_noise.heading_deg = 0.001, 0.5
    faults.push.time, faults.push.duration, faults.push.force = 0.8, 0.2, [15.0, 10.0, 0.0]
    assert_same_run(simulate(scenario), simulate_over_lcm(scenario).result)
