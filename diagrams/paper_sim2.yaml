# The paper's simulation 2: start facing forwards, arm swung to 60°.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 0.0
initial_arm_deg: [60.0, -30.0, -100.0]
