"""Pure numerics on traces and linear models: identification, flying qualities, the linear toolkit, comparison.

Never imports the runner or jsbsim: usable on a CSV from flight test.
"""
