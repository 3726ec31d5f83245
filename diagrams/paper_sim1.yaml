# The paper's simulation 1: start facing backwards, arm swung to -120°.
# Everything not listed keeps the defaults: the reference robot, T = 10 s,
# Δt = 0.02 s, λ0 = 0.005, α = 1, the paper's end-effector path.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 180.0
initial_arm_deg: [-120.0, -30.0, -100.0]
