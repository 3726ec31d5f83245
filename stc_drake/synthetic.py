"""Synthesised variants of the reference robot: longer arms, more support points.

For benchmarks and tests of how the planner scales; the reference trunk and
wheels stay, the arm keeps the reference arm's mass and reach.
"""

import numpy as np

from stc_drake.model import models_directory

ARM_MASS = 2.321 + 2.15 + 2.923  # kg, the reference arm's
FIRST_LINK_LENGTH = 0.20  # m
REACH_AFTER_FIRST_LINK = 0.60  # m
LINK_RADIUS = 0.03  # m, for the inertia of a slender rod


def synthetic_robot_urdf(arm_joint_count):
    """URDF text: the reference base with an arm of `arm_joint_count` ≥ 1 joints.

    Joint 1 turns about z like the reference arm; every third joint after it
    turns about z too, the others about y. The end-effector frame is
    `end_effector`, the joints `arm_joint_1` … `arm_joint_n`.
    """
    if arm_joint_count < 1:
        raise ValueError(f"an arm needs at least one joint, got {arm_joint_count}")
    reference = (models_directory() / "stc_robot.urdf").read_text()
    base = reference[:reference.index('  <link name="link1">')]
    lengths = [FIRST_LINK_LENGTH] + [REACH_AFTER_FIRST_LINK / max(arm_joint_count - 1, 1)] * (arm_joint_count - 1)
    masses = np.array(lengths) / sum(lengths) * ARM_MASS
    parts = [base]
    parent, offset = "base_link", 0.05
    for i, (length, mass) in enumerate(zip(lengths, masses), start=1):
        about_z = i == 1 or (i - 1) % 3 == 0
        rod = mass * length**2 / 12 + mass * LINK_RADIUS**2 / 4
        limit = np.radians(350 if about_z else 160)
        parts.append(f"""  <link name="link{i}">
    <inertial>
      <origin xyz="0 0 {length / 2}"/>
      <mass value="{mass}"/>
      <inertia ixx="{rod}" iyy="{rod}" izz="{mass * LINK_RADIUS**2 / 2}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="arm_joint_{i}" type="revolute">
    <parent link="{parent}"/>
    <child link="link{i}"/>
    <origin xyz="0 0 {offset}"/>
    <axis xyz="{'0 0 1' if about_z else '0 1 0'}"/>
    <limit lower="{-limit}" upper="{limit}" effort="100" velocity="2.5" drake:acceleration="2"/>
  </joint>
""")
        parent, offset = f"link{i}", length
    parts.append(f'  <frame name="end_effector" link="{parent}" xyz="0 0 {offset}" rpy="0 0 0"/>\n</robot>\n')
    return "".join(parts)


def synthetic_initial_arm_deg(arm_joint_count):
    """A start like the paper's (60°, −30°, −100°), zero for the further joints."""
    return ([60.0, -30.0, -100.0] + [0.0] * arm_joint_count)[:arm_joint_count]


def regular_support_polygon(vertex_count, centre=(-0.035, 0.0), radius=0.13, height=-0.1):
    """Vertices of a regular polygon in the trunk frame, clockwise seen from above (m)."""
    if vertex_count < 3:
        raise ValueError(f"a support polygon needs at least 3 vertices, got {vertex_count}")
    angles = -np.arange(vertex_count) * 2 * np.pi / vertex_count  # decreasing: clockwise
    return [[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), height] for a in angles]
