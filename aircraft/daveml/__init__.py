"""DAVE-ML (ANSI/AIAA S-119) models: the reader, the MathML translation, the JSBSim rendering."""
