"""Compiled building blocks: neighbour search, kernels and kernel chains, the particle
layout, pair terms, pair loops, the time step.
"""
