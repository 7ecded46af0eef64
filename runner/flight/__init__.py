"""Flying with JSBSim: the flight plan, instances, trim, the step loop, inputs, pilot models, stores, contacts
and gear, linearization, scripts.

The only subpackage that imports jsbsim; it imports no study and no plotter.
"""
