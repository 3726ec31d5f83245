# TIAGo at its motors' limits: a fast (1.5 s), low reach 0.8 m ahead and 0.2 m down with
# a 2 kg load in the hand, the torso lift at its top. With the STC the base moves under the
# load and the ZMP keeps 52 mm inside; without it (tiago_fast_reach_payload_no_stc) the arm
# cannot keep up and the ZMP comes within 3 mm of the polygon's edge.
model_url: package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf
robot:
  base_body: base_footprint           # the free body; the wheels hang from base_link, welded to it
  wheel_joints: [wheel_left_joint, wheel_right_joint]
  arm_joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint,
               arm_5_joint, arm_6_joint, arm_7_joint]
  held_joints: {head_1_joint: 0.0, head_2_joint: 0.0}   # degrees: welded there, their mass kept
  end_effector_frame: arm_tool_link
  # The URDF gives no acceleration limits: rad/s² (m/s² for the torso lift), ours. 18 rad/s² is
  # about what the wheels' 6 N·m give the 65 kg robot.
  acceleration_limits: {wheel_left_joint: 18.0, wheel_right_joint: 18.0, torso_lift_joint: 0.1,
                        arm_1_joint: 6.0, arm_2_joint: 6.0, arm_3_joint: 6.0, arm_4_joint: 6.0,
                        arm_5_joint: 3.0, arm_6_joint: 3.0, arm_7_joint: 3.0}
  # Nor PD gains for contact mode: [p, d] in N·m/rad and N·m·s/rad (N/m, N·s/m for the lift).
  actuator_gains: {wheel_left_joint: [200.0, 20.0], wheel_right_joint: [200.0, 20.0],
                   torso_lift_joint: [20000.0, 2000.0], arm_1_joint: [2000.0, 200.0],
                   arm_2_joint: [2000.0, 200.0], arm_3_joint: [2000.0, 200.0], arm_4_joint: [2000.0, 200.0],
                   arm_5_joint: [200.0, 20.0], arm_6_joint: [200.0, 20.0], arm_7_joint: [200.0, 20.0]}
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 0.0
initial_arm_deg: [0.35, 30.0, -30.0, -60.0, 90.0, 0.0, 45.0, 0.0]   # the torso lift in metres
path:
  duration: 1.5                     # s
  displacement: [0.8, 0.0, -0.2]    # m, world frame
  lift: 0.0
payload:
  mass: 2.0                         # kg
  centre_of_mass: [0.0, 0.0, 0.0]   # m, end-effector frame
  inertia: [0.002, 0.002, 0.002]    # kg·m², a solid ball of 5 cm radius
