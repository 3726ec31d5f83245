# The tip-over benchmark: six planners on six scenario families under six fault classes, on
# contact physics, every planner on the same draws (docs/benchmark.md).
#   stc-drake benchmark benchmark_tipover --out DIR --workers N
# (4 random families × 6 draws + the paper's two runs) × 6 fault classes × 6 planners = 936 contact runs.
seed: 36
planners:
  - {name: viable}                                   # today's planner, told nothing of the faults
  - {name: viable_declared, planner: viable, declares: true}   # told each fault class's bounds
  - {name: one_step}                                 # the paper's STC at the period's end alone
  - {name: static}                                   # the centre of mass inside at the period's end
  - {name: none}                                     # no stability rows, λ0 = 0
  - {name: variance_only, planner: viable, overrides: {controller.enforce_stc: false}}   # λ0 alone, no rows
scenarios:
  - name: reach_driving                              # the reference robot on 3 to 8 supports
    generator: caster_robot
    parameters:
      - {key: generator.vertices, choice: [3, 4, 5, 6, 7, 8]}
      - {key: controller.period, choice: [0.005, 0.01, 0.02, 0.05]}
      - {key: initial_heading_deg, uniform: [0.0, 360.0]}
      - {key: "initial_arm_deg[0]", uniform: [-180.0, 180.0]}
      - {key: "initial_arm_deg[1]", uniform: [-10.0, 40.0]}
      - {key: "initial_arm_deg[2]", uniform: [-100.0, -40.0]}
      - {key: path.direction_deg, uniform: [0.0, 360.0]}
      - {key: path.duration, uniform: [4.0, 8.0]}
    samples: 6
  - name: carry_payload                              # 2 kg in the hand
    scenario: carry_payload
    parameters:
      - {key: initial_heading_deg, uniform: [0.0, 360.0]}
      - {key: "initial_arm_deg[0]", uniform: [-180.0, 180.0]}
      - {key: path.direction_deg, uniform: [0.0, 360.0]}
      - {key: path.duration, uniform: [4.0, 10.0]}
    samples: 6
  - name: obstacle_course                            # past the crate
    scenario: obstacle_course:around
    parameters:
      - {key: path.duration, uniform: [6.0, 10.0]}
    samples: 6
  - name: tiago_reach                                # TIAGo, 6 supports
    scenario: tiago_reach
    parameters:
      - {key: initial_heading_deg, uniform: [0.0, 360.0]}
      - {key: path.direction_deg, uniform: [0.0, 360.0]}
      - {key: path.duration, uniform: [4.0, 8.0]}
    samples: 6
  - {name: paper_sim1, scenario: paper_sim1}       # the paper's two runs, as they are
  - {name: paper_sim2, scenario: paper_sim2}
faults:
  - {name: none}
  - name: model_error                                # mass ±10 %, a 1-3 kg payload, a 1 cm offset
    parameters:
      - {key: simulation.faults.mass_scale, uniform: [0.9, 1.1]}
      - {key: simulation.faults.payload_mass, uniform: [1.0, 3.0]}
      - {key: "simulation.faults.centre_of_mass_offset[0]", values: [0.01]}
      - {key: simulation.faults.centre_of_mass_offset.direction_deg, uniform: [0.0, 360.0]}
    declared: {controller.uncertainty.mass_scale: 0.1, controller.uncertainty.payload_mass: 3.0,
               controller.uncertainty.centre_of_mass: 0.01}
  - name: sensing                                    # a localiser's noise, encoders', 1-2 periods late
    parameters:
      - {key: simulation.faults.state_noise.position, values: [0.005]}
      - {key: simulation.faults.state_noise.heading_deg, values: [0.5]}
      - {key: simulation.faults.state_noise.joint_angle_deg, values: [0.05]}
      - {key: simulation.faults.state_noise.joint_position, values: [0.0005]}
      - {key: simulation.faults.delay_periods, choice: [1, 2]}
    declared: {controller.uncertainty.joint_angle_deg: 0.15, controller.uncertainty.joint_position: 0.0015}
  - name: floor                                      # a slippery floor
    parameters:
      - {key: simulation.faults.friction, values: [0.5]}
    declared: {controller.traction.friction: 0.5}
  - name: push                                       # 10-20 N at the hand for 0.2 s
    parameters:
      - {key: simulation.faults.push.time, uniform: [0.5, 4.0]}
      - {key: simulation.faults.push.duration, values: [0.2]}
      - {key: "simulation.faults.push.force[0]", uniform: [10.0, 20.0]}
      - {key: simulation.faults.push.direction_deg, uniform: [0.0, 360.0]}
    declared: {controller.uncertainty.push: {force: 20.0, duration: 0.2}}
  - name: all                                        # every class at once
    parameters:
      - {key: simulation.faults.mass_scale, uniform: [0.9, 1.1]}
      - {key: simulation.faults.payload_mass, uniform: [1.0, 3.0]}
      - {key: "simulation.faults.centre_of_mass_offset[0]", values: [0.01]}
      - {key: simulation.faults.centre_of_mass_offset.direction_deg, uniform: [0.0, 360.0]}
      - {key: simulation.faults.state_noise.position, values: [0.005]}
      - {key: simulation.faults.state_noise.heading_deg, values: [0.5]}
      - {key: simulation.faults.state_noise.joint_angle_deg, values: [0.05]}
      - {key: simulation.faults.state_noise.joint_position, values: [0.0005]}
      - {key: simulation.faults.delay_periods, choice: [1, 2]}
      - {key: simulation.faults.friction, values: [0.5]}
      - {key: simulation.faults.push.time, uniform: [0.5, 4.0]}
      - {key: simulation.faults.push.duration, values: [0.2]}
      - {key: "simulation.faults.push.force[0]", uniform: [10.0, 20.0]}
      - {key: simulation.faults.push.direction_deg, uniform: [0.0, 360.0]}
    declared: {controller.uncertainty.mass_scale: 0.1, controller.uncertainty.payload_mass: 3.0,
               controller.uncertainty.centre_of_mass: 0.01, controller.uncertainty.joint_angle_deg: 0.15,
               controller.uncertainty.joint_position: 0.0015, controller.traction.friction: 0.5,
               controller.uncertainty.push: {force: 20.0, duration: 0.2}}
