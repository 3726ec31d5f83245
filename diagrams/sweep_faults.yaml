# A fault soak on contact physics: carry_payload (2 kg in the hand) with a random start, path
# and pace, its planner declaring 1 kg and 10 % of mass uncertainty and room for a push of 8 N
# at the hand, on a plant that carries 1–3 kg, weighs ±10 %, measures its state 1 mm and 0.5°
# wrong and one period late, and takes a push of up to 20 N for 0.2 s that the planner is not
# told of. Every run has its own noise (simulation.seed).
# `stc-drake sweep diagrams/sweep_faults.yaml --out DIR` runs it.
scenario: carry_payload
parameters:
  - {key: simulation.seed, linspace: [0, 199, 200]}
  - {key: simulation.mode, values: [contact]}
  - {key: controller.uncertainty.payload_mass, values: [1.0]}
  - {key: controller.uncertainty.mass_scale, values: [0.1]}
  - {key: controller.uncertainty.push_force, values: [8.0]}
  - {key: initial_heading_deg, uniform: [0.0, 360.0]}
  - {key: "initial_arm_deg[0]", uniform: [-90.0, 90.0]}
  - {key: path.direction_deg, uniform: [0.0, 360.0]}
  - {key: path.duration, uniform: [4.0, 10.0]}
  - {key: simulation.faults.mass_scale, uniform: [0.9, 1.1]}
  - {key: simulation.faults.payload_mass, uniform: [1.0, 3.0]}
  - {key: simulation.faults.state_noise.position, values: [0.001]}
  - {key: simulation.faults.state_noise.heading_deg, values: [0.5]}
  - {key: simulation.faults.state_noise.joint_angle_deg, values: [0.5]}
  - {key: simulation.faults.delay_periods, values: [1]}
  - {key: simulation.faults.push.time, uniform: [0.5, 4.0]}
  - {key: simulation.faults.push.duration, values: [0.2]}
  - {key: "simulation.faults.push.force[0]", uniform: [-14.0, 14.0]}
  - {key: "simulation.faults.push.force[1]", uniform: [-14.0, 14.0]}
samples: 1
seed: 20
