"""Synthesised variants of the reference robot: longer arms, more support points.

For benchmarks and tests of how the planner scales; the reference trunk and
wheels stay, the arm keeps the reference arm's mass and reach.
"""

from xml.etree import ElementTree

import numpy as np

from stc_drake.robots.meshes import DRAKE_NAMESPACE
from stc_drake.robots.model_files import models_directory

ARM_MASS = 2.321 + 2.15 + 2.923  # kg, the reference arm's
FIRST_LINK_LENGTH = 0.20  # m
REACH_AFTER_FIRST_LINK = 0.60  # m
LINK_RADIUS = 0.03  # m, for the inertia of a slender rod
ARM_GAINS = {"p": "2000", "d": "200"}  # N·m/rad, N·m·s/rad: the reference arm's actuators
ACCELERATION = f"{{{DRAKE_NAMESPACE}}}acceleration"  # the drake:acceleration attribute
WHEEL_CONTACT = np.array([0.07, 0.12])  # m, (x, |y|) of a wheel's ground contact in base_link
CASTER_CIRCLE_CENTRE = np.array([-0.035, 0.0])  # m: the circle through both wheel contacts the casters stand on
CASTER_RADIUS = 0.025  # m, as the reference caster ball's
GROUND_Z = -0.10  # m, the ground in base_link


def reference_model():
    """The reference robot's URDF as an ElementTree, to edit through the parser.

    Its drake: attributes and elements keep their prefix when written.

    Returns:
        The element tree.
    """
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)
    return ElementTree.parse(models_directory() / "stc_robot.urdf")


def joint_limit(tree, joint_name):
    """The <limit> element of the joint `joint_name` in a model tree.

    Args:
        tree: The model's element tree.
        joint_name: The joint's name.

    Returns:
        The element, or None if the joint or its <limit> is not there.
    """
    return tree.getroot().find(f"joint[@name='{joint_name}']/limit")


def write_model(tree, path):
    """Writes a model tree to `path`.

    Args:
        tree: The model's element tree.
        path: The file to write.

    Returns:
        The path as text.
    """
    tree.write(path, encoding="unicode", xml_declaration=True)
    return str(path)


def add_arm_joint(root, name, parent, child, origin_z, axis, limit, length, mass, *, gains=ARM_GAINS):
    """Adds a link, the revolute joint that carries it, and the joint's actuator.

    Args:
        root: The model tree's root element.
        name: The joint's name.
        parent: The name of the link the joint hangs from.
        child: The new link's name: a slender rod of `length` along its z.
        origin_z: The joint's height above `parent`'s origin (m).
        axis: The joint's axis (x, y, z).
        limit: Its position limits ±`limit` (rad).
        length: The rod's length (m).
        mass: The rod's mass (kg).
        gains: The actuator's PD gains {"p": ..., "d": ...} as text (N·m/rad, N·m·s/rad).
    """
    rod = mass * length**2 / 12 + mass * LINK_RADIUS**2 / 4
    link = ElementTree.SubElement(root, "link", name=child)
    inertial = ElementTree.SubElement(link, "inertial")
    ElementTree.SubElement(inertial, "origin", xyz=f"0 0 {length / 2}")
    ElementTree.SubElement(inertial, "mass", value=f"{mass}")
    ElementTree.SubElement(inertial, "inertia", ixx=f"{rod}", iyy=f"{rod}", izz=f"{mass * LINK_RADIUS**2 / 2}",
                           ixy="0", ixz="0", iyz="0")
    joint = ElementTree.SubElement(root, "joint", name=name, type="revolute")
    ElementTree.SubElement(joint, "parent", link=parent)
    ElementTree.SubElement(joint, "child", link=child)
    ElementTree.SubElement(joint, "origin", xyz=f"0 0 {origin_z}")
    ElementTree.SubElement(joint, "axis", xyz=" ".join(str(v) for v in axis))
    ElementTree.SubElement(joint, "limit", {"lower": f"{-limit}", "upper": f"{limit}", "effort": "100",
                                            "velocity": "2.5", ACCELERATION: "2"})
    transmission = ElementTree.SubElement(root, "transmission", name=f"{name}_transmission")
    ElementTree.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
    ElementTree.SubElement(transmission, "joint", name=name)
    actuator = ElementTree.SubElement(transmission, "actuator", name=f"{name}_motor")
    ElementTree.SubElement(actuator, f"{{{DRAKE_NAMESPACE}}}controller_gains", gains)


def without_arm(tree):
    """The model tree with the reference arm taken off, the trunk and wheels kept.

    Args:
        tree: The reference robot's element tree; this edits it.

    Returns:
        `tree`, without the arm's links, joints, actuators and end-effector frame.
    """
    root = tree.getroot()
    arm_joints = {j.get("name") for j in root.findall("joint") if j.get("name").startswith("arm_joint_")}
    arm_links = {root.find(f"joint[@name='{name}']/child").get("link") for name in arm_joints}
    for element in list(root):
        name = element.get("name")
        if ((element.tag == "link" and name in arm_links) or (element.tag == "joint" and name in arm_joints)
                or (element.tag == "frame" and element.get("link") in arm_links)
                or (element.tag == "transmission" and element.find("joint").get("name") in arm_joints)):
            root.remove(element)
    return tree


