"""The planner: the linearisation of one period, the rows of each kind, the program set and
its solvers, the path, and the controller, monitor and planner systems."""
