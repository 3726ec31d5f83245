# carry_payload without the stability twist constraint (λ0 = 0 and no ū ≤ 0):
# the load takes the ZMP out of the support polygon.
initial_base_position: [0.0, 0.0]   # m
initial_heading_deg: 0.0
initial_arm_deg: [60.0, 0.0, -100.0]   # the paper's -30° shoulder would start it outside
payload:
  mass: 2.0                         # kg
  centre_of_mass: [0.0, 0.0, 0.0]   # m, end-effector frame
  inertia: [0.002, 0.002, 0.002]    # kg·m², 2/5 m r² about its centre
controller:
  stability_weight: 0.0
  enforce_stc: false
