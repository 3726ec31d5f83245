# PAL Robotics' TIAGo (example-robot-data, `pip install 'stc-drake[robots]'`): from rest it
# drives and reaches 0.6 m ahead and 0.3 m up with the arm, in 6 s. The base geometry and
# the six-point support polygon (two wheels, four casters) are read from the model.
model_url: package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf
robot:
  base_body: base_footprint           # the free body; the wheels hang from base_link, welded to it
  wheel_joints: [wheel_left_joint, wheel_right_joint]
  arm_joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint,
               arm_5_joint, arm_6_joint, arm_7_joint]
  held_joints: {head_1_joint: 0.0, head_2_joint: 0.0}   # degrees: welded there, their mass kept
  end_effector_frame: arm_tool_link
  # The URDF gives no acceleration limits: rad/s² (m/s² for the torso lift), ours.
  acceleration_limits: {wheel_left_joint: 10.0, wheel_right_joint: 10.0, torso_lift_joint: 0.1,
                        arm_1_joint: 2.0, arm_2_joint: 2.0, arm_3_joint: 2.0, arm_4_joint: 2.0,
                        arm_5_joint: 3.0, arm_6_joint: 3.0, arm_7_joint: 3.0}
  # Nor PD gains for contact mode: [p, d] in N·m/rad and N·m·s/rad (N/m, N·s/m for the lift).
  actuator_gains: {wheel_left_joint: [200.0, 20.0], wheel_right_joint: [200.0, 20.0],
                   torso_lift_joint: [20000.0, 2000.0], arm_1_joint: [2000.0, 200.0],
                   arm_2_joint: [2000.0, 200.0], arm_3_joint: [2000.0, 200.0], arm_4_joint: [2000.0, 200.0],
                   arm_5_joint: [200.0, 20.0], arm_6_joint: [200.0, 20.0], arm_7_joint: [200.0, 20.0]}
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 0.0
initial_arm_deg: [0.15, 30.0, -30.0, -60.0, 90.0, 0.0, 45.0, 0.0]   # the torso lift in metres
path:
  duration: 6.0                     # s
  displacement: [0.6, 0.0, 0.3]     # m, world frame
  lift: 0.0
