"""Running a scenario: resolving it, the kinematic and contact robots, the diagram, its logs
and results, and Meshcat."""
