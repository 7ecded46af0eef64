"""What people look at: run and stores plots, the ground track, the Rerun sink."""
