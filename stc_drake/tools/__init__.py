"""The command line and what it draws on: reports, figures, the benchmark and sweeps."""
