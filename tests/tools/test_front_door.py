"""Loading scenarios by name, with overrides and from files of named scenarios; the CLI's
checks before a run, Ctrl-C, progress, --version and --help."""

import io

import numpy as np
import pytest

from stc_drake.config.loading import bundled_scenarios_directory, load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, ScenarioNotice
from stc_drake.simulation.run import InterruptedRun, ProgressReport, SimulationResult, simulate
from stc_drake.tools import cli


def test_a_bundled_name_loads_as_its_file():
    assert load_scenario("paper_sim1") == load_scenario(bundled_scenarios_directory() / "paper_sim1.yaml")


def test_a_folder_of_the_same_name_does_not_hide_a_bundled_scenario(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper_sim1").mkdir()  # as `--out paper_sim1` leaves it
    assert load_scenario("paper_sim1").initial_heading_deg == 180.0


def test_numbers_in_scientific_notation_are_numbers(tmp_path):
    path = tmp_path / "exponents.yaml"
    path.write_text("controller: {period: 2e-2, zmp_margin: 2E-3}\nlog_period: 2e-2\n"
                    "initial_arm_deg: [6e1, -3e1, -1e2]\nmonitor: {replan_margin: 1e-9}\n")
    scenario = load_scenario(path)
    assert scenario.controller.period == 0.02 and scenario.controller.zmp_margin == 0.002
    assert scenario.initial_arm_deg == [60.0, -30.0, -100.0]
    assert scenario.monitor.replan_margin == 1e-9 and scenario.log_period == 0.02


def test_a_word_is_still_not_a_number(tmp_path):
    path = tmp_path / "word.yaml"
    path.write_text("controller: {period: fast}\n")
    with pytest.raises(ScenarioError, match="controller.period: expected a number, got str 'fast'"):
        load_scenario(path)


@pytest.fixture
def named_file(tmp_path):
    path = tmp_path / "runs.yaml"
    path.write_text("fast:\n  controller: {period: 0.005}\nturned:\n  initial_heading_deg: 90\n")
    return path


def test_a_file_of_named_scenarios_gives_the_one_named(named_file):
    assert load_scenario(f"{named_file}:fast").controller.period == 0.005
    assert load_scenario(named_file, name="turned").initial_heading_deg == 90.0
    assert load_scenario(f"{named_file}:turned").controller.period == Scenario().controller.period


def test_named_scenarios_need_a_known_name(named_file, tmp_path):
    with pytest.raises(ScenarioError, match=r"holds named scenarios \(fast, turned\): pick one"):
        load_scenario(named_file)
    with pytest.raises(ScenarioError, match="has no scenario 'slow'; it has fast, turned"):
        load_scenario(f"{named_file}:slow")
    with pytest.raises(ScenarioError, match="holds one scenario, not named ones"):
        load_scenario("paper_sim1:fast")


def test_overrides_are_typed_and_checked_as_in_the_file():
    scenario = load_scenario("paper_sim1", overrides=[
        "controller.period=5e-3", "initial_arm_deg=[-110, -30, -100]", "controller.enforce_stc=false",
        "simulation.mode=contact"])
    assert scenario.controller.period == 0.005 and scenario.initial_arm_deg == [-110.0, -30.0, -100.0]
    assert scenario.controller.enforce_stc is False and scenario.simulation.contact
    assert scenario.initial_heading_deg == 180.0  # the file's own keys stay


@pytest.mark.parametrize("override, words", [
    ("controller.perod=0.01", ["--set", "controller.perod", "did you mean 'period'"]),
    ("controller.period=quick", ["--set", "controller.period", "expected a number"]),
    ("controller.period", ["--set", "KEY=VALUE"]),
    ("controller.period=", ["--set controller.period", "needs a value"]),
    ("initial_arm_deg=[1, 2", ["--set initial_arm_deg", "not valid YAML"]),
    ("simulation.faults.state_noise={position:0.001}", [
        "simulation.faults.state_noise.position:0.001: unknown key; in a YAML flow map, put a space after each "
        "colon: {position: 0.001}"]),
    ("robot.effort_limits={arm_joint_1:5.0}", [
        "robot.effort_limits.arm_joint_1:5.0: a name with no value; in a YAML flow map, put a space after each "
        "colon: {arm_joint_1: 5.0}"]),
])
def test_bad_overrides_name_the_key(override, words):
    with pytest.raises(ScenarioError) as error:
        load_scenario("paper_sim1", overrides=[override])
    for word in words:
        assert word in str(error.value)


def test_a_binary_file_is_named(tmp_path):
    path = tmp_path / "picture.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00\x00")
    with pytest.raises(ScenarioError, match="picture.yaml.*not UTF-8 text"):
        load_scenario(path)
    path.write_bytes(b"controller:\x00 {}\n")
    with pytest.raises(ScenarioError, match="picture.yaml.*NUL bytes"):
        load_scenario(path)


