# sweep_heading_direction without the stability twist constraint (λ0 = 0, no ū ≤ 0):
# which of those moves would tip the robot if nothing kept it upright.
scenario: paper_sim2_no_stc
parameters:
  - {key: initial_heading_deg, linspace: [0, 330, 12]}
  - {key: path.direction_deg, linspace: [0, 330, 12]}
