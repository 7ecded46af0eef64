"""Flying with JSBSim: instances, trim, the step loop, inputs, pilot models, stores, contacts, linearization, scripts.

The only subpackage that imports jsbsim; it imports no study and no plotter.
"""
