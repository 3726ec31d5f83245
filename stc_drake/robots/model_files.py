"""Finding and loading robot model files: the package map, the URDF checks, and a
scenario's robot as a finalized plant with its RobotModel (`load_robot`)."""

from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING
from xml.etree import ElementTree

from pydrake.geometry import CollisionFilterDeclaration, ProximityProperties, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from stc_drake.config.checks import check_robot_values
from stc_drake.config.data_files import PACKAGE_NAME, REFERENCE_ROBOT_URL, package_data_directory
from stc_drake.errors import ScenarioError, scenario_error
from stc_drake.robots.held_joints import hold_joints
from stc_drake.robots.meshes import cached_copy, urdf_with_usable_meshes
from stc_drake.robots.obstacles import add_obstacles
from stc_drake.robots.packages import models_directory, register_packages, require_packages
from stc_drake.robots.parser_warnings import LOGGER, collected_drake_warnings, report
from stc_drake.robots.payload import add_payload
from stc_drake.robots.robot_model import RobotModel

if TYPE_CHECKING:  # scenario.py imports this module
    from stc_drake.config.scenario import Scenario

__all__ = ["PACKAGE_NAME", "REFERENCE_ROBOT_URL", "add_robot", "add_scenario_robot", "check_urdf_limits",
           "load_robot", "models_directory", "read_robot", "package_data_directory", "register_package"]


def register_package(parser: Parser, packages: dict[str, str] | None = None) -> None:
    """Makes `package://stc_drake/...`, the scenario's packages and ROS_PACKAGE_PATH resolve.

    Args:
        parser: The parser whose package map is extended.
        packages: The scenario's `packages` (name → folder).

    Raises:
        ValueError: For a named folder that does not exist.
    """
    register_packages(parser.package_map(), packages)


def add_robot(plant: MultibodyPlant, url: str = REFERENCE_ROBOT_URL, *, parser: Parser | None = None,
              packages: dict[str, str] | None = None, held: Collection[str] = ()) -> ModelInstanceIndex:
    """Adds the robot model at `url` to `plant`; the plant is not finalized here.

    Drake's parser warnings become one ModelWarning. For a plant with a
    SceneGraph, URDF meshes Drake cannot read (STL, COLLADA) are read as OBJ,
    and a shape whose mesh cannot be read is left out, with that warning. A URDF
    `<mimic>` joint (a Panda's second finger) is read without its coupling when it and
    the joint it follows are both `held`, so that both can be welded; any other is refused.

    Args:
        plant: The plant, not yet finalized.
        url: A `package://` or `file://` URL, or a file path (default: the reference robot).
        parser: The parser to use (default: a new one of `plant`).
        packages: Package folders (name → path); a package installed from PyPI is found
            by its name.
        held: The joints the scenario holds (robot.held_joints).

    Returns:
        The robot's ModelInstanceIndex.

    Raises:
        ValueError: If the model or a package it names cannot be found, a `packages` folder
            does not exist, a URDF joint's limits are inverted, or Drake cannot load the model.
    """
    parser = parser or Parser(plant)
    package_map = parser.package_map()
    register_packages(package_map, packages)
    try:
        require_packages(package_map, url)
        path = package_map.ResolveUrl(url) if "://" in url else str(Path(url).resolve())
    except RuntimeError as error:
        raise ValueError(f"could not find the robot model '{url}': {error}") from None
    notes = []
    if path.endswith(".urdf"):
        tree = check_urdf_limits(path)
        require_packages(package_map, " ".join(  # the URLs of its elements, not of its comments
            value for element in tree.iter() for value in element.attrib.values()))
        uncoupled = uncouple_held_mimics(tree, held)
        if plant.geometry_source_is_registered():
            path, notes, converted = urdf_with_usable_meshes(path, package_map, tree, edited=uncoupled)
            for conversion in converted:
                LOGGER.debug("%s: read %s", url, conversion)
        elif uncoupled:  # without a SceneGraph the parser reads no mesh, so its paths may stay relative
            path = cached_copy(path, tree)
    with collected_drake_warnings() as messages:
        try:
            (instance,) = parser.AddModels(file_name=path)
        except RuntimeError as error:
            raise ValueError(f"could not load the robot model '{url}': {error}") from None
    report(url, messages, notes, Path(path).read_text(errors="replace") if path.endswith(".urdf") else "")
    return instance


def uncouple_held_mimics(tree: ElementTree.ElementTree, held: Collection[str]) -> bool:
    """Removes the `<mimic>` of every joint that is held with the joint it follows.

    stc-drake plans and holds every joint on its own; Drake reads a `<mimic>` as a coupler
    constraint, which a held (welded) joint cannot keep.

    Args:
        tree: The URDF's element tree; this edits it.
        held: The held joints' names.

    Returns:
        Whether any `<mimic>` was removed.

    Raises:
        ValueError: Naming a `<mimic>` joint that is not held with the joint it follows.
    """
    removed = False
    for joint in tree.getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is None:
            continue
        name, leader = joint.get("name"), mimic.get("joint")
        if name not in held or leader not in held:
            raise ValueError(
                f"joint '{name}' follows '{leader}' through a <mimic>, and stc-drake plans and holds every "
                f"joint on its own: hold both (robot.held_joints: {{{name}: …, {leader}: …}}) or remove the "
                "<mimic> from the model")
        joint.remove(mimic)
        removed = True
    return removed