def test_an_empty_file_is_accepted_with_a_notice(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("# nothing yet\n")
    with pytest.warns(ScenarioNotice, match="empty.yaml' is empty: every key has its default"):
        assert load_scenario(path) == Scenario()


def test_cli_prints_the_empty_file_notice(tmp_path, capsys, monkeypatch):
    path = tmp_path / "empty.yaml"
    path.write_text("")
    monkeypatch.setattr(cli.shutil, "which", lambda name: None)
    assert cli.main(["diagram", str(path), "--out", str(tmp_path / "d.svg")]) == 1
    assert "stc-drake: notice: scenario file" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["simulate", "paper_sim1"], ["compare", "paper_sim1", "paper_sim2"]])
def test_a_bad_out_fails_before_any_run(tmp_path, capsys, monkeypatch, command):
    def no_run(*args, **kwargs):
        raise AssertionError("a simulation ran before --out was checked")
    monkeypatch.setattr(cli, "simulate", no_run)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert cli.main(command + ["--out", str(blocker)]) == 2
    assert "--out: " in capsys.readouterr().err
    assert cli.main(command + ["--out", str(blocker / "below")]) == 2
    assert "--out: cannot write in" in capsys.readouterr().err


def test_bench_checks_its_json_path_first(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "load_scenario", lambda name: pytest.fail("bench ran before --json was checked"))
    assert cli.main(["bench", "--runs", "1", "--json", str(tmp_path)]) == 2
    assert "--json: " in capsys.readouterr().err


class Interrupt:
    """A Simulator monitor that acts as Ctrl-C once the simulated time reaches `at` (s)."""

    def __init__(self, at):
        self.at = at

    def __call__(self, context):
        if context.get_time() >= self.at:
            raise KeyboardInterrupt
        from pydrake.systems.framework import EventStatus
        return EventStatus.Succeeded()


def test_ctrl_c_keeps_what_was_simulated(tmp_path):
    with pytest.raises(InterruptedRun) as stopped:
        simulate(load_scenario("paper_sim2"), progress=Interrupt(3.0))
    result = stopped.value.result
    assert result.partial is True
    assert 2.9 < result.t[-1] <= 3.0
    assert result.configuration.shape[0] == result.t.size == result.stability_twists.shape[0]
    result.save(tmp_path / "partial.npz")
    again = SimulationResult.load(tmp_path / "partial.npz")
    assert again.partial is True
    np.testing.assert_array_equal(again.configuration, result.configuration)


def test_cli_ctrl_c_writes_a_partial_result_and_exits_130(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "ProgressReport", lambda duration: Interrupt(1.0))
    assert cli.main(["simulate", "paper_sim1", "--out", str(tmp_path)]) == cli.INTERRUPTED_EXIT_CODE
    err = capsys.readouterr().err
    assert "interrupted at t = 1.00 s" in err and "Traceback" not in err
    assert SimulationResult.load(tmp_path / "result.npz").partial is True


