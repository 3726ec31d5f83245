# Simulation 1 without the stability twist constraint: λ0 = 0 and no ū ≤ 0.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 180.0
initial_arm_deg: [-120.0, -30.0, -100.0]
controller:
  stability_weight: 0.0
  enforce_stc: false
