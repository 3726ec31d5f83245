# Two runs past a crate, each picked as obstacle_course:NAME. Both are the
# paper's simulation 1 with a 25 × 25 × 40 cm crate where its base would drive
# when it tracks the path on its own: there, the trunk ends 34 mm inside it.
#   around: the paper's path; the base steers clear of the crate, at least
#           controller.obstacles.safety_distance away, while the hand tracks.
#   into:   the path ends inside the crate. The hand cannot get there: the
#           task gives way (TASK_RELAXED), and nothing enters the crate.
around:
  initial_heading_deg: 180.0
  initial_arm_deg: [-120.0, -30.0, -100.0]
  obstacles:
    - {name: crate, shape: box, size: [0.25, 0.25, 0.4], position: [0.75, -0.12, 0.2]}
into:
  initial_heading_deg: 180.0
  initial_arm_deg: [-120.0, -30.0, -100.0]
  path: {displacement: [0.94, 0.21, -0.22]}   # m: from the hand's start to the crate's centre
  obstacles:
    - {name: crate, shape: box, size: [0.25, 0.25, 0.4], position: [0.75, -0.12, 0.2]}