def test_progress_reports_the_time_left():
    clock = iter([0.0, 20.0]).__next__
    stream = io.StringIO()
    report = ProgressReport(10.0, delay=10.0, stream=stream, clock=clock)

    class Context:
        def get_time(self):
            return 4.0
    report(Context())
    assert stream.getvalue().strip() == "simulated 4.00 of 10.00 s (40 %), 20 s elapsed, about 30 s left"


def test_version_and_defaults_in_help(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.startswith("stc-drake 0.")
    with pytest.raises(SystemExit):
        cli.main(["bench", "--help"])
    assert "(default: 5)" in capsys.readouterr().out


def _subcommand_helps():
    """Each subcommand's name and its --help text, its whitespace made single spaces."""
    import argparse
    commands, = (action for action in cli._parser()._actions if isinstance(action, argparse._SubParsersAction))
    return {name: " ".join(parser.format_help().split()) for name, parser in commands.choices.items()}


def test_help_shows_a_default_only_where_there_is_one():
    """No "(default: None)" for a required --out or for an option whose help says what happens
    without it, none for a flag or an empty --set; the defaults that are values stay."""
    helps = _subcommand_helps()
    assert sorted(helps) == ["bench", "benchmark", "compare", "diagram", "plan", "robot", "simulate", "sweep"]
    for name, text in helps.items():
        for empty in ("(default: None)", "(default: False)", "(default: [])"):
            assert empty not in text, f"stc-drake {name} --help shows {empty}"
    assert "--out OUT folder for the outputs --meshcat" in helps["simulate"]
    assert "without it none is written --wait WAIT seconds to wait for the planner's first command (default: " \
           "60.0)" in helps["robot"]
    assert "without it, a local cluster --workers" in helps["sweep"] and helps["sweep"].count("(default: ") == 1
    assert "simulations (and constructions) per scenario (default: 5)" in helps["bench"]


def test_sweep_help_describes_the_spec_and_sends_to_its_page():
    text = _subcommand_helps()["sweep"]
    assert "stc_drake.tools.sweep_spec" not in text
    assert "parameters, a list of {key: DOTTED.KEY, and one of values: [...], linspace: [start, stop, count]" in text
    assert "See docs/sweeps.md." in text and "sweep_heading_direction," in text


@pytest.mark.slow
def test_a_start_outside_the_polygon_is_explained_before_the_tipping_it_causes(tmp_path, capsys):
    """The polygon lies 0.5 m ahead of the trunk, the centre of mass 265.8 mm outside it: the
    warning of the start comes first, then the run's own lines of its tipping."""
    path = tmp_path / "unstable.yaml"
    path.write_text("robot: {support_polygon: [[0.50, -0.01, -0.1], [0.48, 0.0, -0.1], [0.50, 0.01, -0.1]]}\n"
                    "path: {duration: 0.2}\n")
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("stc-drake: ")]
    assert lines[0].startswith("stc-drake: warning: the initial configuration is not stable: its zero-moment point "
                               "lies outside the support polygon (stability margin -265.8 mm)")
    assert len(lines) >= 2 and all(line.startswith("stc-drake: warning: unstable: ") for line in lines[1:])


def test_a_misspelt_section_is_named_as_a_typo_not_as_a_scenario(tmp_path):
    path = tmp_path / "typo.yaml"
    path.write_text("contoller: {period: 0.01}\n")
    with pytest.raises(ScenarioError, match="contoller: unknown key; did you mean 'controller'"):
        load_scenario(path)


def test_a_figure_s_title_shows_how_the_scenario_was_run():
    args = cli._parser().parse_args(["simulate", "paper_sim1", "--out", "x", "--contact",
                                     "--set", "path.duration=2", "--set", "controller.period=0.01"])
    assert cli.run_title(args) == "paper_sim1 (contact, path.duration=2, controller.period=0.01)"
    assert cli.run_title(cli._parser().parse_args(["simulate", "paper_sim1", "--out", "x"])) == "paper_sim1"
