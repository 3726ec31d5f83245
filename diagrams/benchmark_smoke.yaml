# The benchmark's smoke run: the four named planners on simulation 2, sped up to 4 s, on
# contact physics, without faults and under a push of 15 N for 0.2 s at the hand; 8 runs.
#   stc-drake benchmark benchmark_smoke --out DIR
seed: 36
planners:
  - {name: viable}
  - {name: one_step}
  - {name: static}
  - {name: none}
scenarios:
  - name: paper_sim2_fast
    scenario: paper_sim2
    parameters:
      - {key: path.duration, values: [4.0]}
faults:
  - {name: none}
  - name: push
    parameters:
      - {key: simulation.faults.push.time, uniform: [1.0, 3.0]}
      - {key: simulation.faults.push.duration, values: [0.2]}
      - {key: "simulation.faults.push.force[0]", values: [15.0]}
      - {key: simulation.faults.push.direction_deg, uniform: [0.0, 360.0]}
