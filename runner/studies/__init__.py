"""What is computed by flying or from runs: mode analysis, sweeps, static margin, steady roll, field performance, checks."""