def check_urdf_limits(path: str | Path) -> ElementTree.ElementTree:
    """The URDF file's element tree, its joint limits checked.

    Drake stops the whole process on a joint whose lower limit exceeds its upper,
    so the file is read first.

    Args:
        path: The URDF file.

    Returns:
        Its element tree.

    Raises:
        ValueError: If the file cannot be read as XML, a joint's <limit> lower or upper is
            no number or lower exceeds upper, or a link's mass is negative.
    """
    try:
        tree = ElementTree.parse(path)
    except (OSError, ElementTree.ParseError) as error:
        raise ValueError(f"could not read the robot model '{path}': {error}") from None
    root = tree.getroot()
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
    negative = [(link.get("name"), mass.get("value")) for link in root.iter("link")
                for mass in link.iterfind("inertial/mass") if _number(mass.get("value")) < 0]
    if negative:  # Drake would run it on a mass of its own choosing
        named = ", ".join(f"'{name}' ({value} kg)" for name, value in negative)
        raise ValueError(f"the robot model '{path}' gives {'links' if len(negative) > 1 else 'link'} {named} a "
                         "negative <mass value>: a mass must be ≥ 0 kg")
    return tree


def _number(text):
    """The float of an attribute's text; NaN for none or no number (Drake says which)."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def add_scenario_robot(plant: MultibodyPlant, scenario: "Scenario",
                       obstacle_properties: ProximityProperties | None = None) -> ModelInstanceIndex:
    """Adds the scenario's robot model and its payload to an unfinalized plant, and its obstacles.

    The held joints are welded; the obstacles are added only if the plant has a SceneGraph.
    The scenario's values are taken as checked (`check_robot_values`); what the model
    itself refuses (a missing file, package, joint or frame) raises here.

    Args:
        plant: The plant, not yet finalized.
        scenario: The scenario.
        obstacle_properties: The contact properties of the obstacles' collision geometry.

    Returns:
        The robot's ModelInstanceIndex.

    Raises:
        ScenarioError: Naming the field at fault.
    """
    try:
        instance = add_robot(plant, scenario.model_url, packages=scenario.packages,
                             held=scenario.robot.held_joints)
    except ValueError as error:
        raise ScenarioError(f"{'' if str(error).startswith('packages.') else 'model_url: '}{error}") from None
    try:
        hold_joints(plant, instance, scenario.robot.held_joints)
        add_payload(plant, instance, scenario.robot.end_effector_frame, scenario.payload)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    if plant.geometry_source_is_registered():
        add_obstacles(plant, scenario.obstacles, obstacle_properties)
    return instance


def load_robot(scenario: "Scenario", scene_graph: SceneGraph | None = None) -> RobotModel:
    """A finalized plant of the scenario's robot and its RobotModel, the scenario's robot
    values checked first (`check_robot_values`): the boundary where a diagram of one's own
    reads a robot, as `resolve` does for a whole scenario.

    Args:
        scenario: The scenario.
        scene_graph: Where the plant's geometry goes (default: a SceneGraph of its own).

    Returns:
        The RobotModel, its plant finalized.

    Raises:
        ScenarioError: If a value is out of range, the model cannot be loaded, or it does not
            match the scenario's robot description.
    """
    try:
        check_robot_values(scenario)
    except ValueError as error:
        raise scenario_error(error) from None
    return read_robot(scenario, scene_graph)


def read_robot(scenario: "Scenario", scene_graph: SceneGraph | None = None) -> RobotModel:
    """`load_robot` for a scenario whose values are checked: the model read, and the robot's
    parts found and checked against it (`find_robot_parts`).

    The robot's own collision shapes are filtered from colliding with each other.

    Args:
        scenario: The scenario.
        scene_graph: Where the plant's geometry goes (default: a SceneGraph of its own).

    Returns:
        The RobotModel, its plant finalized.

    Raises:
        ScenarioError: If the model cannot be loaded or does not match the scenario's
            robot description.
    """
    plant = MultibodyPlant(time_step=0.0)
    plant.set_name("plant")
    # The base geometry and the support polygon come from the model's shapes, so the plant
    # always has a SceneGraph, if only one of its own.
    scene_graph = scene_graph if scene_graph is not None else SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    instance = add_scenario_robot(plant, scenario)
    plant.Finalize()
    # The robot's shapes are kept apart by its joints, not by the planner.
    robot_geometries = plant.CollectRegisteredGeometries(
        [plant.get_body(body) for body in plant.GetBodyIndices(instance)])
    scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeWithin(robot_geometries))
    try:
        return RobotModel(plant, scenario.robot, scene_graph.model_inspector())
    except ValueError as error:
        raise ScenarioError(str(error)) from None
