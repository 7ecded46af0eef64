"""What a run leaves on disk: the trace writer and reader, run.json, the durable run directory, the reference store."""
