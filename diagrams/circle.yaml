# The hand draws a circle of 0.15 m radius, level, in 8 s, and comes back to where it
# started: a path of waypoints, which a cubic with continuous second derivatives joins (at
# rest at both ends). The start is simulation 2's. `stc-drake simulate circle --out DIR`.
initial_arm_deg: [60.0, -30.0, -100.0]
path:
  duration: 10.0   # s: the circle, then 2 s at rest
  waypoints:       # [t (s), dx, dy, dz (m, world frame)]: offsets from the start
    - [0.6667, -0.0201, 0.0750, 0.0]
    - [1.3333, -0.0750, 0.1299, 0.0]
    - [2.0000, -0.1500, 0.1500, 0.0]
    - [2.6667, -0.2250, 0.1299, 0.0]
    - [3.3333, -0.2799, 0.0750, 0.0]
    - [4.0000, -0.3000, 0.0000, 0.0]
    - [4.6667, -0.2799, -0.0750, 0.0]
    - [5.3333, -0.2250, -0.1299, 0.0]
    - [6.0000, -0.1500, -0.1500, 0.0]
    - [6.6667, -0.0750, -0.1299, 0.0]
    - [7.3333, -0.0201, -0.0750, 0.0]
    - [8.0000, 0.0, 0.0, 0.0]
