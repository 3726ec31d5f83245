# The paper's simulation 1 with a constant 20 N push on the hand along the
# path's direction (world +x), as when pushing a trolley: the ZMP moves
# towards the push, and the planner keeps it inside.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 180.0
initial_arm_deg: [-120.0, -30.0, -100.0]
external_force: [20.0, 0.0, 0.0]    # N, world frame, at the end effector
