"""The contract plugins build on: component bases and the Protocols of every compiled
signature, the contexts a component compiles in, scenes and their views, the registry
and its hooks, errors, the JIT, the integrators' system, file formats.
"""
