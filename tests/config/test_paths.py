"""A scenario's relative file paths: from the scenario file's folder, or from the current
folder for a `--set` override, and absolute once loaded."""

import os

import pytest

from stc_drake.config.data_files import REFERENCE_ROBOT_URL
from stc_drake.config.loading import load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.robots.model_files import load_robot
from stc_drake.robots.synthetic import reference_model, write_model
from stc_drake.tools.sweep_spec import scenario_from_text, scenario_text

REFERENCE_MASS = 18.024  # kg, models/stc_robot.urdf's links


def _robot_file(path, extra_mass):
    """The reference robot's file at `path`, its trunk `extra_mass` kg heavier, so that which
    file was read shows in the robot's mass."""
    tree = reference_model()
    trunk = next(link for link in tree.getroot().iter("link") if link.get("name") == "base_link")
    mass = trunk.find("inertial/mass")
    mass.set("value", str(float(mass.get("value")) + extra_mass))
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_model(tree, path)


def _mass(scenario):
    robot = load_robot(scenario)
    return robot.plant.CalcTotalMass(robot.plant.CreateDefaultContext())


@pytest.fixture
def folders(tmp_path, monkeypatch):
    """(the scenario's folder, the current folder): tmp_path/robots with bot.urdf 1 kg heavier
    and a package `mine` in pkg/ holding one 2 kg heavier; tmp_path/shell, the current folder,
    with a bot.urdf 3 kg heavier."""
    robots, shell = tmp_path / "robots", tmp_path / "shell"
    _robot_file(robots / "bot.urdf", 1.0)
    _robot_file(robots / "pkg" / "bot.urdf", 2.0)
    _robot_file(shell / "bot.urdf", 3.0)
    monkeypatch.chdir(shell)
    return robots, shell


def test_a_relative_model_url_is_read_from_the_scenario_file_s_folder(folders):
    robots, _ = folders
    (robots / "bot.yaml").write_text("model_url: bot.urdf\n")
    scenario = load_scenario(robots / "bot.yaml")
    assert scenario.model_url == str(robots / "bot.urdf")
    assert _mass(scenario) == pytest.approx(REFERENCE_MASS + 1.0)
    (robots / "up.yaml").write_text("model_url: ./pkg/../bot.urdf\n")
    assert load_scenario(robots / "up.yaml").model_url == str(robots / "bot.urdf")


def test_a_relative_package_folder_is_read_from_the_scenario_file_s_folder(folders):
    robots, _ = folders
    (robots / "bot.yaml").write_text("model_url: package://mine/bot.urdf\npackages: {mine: pkg}\n")
    scenario = load_scenario(robots / "bot.yaml")
    assert scenario.model_url == "package://mine/bot.urdf"
    assert scenario.packages == {"mine": str(robots / "pkg")}
    assert _mass(scenario) == pytest.approx(REFERENCE_MASS + 2.0)


def test_a_relative_path_in_a_set_override_is_read_from_the_current_folder(folders):
    robots, shell = folders
    (robots / "bot.yaml").write_text("model_url: bot.urdf\n")
    scenario = load_scenario(robots / "bot.yaml", overrides=["model_url=bot.urdf"])
    assert scenario.model_url == str(shell / "bot.urdf")
    assert _mass(scenario) == pytest.approx(REFERENCE_MASS + 3.0)
    packaged = load_scenario(robots / "bot.yaml", overrides=["model_url=package://mine/bot.urdf",
                                                            f"packages.mine={os.path.relpath(robots / 'pkg')}"])
    assert packaged.packages == {"mine": str(robots / "pkg")}


def test_urls_absolute_paths_and_python_scenarios_are_left_as_they_are(folders, tmp_path):
    robots, _ = folders
    absolute = str(robots / "bot.urdf")
    for url in (REFERENCE_ROBOT_URL, f"file://{absolute}", absolute):
        (robots / "bot.yaml").write_text(f"model_url: '{url}'\n")
        assert load_scenario(robots / "bot.yaml").model_url == url
    assert Scenario(model_url="bot.urdf").model_url == "bot.urdf"
    assert _mass(Scenario(model_url="bot.urdf")) == pytest.approx(REFERENCE_MASS + 3.0)  # the current folder's


def test_a_path_is_relative_to_the_file_that_writes_it_when_one_file_bases_itself_on_another(folders, tmp_path):
    robots, _ = folders
    (robots / "bot.yaml").write_text("model_url: bot.urdf\n")
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "fast.yaml").write_text("controller: {period: 0.01}\n")
    combined = load_scenario(tmp_path / "runs" / "fast.yaml", defaults=load_scenario(robots / "bot.yaml"))
    assert combined.model_url == str(robots / "bot.urdf") and combined.controller.period == 0.01


def test_a_loaded_scenario_finds_its_robot_from_any_folder(folders, tmp_path, monkeypatch):
    """As a Dask worker does, which gets the scenario as text and runs in a folder of its own."""
    robots, _ = folders
    (robots / "bot.yaml").write_text("model_url: bot.urdf\n")
    text = scenario_text(load_scenario(robots / "bot.yaml"))
    monkeypatch.chdir(tmp_path)
    assert _mass(scenario_from_text(text)) == pytest.approx(REFERENCE_MASS + 1.0)
