"""The runner: scenario -> trim -> fly (JSBSim) -> trace and run record -> plots, Rerun, studies; the CLI."""
