# A pushed soak on contact physics: random reaches of TIAGo (a random heading, torso and shoulder,
# path direction and pace, every mass 5 % off), each pushed once at the hand by
# 10–20 N for 0.1–0.3 s, in a random direction at a random time, that the planner is not told
# of. Every reach runs in four variants of the planner: nothing declared with the recovery off
# and on, the push declared as a force (20 N, for ever) and as an impulse (20 N for 0.3 s),
# those two with the recovery on.
# `stc-drake sweep diagrams/sweep_pushes_tiago.yaml --out DIR` runs it and writes
# DIR/variants.txt: the variants side by side, with the 95 % Wilson intervals of their tip and
# done rates.
scenario: tiago_reach
parameters:
  - {key: simulation.seed, linspace: [0, 99, 100]}
  - {key: simulation.mode, values: [contact]}
  - {key: initial_heading_deg, uniform: [0.0, 360.0]}
  - {key: "initial_arm_deg[0]", uniform: [0.02, 0.33]}
  - {key: "initial_arm_deg[1]", uniform: [10.0, 90.0]}
  - {key: path.direction_deg, uniform: [0.0, 360.0]}
  - {key: path.duration, uniform: [4.0, 8.0]}
  - {key: simulation.faults.mass_scale, uniform: [0.95, 1.05]}
  - {key: simulation.faults.push.time, uniform: [0.5, 4.0]}
  - {key: simulation.faults.push.duration, uniform: [0.1, 0.3]}
  - {key: "simulation.faults.push.force[0]", uniform: [10.0, 20.0]}
  - {key: simulation.faults.push.direction_deg, uniform: [0.0, 360.0]}
samples: 1
seed: 36
variants:
  recovery_off: {controller.recovery.enabled: false}
  recovery_on: {controller.recovery.enabled: true}
  force_bound: {controller.uncertainty.push_force: 20.0, controller.recovery.enabled: true}
  impulse_bound: {controller.uncertainty.push: {force: 20.0, duration: 0.3}, controller.recovery.enabled: true}
