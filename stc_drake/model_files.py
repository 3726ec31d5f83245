"""Finding and loading robot model files: the package map, the URDF checks, and a
scenario's robot as a finalized plant with its RobotModel (`load_robot`)."""

import importlib.util
from pathlib import Path
from typing import TYPE_CHECKING
from xml.etree import ElementTree

from pydrake.geometry import CollisionFilterDeclaration, ProximityProperties, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from stc_drake.obstacles import add_obstacles, check_obstacles
from stc_drake.payload import add_payload
from stc_drake.robot_model import RobotModel
from stc_drake.validation import ScenarioError

if TYPE_CHECKING:  # scenario.py imports this module
    from stc_drake.scenario import Scenario

PACKAGE_NAME = "stc_drake"
REFERENCE_ROBOT_URL = f"package://{PACKAGE_NAME}/stc_robot.urdf"


def package_data_directory(subpackage: str, source_folder: str) -> Path:
    """Where the installed `stc_drake.<subpackage>` data lives, else `source_folder` of a checkout."""
    spec = importlib.util.find_spec(f"stc_drake.{subpackage}")
    if spec is not None and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return Path(__file__).resolve().parent.parent / source_folder


def models_directory() -> Path:
    """The folder holding `package.xml` and the robot files."""
    return package_data_directory("models", "models")


def register_package(parser: Parser) -> None:
    """Makes `package://stc_drake/...` resolve in this parser's package map."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_directory() / "package.xml"))


def add_robot(plant: MultibodyPlant, url: str = REFERENCE_ROBOT_URL, parser: Parser | None = None) -> ModelInstanceIndex:
    """Adds the robot model at `url` to `plant`: a `package://` or `file://` URL, or a
    file path (default: the reference robot). Returns its ModelInstanceIndex; the
    plant is not finalized here.
    """
    parser = parser or Parser(plant)
    register_package(parser)
    try:
        path = parser.package_map().ResolveUrl(url) if "://" in url else str(Path(url).resolve())
    except RuntimeError as error:
        raise ValueError(f"could not find the robot model '{url}': {error}") from None
    if path.endswith(".urdf"):
        check_urdf_limits(path)
    try:
        (instance,) = parser.AddModels(file_name=path)
    except RuntimeError as error:
        raise ValueError(f"could not load the robot model '{url}': {error}") from None
    return instance


def check_urdf_limits(path: str | Path) -> None:
    """Raises ValueError for a joint whose <limit> lower exceeds its upper.

    Drake stops the whole process on such a joint, so the file is read first.
    """
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise ValueError(f"could not read the robot model '{path}': {error}") from None
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is None or "lower" not in limit.attrib or "upper" not in limit.attrib:
            continue
        try:
            lower, upper = float(limit.get("lower")), float(limit.get("upper"))
        except ValueError:
            raise ValueError(f"joint '{joint.get('name')}' in '{path}': its <limit> lower and upper "
                             "must be numbers") from None
        if lower > upper:
            raise ValueError(f"joint '{joint.get('name')}' in '{path}': <limit> lower = {lower:.6g} is "
                             f"above upper = {upper:.6g}")


def add_scenario_robot(plant: MultibodyPlant, scenario: "Scenario",
                       obstacle_properties: ProximityProperties | None = None) -> ModelInstanceIndex:
    """Adds the scenario's robot model and its payload to an unfinalized plant, and its
    obstacles (with `obstacle_properties`) if the plant has a SceneGraph; returns the robot's
    ModelInstanceIndex. Raises ScenarioError naming the field at fault."""
    try:
        instance = add_robot(plant, scenario.model_url)
    except ValueError as error:
        raise ScenarioError(f"model_url: {error}") from None
    try:
        add_payload(plant, instance, scenario.robot.end_effector_frame, scenario.payload)
        check_obstacles(scenario.obstacles)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    if plant.geometry_source_is_registered():
        add_obstacles(plant, scenario.obstacles, obstacle_properties)
    return instance


def load_robot(scenario: "Scenario", scene_graph: SceneGraph | None = None) -> RobotModel:
    """A finalized plant of the scenario's robot and its RobotModel.

    Raises ScenarioError if the model cannot be loaded or does not match the
    scenario's robot description.
    """
    plant = MultibodyPlant(time_step=0.0)
    plant.set_name("plant")
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    instance = add_scenario_robot(plant, scenario)
    plant.Finalize()
    if scene_graph is not None:  # the robot's shapes are kept apart by its joints, not by the planner
        robot_geometries = plant.CollectRegisteredGeometries(
            [plant.get_body(body) for body in plant.GetBodyIndices(instance)])
        scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeWithin(robot_geometries))
    try:
        return RobotModel(plant, scenario.robot)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
