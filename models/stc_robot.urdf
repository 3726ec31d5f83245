<?xml version="1.0"?>
<!--
  The stc-drake reference mobile manipulator (SI units, angles in radians).

  base_link (the trunk frame O_t): origin 0.10 m above the ground, x forward
  towards the driven wheels, y to the left, z up. The trunk is a free body in
  this file; stc-drake moves it kinematically in the ground plane, and its
  contact mode lets it rest on its three support contacts: the two wheels
  (collision spheres of the wheel radius, so each touches the ground at one
  point under its axle) and the frictionless caster ball. The trunk and the
  arm links have collision shapes too, so a robot that tips over lands on them.

  Every wheel and arm joint has an actuator with the joint's effort limit (N·m)
  and the PD gains (N·m/rad, N·m·s/rad) with which a discrete plant makes it
  track a desired state.

  Joint limits are those of the paper's Table 1 ("grad" read as rad):
  position and velocity in <limit>, acceleration in drake:acceleration.
-->
<robot name="stc_robot" xmlns:drake="http://drake.mit.edu">
  <material name="trunk_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="wheel_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="arm_orange"><color rgba="0.93 0.55 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="10.23"/>
      <inertia ixx="3.06" iyy="2.12" izz="1.51" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="-0.035 0 0.01"/>
      <geometry><box size="0.30 0.20 0.08"/></geometry>
      <material name="trunk_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.14 0 -0.075"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision name="trunk">
      <origin xyz="-0.035 0 0.01"/>
      <geometry><box size="0.30 0.20 0.08"/></geometry>
    </collision>
    <!-- Passive caster: a frictionless ball touching the ground at (-0.14, 0, -0.10). -->
    <collision name="caster">
      <origin xyz="-0.14 0 -0.075"/>
      <geometry><sphere radius="0.025"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0"/>
        <drake:mu_static value="0"/>
      </drake:proximity_properties>
    </collision>
  </link>

  <link name="left_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="1.25e-4" iyy="2.5e-4" izz="1.25e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.02"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision name="left_wheel_tyre">
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <link name="right_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="1.25e-4" iyy="2.5e-4" izz="1.25e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.02"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision name="right_wheel_tyre">
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <!-- Positive rotation about +y drives the robot forward. -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0.07 0.12 -0.05"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" velocity="8" drake:acceleration="6"/>
  </joint>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0.07 -0.12 -0.05"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" velocity="8" drake:acceleration="6"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.10"/>
      <mass value="2.321"/>
      <inertia ixx="0.020" iyy="0.020" izz="0.0061" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10"/>
      <geometry><cylinder radius="0.035" length="0.20"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision name="link1">
      <origin xyz="0 0 0.10"/>
      <geometry><cylinder radius="0.035" length="0.20"/></geometry>
    </collision>
  </link>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="2.15"/>
      <inertia ixx="0.019" iyy="0.020" izz="0.0072" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.03" length="0.30"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision name="link2">
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.03" length="0.30"/></geometry>
    </collision>
  </link>

  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="2.923"/>
      <inertia ixx="0.0181" iyy="0.0201" izz="0.0096" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.025" length="0.30"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision name="link3">
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.025" length="0.30"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.30"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="wheel_black"/>
    </visual>
  </link>

  <!-- At zero the arm points straight up; rotation about +y tilts a link towards +x. -->
  <joint name="arm_joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 0 1"/>
    <!-- ±350°, ±2.5 rad/s, ±2 rad/s² -->
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" effort="100"
           velocity="2.5" drake:acceleration="2"/>
  </joint>

  <joint name="arm_joint_2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.20"/>
    <axis xyz="0 1 0"/>
    <!-- ±90°, ±2 rad/s, ±2 rad/s² -->
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="100"
           velocity="2" drake:acceleration="2"/>
  </joint>

  <joint name="arm_joint_3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.30"/>
    <axis xyz="0 1 0"/>
    <!-- ±160°, ±3 rad/s, ±2.5 rad/s² -->
    <limit lower="-2.792526803190927" upper="2.792526803190927" effort="100"
           velocity="3" drake:acceleration="2.5"/>
  </joint>

  <!-- Actuators, in the order of the reduced velocity: wheels (left, right), then the arm. -->
  <transmission name="left_wheel_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_wheel_joint"/>
    <actuator name="left_wheel_motor"><drake:controller_gains p="200" d="20"/></actuator>
  </transmission>
  <transmission name="right_wheel_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_wheel_joint"/>
    <actuator name="right_wheel_motor"><drake:controller_gains p="200" d="20"/></actuator>
  </transmission>
  <transmission name="arm_1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_1"/>
    <actuator name="arm_1_motor"><drake:controller_gains p="2000" d="200"/></actuator>
  </transmission>
  <transmission name="arm_2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_2"/>
    <actuator name="arm_2_motor"><drake:controller_gains p="2000" d="200"/></actuator>
  </transmission>
  <transmission name="arm_3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_3"/>
    <actuator name="arm_3_motor"><drake:controller_gains p="2000" d="200"/></actuator>
  </transmission>

  <frame name="end_effector" link="link3" xyz="0 0 0.30" rpy="0 0 0"/>
</robot>