def synthetic_robot_urdf(arm_joint_count):
    """URDF text: the reference base with an arm of `arm_joint_count` ≥ 1 joints.

    Joint 1 turns about z like the reference arm; every third joint after it
    turns about z too, the others about y. The end-effector frame is
    `end_effector`, the joints `arm_joint_1` … `arm_joint_n`, each with an actuator.

    Args:
        arm_joint_count: n, the number of arm joints.

    Returns:
        The URDF text.

    Raises:
        ValueError: If `arm_joint_count` is below 1.
    """
    if arm_joint_count < 1:
        raise ValueError(f"an arm needs at least one joint, got {arm_joint_count}")
    tree = without_arm(reference_model())
    root = tree.getroot()
    lengths = [FIRST_LINK_LENGTH] + [REACH_AFTER_FIRST_LINK / max(arm_joint_count - 1, 1)] * (arm_joint_count - 1)
    masses = np.array(lengths) / sum(lengths) * ARM_MASS
    parent, offset = "base_link", 0.05
    for i, (length, mass) in enumerate(zip(lengths, masses), start=1):
        about_z = i == 1 or (i - 1) % 3 == 0
        add_arm_joint(root, f"arm_joint_{i}", parent, f"link{i}", offset, (0, 0, 1) if about_z else (0, 1, 0),
                      np.radians(350 if about_z else 160), length, mass)
        parent, offset = f"link{i}", length
    ElementTree.SubElement(root, "frame", name="end_effector", link=parent, xyz=f"0 0 {offset}", rpy="0 0 0")
    return ElementTree.tostring(root, encoding="unicode", xml_declaration=True)


def synthetic_initial_arm_deg(arm_joint_count):
    """A start like the paper's (60°, −30°, −100°), zero for the further joints.

    Args:
        arm_joint_count: The number of arm joints.

    Returns:
        One angle per arm joint (degrees).
    """
    return ([60.0, -30.0, -100.0] + [0.0] * arm_joint_count)[:arm_joint_count]


def regular_support_polygon(vertex_count, centre=(-0.035, 0.0), *, radius=0.13, height=-0.1):
    """Vertices of a regular polygon in the trunk frame, clockwise seen from above (m).

    Args:
        vertex_count: n ≥ 3.
        centre: (x, y) of its centre (m).
        radius: The distance of each vertex from the centre (m).
        height: z of its plane (m).

    Returns:
        n vertices [x, y, z] (m), the first at angle 0 from the centre.

    Raises:
        ValueError: If `vertex_count` is below 3.
    """
    if vertex_count < 3:
        raise ValueError(f"a support polygon needs at least 3 vertices, got {vertex_count}")
    angles = -np.arange(vertex_count) * 2 * np.pi / vertex_count  # decreasing: clockwise
    return [[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), height] for a in angles]


def caster_polygon(vertex_count):
    """The support polygon of the reference base on n − 2 caster balls (m, base_link, clockwise
    from above): the two wheel contacts, and the casters evenly spaced round the back of the
    circle through them, centred at CASTER_CIRCLE_CENTRE; n = 3 is the reference polygon.

    Args:
        vertex_count: n, 3 to 32.

    Returns:
        n vertices [x, y, z] (m), the right wheel's first.

    Raises:
        ValueError: If n is outside 3 to 32.
    """
    if not 3 <= vertex_count <= 32:
        raise ValueError(f"a caster polygon has 3 to 32 vertices, got {vertex_count}")
    right, left = [WHEEL_CONTACT[0], -WHEEL_CONTACT[1], GROUND_Z], [WHEEL_CONTACT[0], WHEEL_CONTACT[1], GROUND_Z]
    if vertex_count == 3:
        return [right, [-0.14, 0.0, GROUND_Z], left]
    radius = float(np.linalg.norm(WHEEL_CONTACT - CASTER_CIRCLE_CENTRE))
    wheel_angle = float(np.arctan2(WHEEL_CONTACT[1], WHEEL_CONTACT[0] - CASTER_CIRCLE_CENTRE[0]))
    # From the right wheel (−wheel_angle) clockwise round the back to the left (+wheel_angle).
    angles = -wheel_angle - np.arange(1, vertex_count - 1) * (2 * np.pi - 2 * wheel_angle) / (vertex_count - 1)
    casters = [[CASTER_CIRCLE_CENTRE[0] + radius * np.cos(a), radius * np.sin(a), GROUND_Z] for a in angles]
    return [right, *[[float(x), float(y), z] for x, y, z in casters], left]


def caster_robot_urdf(vertex_count):
    """URDF text: the reference robot standing on the `caster_polygon` of n vertices, each caster
    a frictionless ball as the reference one is (n = 3 is the reference robot).

    Args:
        vertex_count: n, 3 to 32.

    Returns:
        The URDF text.
    """
    tree = reference_model()
    trunk = tree.getroot().find("link[@name='base_link']")
    reference_caster = trunk.find("collision[@name='caster']")
    trunk.remove(reference_caster)
    for i, (x, y, _) in enumerate(caster_polygon(vertex_count)[1:-1], start=1):
        caster = ElementTree.fromstring(ElementTree.tostring(reference_caster))
        caster.set("name", f"caster_{i}")
        caster.find("origin").set("xyz", f"{x:.6f} {y:.6f} {GROUND_Z + CASTER_RADIUS:g}")
        trunk.append(caster)
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)
    return ElementTree.tostring(tree.getroot(), encoding="unicode", xml_declaration=True)
