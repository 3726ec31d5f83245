# The paper's simulation 2, shoulder raised, with a 2 kg load in the hand: a solid ball of 5 cm
# radius centred on the end-effector frame. Without the STC the robot tips
# (carry_payload_no_stc); with it, the ZMP stays inside.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 0.0
initial_arm_deg: [60.0, 0.0, -100.0]   # the paper's -30° shoulder would start it outside
payload:
  mass: 2.0                         # kg
  centre_of_mass: [0.0, 0.0, 0.0]   # m, end-effector frame
  inertia: [0.002, 0.002, 0.002]    # kg·m², 2/5 m r² about its centre
